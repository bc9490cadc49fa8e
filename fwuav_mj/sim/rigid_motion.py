"""Rigid-body kinematics and statics for the numba kernels: a body point's
velocity, and a force added at a point to a wrench row.

cvel[b] = [omega; v] in world axes, v being the velocity of the point of b at
subtree_com[body_rootid[b]] (docs/mujoco_conventions.md): a point p of b
moves with v + omega x (p - com).
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def point_velocity(cvel: np.ndarray, b: int, com: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """World velocity (3,) of the point p (3,) of body b into out, m/s."""
    w0, w1, w2 = cvel[b, 0], cvel[b, 1], cvel[b, 2]
    r0, r1, r2 = p[0] - com[0], p[1] - com[1], p[2] - com[2]
    out[0] = cvel[b, 3] + w1 * r2 - w2 * r1
    out[1] = cvel[b, 4] + w2 * r0 - w0 * r2
    out[2] = cvel[b, 5] + w0 * r1 - w1 * r0


@njit(cache=True, inline="always")
def add_force_at(row: np.ndarray, p0: float, p1: float, p2: float, f0: float, f1: float, f2: float) -> None:
    """A wrench row (force 0:3, torque 3:6 about the point 6:9; world) plus
    the force f at the point p: f into the force, (p - point) x f into the torque."""
    r0, r1, r2 = p0 - row[6], p1 - row[7], p2 - row[8]
    row[0] += f0
    row[1] += f1
    row[2] += f2
    row[3] += r1 * f2 - r2 * f1
    row[4] += r2 * f0 - r0 * f2
    row[5] += r0 * f1 - r1 * f0
