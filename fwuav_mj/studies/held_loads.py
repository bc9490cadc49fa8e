"""Cycle-mean loads of the vehicle held in steady flight (no dynamics).

The fuselage is held at airspeed V, angle of attack alpha and flight-path
angle gamma (pitch theta = alpha + gamma, no pitch rate) while the wings flap
with eq 3.1 and the tail sits at its setting. At each sample of one flap
cycle MuJoCo's forward kinematics places the bodies and the aero kernel
(the same code as in free flight) computes the wrenches. Their cycle mean
about the vehicle's centre of mass, with gravity, is the steady-flight
imbalance; it is zero at a trim whose flap-frequency oscillation is small.
The mean reaction of the wings' inertia over a periodic cycle is zero, so
inertia does not enter.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.simulation import Simulation
from fwuav_mj.vehicle import Vehicle


@dataclass(frozen=True)
class MeanLoads:
    """Cycle means in wind axes (N) and the pitching moment (N m, nose up +).

    drag_axis_N: force along the flight path (thrust +, after drag and the
    weight component); lift_axis_N: force normal to it (up +, after weight).
    """
    along_path_N: float
    normal_to_path_N: float
    pitch_moment_Nm: float


def mean_loads(vehicle: Vehicle, freq_hz: float, speed_mps: float, aoa_deg: float, gamma_deg: float = 0.0,
               samples: int = 64, with_tail: bool = True, sim: Simulation | None = None) -> MeanLoads:
    """Mean wrench imbalance over one flap cycle held at (V, alpha, gamma)."""
    if sim is None:
        cfg = FlightConfig(case=None, freq_hz=freq_hz, speed_mps=speed_mps, aoa_deg=aoa_deg,
                           pitch_deg=aoa_deg + gamma_deg, duration_s=1.0, with_tail=with_tail)
        sim = Simulation(vehicle, cfg)
    d, cb = sim.data, sim.callback
    alpha, gamma = math.radians(aoa_deg), math.radians(gamma_deg)
    theta = alpha + gamma
    vel_w = speed_mps * np.array([math.cos(gamma), 0.0, math.sin(gamma)])
    path = vel_w / speed_mps
    normal = np.array([-math.sin(gamma), 0.0, math.cos(gamma)])
    total_f = np.zeros(3)
    total_m = np.zeros(3)
    fid = sim.fuselage_id
    for j in range(samples):
        t = j / (samples * freq_hz)
        sim.pose_held(t, theta, vel_w)
        cb.compute()
        com = d.subtree_com[fid]
        w = cb.wrench
        for row in range(4):
            f = w[row, 0:3]
            total_f += f
            total_m += w[row, 3:6] + np.cross(w[row, 6:9] - com, f)
    total_f /= samples
    total_m /= samples
    weight = vehicle.total_mass_kg * vehicle.environment.gravity_mps2
    total_f[2] -= weight
    # Nose-up moment is about -y (body y is left; world y = body y here).
    return MeanLoads(float(total_f @ path), float(total_f @ normal), float(-total_m[1]))
