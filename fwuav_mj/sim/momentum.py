"""The start of a free flight: the fuselage velocity that cancels the wings' momentum."""
from __future__ import annotations

import mujoco
import numpy as np


def zero_internal_momentum(m: mujoco.MjModel, d: mujoco.MjData, free_dofs: np.ndarray | slice) -> None:
    """Set the free joint's velocity (free_dofs of qvel) that cancels the flapping wings' momentum.

    With the wings at phi_w_dot(0), the fuselage gets the velocity for
    which the free dofs' generalized momentum M_ff v_f + M_fw v_w is zero:
    the whole vehicle then starts neither moving nor rotating, and the
    case's airspeed is added on top as a uniform translation.
    """
    f = free_dofs
    d.qvel[f] = 0.0
    mujoco.mj_forward(m, d)
    # MuJoCo's own products and Cholesky (deterministic C, not BLAS):
    # M_fw v_w = (M [0; v_w])_f, then M_ff v_f = -M_fw v_w.
    mv = np.zeros(m.nv)
    mujoco.mj_mulM(m, d, mv, d.qvel)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    chol = np.ascontiguousarray(M[f, f])
    mujoco.mju_cholFactor(chol, 0.0)
    v_f = np.zeros(6)
    mujoco.mju_cholSolve(v_f, chol, -mv[f])
    d.qvel[f] = v_f
