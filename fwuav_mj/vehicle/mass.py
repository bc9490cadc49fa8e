"""Mass properties of the vehicle's parts (pure numpy, no MuJoCo).

The vehicle file gives the whole vehicle's inertia about its centre of mass at
phi_w = 0 (body axes) and the masses of the parts. The fuselage's share is what
is left after the wings (and the tail) are taken out with the parallel-axis
theorem; it must itself be a physical inertia.

Frames: body axes, x nose, y left, z up, origin at the whole-vehicle centre of
mass at phi_w = 0. Inertias in kg m^2 about each part's own centre of mass.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fwuav_mj.errors import InputError

if TYPE_CHECKING:
    from fwuav_mj.vehicle.schema import Vehicle


@dataclass(frozen=True)
class Part:
    """A rigid part: mass [kg], centre of mass [m] and inertia about it [kg m^2],
    all in body axes at the reference configuration."""
    name: str
    mass_kg: float
    com_m: np.ndarray
    inertia_kgm2: np.ndarray


def parallel_axis(mass_kg: float, offset_m: Sequence[float] | np.ndarray, inertia_kgm2: np.ndarray) -> np.ndarray:
    """Inertia about a point at -offset from the centre of mass (Steiner)."""
    r = np.asarray(offset_m, dtype=float)
    return np.asarray(inertia_kgm2, float) + mass_kg * (r @ r * np.eye(3) - np.outer(r, r))


def plate_inertia(mass_kg: float, length_x_m: float, length_y_m: float, thickness_m: float,
                  shape: str = "rectangle") -> np.ndarray:
    """Inertia of a flat plate in the x-y plane about its centroid.

    rectangle: a x b; triangle: isosceles, chord a along x, span b (delta).
    The thickness t adds m t^2 / 12 about x and y, so the tensor is strictly
    inside the triangle inequality (a zero-thickness plate sits on it).
    """
    a, b = length_x_m, length_y_m
    if shape == "rectangle":
        ixx, iyy = mass_kg * b * b / 12.0, mass_kg * a * a / 12.0
    elif shape == "triangle":
        ixx, iyy = mass_kg * b * b / 24.0, mass_kg * a * a / 18.0
    else:
        raise ValueError(shape)
    tt = mass_kg * thickness_m ** 2 / 12.0
    return np.diag([ixx + tt, iyy + tt, ixx + iyy])


def rot_y(angle_rad: float) -> np.ndarray:
    """Rotation matrix about +y by angle_rad (body axes)."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def wing_part(vehicle: Vehicle, side: int, mean_chord_m: float) -> Part:
    """One wing at phi_w = 0. side +1 left, -1 right.

    Centre of mass r from the hinge along the span on the quarter-chord line;
    spanwise inertia from the radius of gyration k about the hinge,
    I_cg = m (k^2 - r^2); chordwise as a plate of the mean chord; the
    thickness as in plate_inertia.
    """
    w = vehicle.wing
    m, r, k = w.mass_kg, w.cg_from_hinge_m, w.radius_of_gyration_m
    if k <= r:
        raise InputError(f"wing.radius_of_gyration_m: must exceed wing.cg_from_hinge_m ({r:g} m), got {k:g}")
    i_span = m * (k * k - r * r)
    i_chord = m * mean_chord_m ** 2 / 12.0
    i_thick = m * w.thickness_m ** 2 / 12.0
    inertia = np.diag([i_span + i_thick, i_chord + i_thick, i_span + i_chord])
    com = np.array([w.hinge_x_m, side * (w.hinge_y_m + r), w.hinge_z_m])
    return Part("wing_left" if side > 0 else "wing_right", m, com, inertia)


