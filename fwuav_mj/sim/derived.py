"""Physics derived from recorder rows, in one place (vectorised).

The recorder holds raw MuJoCo quantities (fwuav_mj.sim.recorder.CHANNELS);
the flight result, the logs and the trim all derive what they report from
them here: attitude and air data (through fwuav_mj.sim.frames), the
wrenches about the whole vehicle's centre of mass, the net force with
gravity, the flap drive torque and the flapping power.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fwuav_mj.sim import layout as L
from fwuav_mj.sim.frames import air_data_batch, eulers_from_rotations, rotations_from_quats
from fwuav_mj.sim.recorder import SLICES

if TYPE_CHECKING:
    from fwuav_mj.sim.simulation import Simulation


@dataclass(frozen=True)
class MassModel:
    """What the derived physics needs of the vehicle: total mass (kg),
    gravity (3,) m/s^2 world, the rigid (thesis) model or not, and one
    wing's inertia about its flap axis (kg m^2)."""
    mass_kg: float
    gravity_mps2: tuple
    rigid: bool
    wing_hinge_inertia_kgm2: float


def mass_model(sim: Simulation) -> MassModel:
    """The MassModel of a Simulation's vehicle and model."""
    return MassModel(mass_kg=sim.vehicle.total_mass_kg, gravity_mps2=tuple(float(g) for g in sim.model.opt.gravity),
                     rigid=sim.rigid, wing_hinge_inertia_kgm2=sim.wing.hinge_inertia_kgm2)


def column(raw: np.ndarray, name: str) -> np.ndarray:
    """One recorder channel of rows (n, WIDTH): (n, width)."""
    return raw[:, SLICES[name]]


def attitude_and_air_data(raw: np.ndarray) -> dict:
    """Reported attitude and air data of recorder rows (n, WIDTH).

    Returns arrays (n,) unless noted: R_b_to_w (n, 3, 3), roll/pitch/yaw_rad,
    airspeed_mps, aoa_rad, sideslip_rad, flight_path_rad, vel_b_mps (n, 3);
    the air data relative to the wind the kernel found at the fuselage.
    """
    R = rotations_from_quats(column(raw, "quat_wxyz"))
    roll, pitch, yaw = eulers_from_rotations(R)
    wind = column(raw, "aero_scalars")[:, L.C_WIND:L.C_WIND + 3]     # at the fuselage origin, world
    air = air_data_batch(column(raw, "com_vel_w_mps"), R, wind)
    return dict(R_b_to_w=R, roll_rad=roll, pitch_rad=pitch, yaw_rad=yaw, **air)


def wrenches(raw: np.ndarray) -> np.ndarray:
    """The kernel's wrench rows (n, N_WRENCH, 9): force, torque, point (world)."""
    return column(raw, "wrench_w").reshape(raw.shape[0], L.N_WRENCH, L.WRENCH_WIDTH)


def moments_about_com(raw: np.ndarray) -> np.ndarray:
    """Each wrench row's moment about the whole vehicle's centre of mass,
    (n, N_WRENCH, 3), N m, world axes: tau + (p - com) x f."""
    wr = wrenches(raw)
    com = column(raw, "com_w_m")
    return wr[:, :, 3:6] + np.cross(wr[:, :, 6:9] - com[:, None, :], wr[:, :, 0:3])


def net_force_w(raw: np.ndarray, mass: MassModel) -> np.ndarray:
    """Aerodynamic forces plus gravity on the whole vehicle, (n, 3) N, world."""
    return wrenches(raw)[:, :, 0:3].sum(axis=1) + mass.mass_kg * np.asarray(mass.gravity_mps2)[None, :]


def flap_rates(raw: np.ndarray, mass: MassModel) -> np.ndarray:
    """Flap rates (n, 2) rad/s, left and right: the hinges' (multibody) or the
    flap law's (rigid: the wings are posed)."""
    if mass.rigid:
        return np.repeat(column(raw, "aero_scalars")[:, L.C_PHI_DOT][:, None], 2, axis=1)
    return column(raw, "flap_rate_radps")


def flap_drive_torque(raw: np.ndarray, mass: MassModel) -> np.ndarray:
    """Drive torque at each flap hinge (n, 2) N m, left and right.

    Multibody: the servos' own torque (position plus velocity actuator).
    Rigid: no servos, so the torque the flap law needs, I_hinge phi_ddot -
    M_aero (as aero.held_fixed estimates it).
    """
    if mass.rigid:
        sc = column(raw, "aero_scalars")
        return mass.wing_hinge_inertia_kgm2 * sc[:, L.C_PHI_DDOT][:, None] - sc[:, [L.C_HINGE_L, L.C_HINGE_R]]
    act = column(raw, "actuator_force")
    return np.stack([act[:, 0] + act[:, 1], act[:, 2] + act[:, 3]], axis=1)


def flap_power(raw: np.ndarray, mass: MassModel) -> np.ndarray:
    """Flapping power of each hinge (n, 2) W: drive torque times flap rate."""
    return flap_drive_torque(raw, mass) * flap_rates(raw, mass)


def nose_up_pitch_rate(raw: np.ndarray) -> np.ndarray:
    """Thesis q (n,) rad/s, nose up +: -omega_y of the fuselage (body y is left)."""
    return -column(raw, "omega_b_radps")[:, 1]
