"""A wings-level and heading hold designed on the Floquet map (toward the
autopilot; not yet flown by fwuav fly).

At the periodic trim x* (fwuav_mj.studies.trim, full state) the one-cycle
map linearises to x_{k+1} = M x_k + B u_k with u the rudder deflection (the
all-moving fin, fwuav_mj.sim.lateral_kernel) held over the cycle. Its
lateral block, the states (beta, p, r, phi) and the heading psi (which the
map leaves free: it integrates the others), is decoupled from the
longitudinal one at the symmetric trim:

    z_{k+1} = A z_k + b u_k,   z = (beta, p, r, phi, psi)

A discrete LQR on it (scipy.linalg.solve_discrete_are) gives the gains of a
rudder command updated once a cycle at the top of the stroke,
u = -K z, with the state weights 1/typical^2 and the rudder's 1/limit^2.
The design's closed-loop multipliers eig(A - b K) say whether it holds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.frames import euler_from_quat
from fwuav_mj.studies.trim import CycleMap, exact_dt, find_trim
from fwuav_mj.vehicle import Vehicle

LATERAL = slice(4, 8)                  # (beta, p, r, phi) in the trim's state
RUDDER_LIMIT_RAD = math.radians(20.0)
TYPICAL = np.array([math.radians(2.0), 0.2, 0.2, math.radians(3.0), math.radians(5.0)])   # beta, p, r, phi, psi
RUDDER_STEP_RAD = 1e-4


@dataclass
class LateralDesign:
    """gains (5,): u = -gains . (beta, p, r, phi, psi - psi_ref), rad per unit;
    A (5, 5), b (5,); open- and closed-loop multipliers."""
    gains: np.ndarray
    A: np.ndarray
    b: np.ndarray
    open_loop: np.ndarray
    closed_loop: np.ndarray


def _cycle(cmap: CycleMap, x: np.ndarray, rudder_rad: float) -> tuple[np.ndarray, float]:
    """One cycle from x with the rudder held: (the next state, the heading after it)."""
    cmap.sim.callback.set_rudder(rudder_rad)
    try:
        nxt = cmap(x)
    finally:
        cmap.sim.callback.set_rudder(0.0)
    return nxt, euler_from_quat(cmap.sim.data.xquat[cmap.sim.index.fuselage])[2]


def rudder_design(vehicle: Vehicle, freq_hz: float) -> LateralDesign:
    """The lateral model of the trim at freq_hz and its LQR gains (module docstring)."""
    from scipy.linalg import solve_discrete_are
    trim = find_trim(vehicle, freq_hz)
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", freq_hz=freq_hz, dt_s=exact_dt(freq_hz, 1e-3), duration_s=1.0)
    cmap = CycleMap(vehicle, cfg)
    x0 = trim.state
    steps = cmap.fd_steps()
    A = np.zeros((5, 5))
    b = np.zeros(5)
    with cmap.sim:
        for j, k in enumerate(range(LATERAL.start, LATERAL.stop)):
            e = np.zeros_like(x0)
            e[k] = steps[k]
            (xp, yp), (xm, ym) = _cycle(cmap, x0 + e, 0.0), _cycle(cmap, x0 - e, 0.0)
            A[:4, j] = (xp[LATERAL] - xm[LATERAL]) / (2 * steps[k])
            A[4, j] = (yp - ym) / (2 * steps[k])
        (xp, yp), (xm, ym) = _cycle(cmap, x0, RUDDER_STEP_RAD), _cycle(cmap, x0, -RUDDER_STEP_RAD)
        b[:4] = (xp[LATERAL] - xm[LATERAL]) / (2 * RUDDER_STEP_RAD)
        b[4] = (yp - ym) / (2 * RUDDER_STEP_RAD)
    A[4, 4] = 1.0                          # the heading carries over
    Q = np.diag(1.0 / TYPICAL ** 2)
    R = np.array([[1.0 / RUDDER_LIMIT_RAD ** 2]])
    B = b[:, None]
    P = solve_discrete_are(A, B, Q, R)
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)[0]
    return LateralDesign(K, A, b, np.linalg.eigvals(A), np.linalg.eigvals(A - np.outer(b, K)))