def tail_part(vehicle: Vehicle, share: float = 1.0, name: str = "tail") -> Part:
    """The tail at its setting angle: centre of mass on the hinge, delta
    plate; ``share`` of its mass and inertia (the rest on another body)."""
    t = vehicle.tail
    span = np.sqrt(t.aspect_ratio * t.area_m2)
    root_chord = 2.0 * t.area_m2 / span
    R = rot_y(-np.radians(t.setting_deg))  # tail hinge axis is -y: nose-up positive
    m = share * t.mass_kg
    inertia = R @ plate_inertia(m, root_chord, span, t.thickness_m, "triangle") @ R.T
    return Part(name, m, np.array([-t.arm_m, 0.0, 0.0]), inertia)


def rudder_and_tail_parts(vehicle: Vehicle) -> list[Part]:
    """The tail with the fin on its own hinge (the rudder body): the fin's
    mass (fin.mass_kg, part of tail.mass_kg) is mass-balanced on the hinge,
    its share of the tail's mass and inertia, so that tail and rudder
    together are the tail of a vehicle without the hinge."""
    share = vehicle.fin.mass_kg / vehicle.tail.mass_kg
    if not 0.0 < share < 1.0:
        raise InputError(f"fin.mass_kg: must be less than tail.mass_kg ({vehicle.tail.mass_kg:g} kg)")
    return [tail_part(vehicle, 1.0 - share), tail_part(vehicle, share, "rudder")]


def vehicle_inertia(vehicle: Vehicle) -> np.ndarray:
    """The vehicle file's whole-vehicle inertia tensor, kg m^2 (body axes, about the CG)."""
    v = vehicle.vehicle
    ixz = v.inertia_xz_kgm2
    # The thesis' Ixz = integral of x z dm in NED body axes, whose tensor entry
    # is -Ixz (eq 4.11). Our body z is -z_NED, so the entry here is +Ixz.
    return np.array([[v.inertia_xx_kgm2, 0.0, ixz],
                     [0.0, v.inertia_yy_kgm2, 0.0],
                     [ixz, 0.0, v.inertia_zz_kgm2]])


def check_physical(name: str, inertia: np.ndarray) -> None:
    """Positive definite and the triangle inequality on the principal moments."""
    ev = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    if ev[0] <= 0.0 or ev[0] + ev[1] < ev[2] * (1 - 1e-12):
        raise InputError(
            f"vehicle.inertia_*: the {name}'s share (vehicle less the other parts) is not a physical inertia "
            f"(principal moments {ev[0]:.3g}, {ev[1]:.3g}, {ev[2]:.3g} kg m^2)")


def fuselage_part(vehicle: Vehicle, others: list[Part]) -> Part:
    """The fuselage share: total vehicle less ``others``, keeping the CG at the origin.

    Its mass is the fuselage mass less the parts it carries (the tail).
    """
    carried = sum(p.mass_kg for p in others if p.name in ("tail", "rudder"))
    m_f = vehicle.fuselage.mass_kg - carried
    if m_f <= 0.0:
        raise InputError("tail.mass_kg: must be less than fuselage.mass_kg")
    first_moment = sum((p.mass_kg * p.com_m for p in others), np.zeros(3))
    com_f = -first_moment / m_f
    total = vehicle_inertia(vehicle)
    about_cg = total - sum((parallel_axis(p.mass_kg, p.com_m, p.inertia_kgm2) for p in others), np.zeros((3, 3)))
    own = about_cg - m_f * (com_f @ com_f * np.eye(3) - np.outer(com_f, com_f))
    check_physical("fuselage", own)
    return Part("fuselage", m_f, com_f, own)


def vehicle_parts(vehicle: Vehicle, mean_chord_m: float, with_tail: bool = True,
                  with_rudder: bool = False) -> dict[str, Part]:
    """All parts with the fuselage share, keyed by body name; with_rudder:
    the fin on its own hinge, its mass taken from the tail's."""
    others = [wing_part(vehicle, +1, mean_chord_m), wing_part(vehicle, -1, mean_chord_m)]
    if with_tail:
        others += rudder_and_tail_parts(vehicle) if with_rudder else [tail_part(vehicle)]
    parts = {p.name: p for p in others}
    parts["fuselage"] = fuselage_part(vehicle, others)
    return parts
