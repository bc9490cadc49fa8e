"""The MuJoCo rigid model against the independent numpy reference.

Both fly the same case with RK4 at the same dt from the thesis' initial
conditions; the MuJoCo run uses its rigid model (fwuav_mj.sim.model, inertia
"rigid"), the reference fwuav_mj.reference.rigid_body. Deviations are over the whole run.
"""
from __future__ import annotations

import math
import time

import numpy as np

from fwuav_mj.reference.rigid_body import ReferenceResult, RigidBodyReference, r2_body_to_ned
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.frames import rotations_from_quats
from fwuav_mj.sim.recorder import SLICES
from fwuav_mj.sim.result import FlightResult
from fwuav_mj.sim.simulation import Simulation
from fwuav_mj.vehicle import Vehicle

_D = np.diag([1.0, -1.0, -1.0])   # z-up body/world axes <-> NED


def attitude_deviation_rad(res: FlightResult, ref: ReferenceResult, n: int) -> np.ndarray:
    """Angle of the rotation between the two attitudes at each of the first
    n samples, rad: a distance of rotations, free of the Euler angles' wrap
    and of their singularity at +-90 deg pitch."""
    R_mj = _D @ rotations_from_quats(res.raw[:n, SLICES["quat_wxyz"]]) @ _D    # body -> world in NED
    R_ref = np.stack([r2_body_to_ned(*row[6:9]) for row in ref.state[:n]])
    # ||R1 - R2||_F = 2 sqrt(2) sin(angle / 2): accurate for small angles, unlike arccos of the trace
    chord = np.linalg.norm(R_mj - R_ref, axis=(1, 2)) / (2.0 * np.sqrt(2.0))
    return 2.0 * np.arcsin(np.clip(chord, 0.0, 1.0))


def verify_rigid(vehicle: Vehicle, case: str = "trim-3hz", duration_s: float = 2.0, dt_s: float = 1e-3) -> dict:
    cfg = FlightConfig.from_case(vehicle, case, duration_s=duration_s, dt_s=dt_s, inertia="rigid",
                                 integrator="rk4")
    sim = Simulation(vehicle, cfg)
    sim.run(progress=False)             # warm-up (numba)
    sim.reset()
    t0 = time.perf_counter()
    res = sim.run(progress=False)
    mj_wall = time.perf_counter() - t0
    ref = RigidBodyReference(vehicle, sim.wing, with_tail=cfg.with_tail, tail_setting_rad=sim.tail_setting_rad)
    s0 = ref.initial_state(cfg.speed_mps, math.radians(cfg.aoa_deg), math.radians(cfg.initial_pitch_deg),
                           cfg.altitude_m)
    rr = ref.run(s0, duration_s, dt_s)
    n = min(res.t_s.size, rr.t_s.size)
    assert np.allclose(res.t_s[:n], rr.t_s[:n], atol=1e-9)
    q_mj = -res.omega_b_radps[:n, 1]            # nose-up pitch rate (body y is left)
    return dict(case=case, duration_s=duration_s, dt_s=dt_s,
                max_rel_dev_airspeed=float(np.max(np.abs(res.airspeed_mps[:n] / rr.airspeed_mps[:n] - 1.0))),
                max_attitude_dev_deg=float(np.degrees(np.max(attitude_deviation_rad(res, rr, n)))),
                max_abs_dev_pitch_deg=float(np.degrees(np.max(np.abs(res.pitch_rad[:n] - rr.pitch_rad[:n])))),
                max_abs_dev_q_radps=float(np.max(np.abs(q_mj - rr.q_radps[:n]))),
                max_abs_dev_altitude_m=float(np.max(np.abs(res.altitude_m[:n] - rr.altitude_m[:n]))),
                mujoco_wall_s=mj_wall, reference_wall_s=rr.wall_time_s,
                speed_ratio=rr.wall_time_s / mj_wall, status=res.status)
