"""The velocity of a point of a MuJoCo body, for the numba kernels.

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
