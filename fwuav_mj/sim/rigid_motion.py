"""Rigid-body kinematics and statics for the numba kernels: a body point's
velocity, a force added at a point to a wrench row, a rotation about an
axis, and the rigid (thesis) model's terms of a wing's wrench.

cvel[b] = [omega; v] in world axes, v being the velocity of the point of b at
subtree_com[body_rootid[b]] (docs/mujoco_conventions.md): a point p of b
moves with v + omega x (p - com).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from fwuav_mj.sim import layout as L


@njit(cache=True, inline="always")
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


@njit(cache=True)
def axis_rotation(axis: np.ndarray, angle: float, out: np.ndarray) -> None:
    """Row-major rotation matrix about a unit axis (Rodrigues)."""
    c, s = np.cos(angle), np.sin(angle)
    x, y, z = axis[0], axis[1], axis[2]
    t = 1.0 - c
    out[0], out[1], out[2] = t * x * x + c, t * x * y - s * z, t * x * z + s * y
    out[3], out[4], out[5] = t * x * y + s * z, t * y * y + c, t * y * z - s * x
    out[6], out[7], out[8] = t * x * z - s * y, t * y * z + s * x, t * z * z + c


@njit(cache=True)
def rigid_wing_terms(Rf: np.ndarray, x_cg: np.ndarray, R: np.ndarray, prm: np.ndarray, phi: float, phi_ddot: float,
                     row: np.ndarray) -> None:
    """Rigid mode, thesis eqs 5.2-5.7, for one wing's wrench row (about its hinge):

    - eq 5.7 CG shift in the moment arms of eq 5.5: the vehicle CG rises by
      dz = slope * phi_w, so the wing's aerodynamic forces' arms about it
      shrink: torque -= (dz z_b) x F_aero;
    - eq 3.18 wing inertia force F = -m_w r phi_ddot along body z, in the
      force equation only (eqs 5.2, 5.16; eq 5.5's moment holds the
      aerodynamic forces): applied at the vehicle CG x_cg.
    """
    zb0, zb1, zb2 = Rf[2], Rf[5], Rf[8]
    dz = prm[L.P_CG_SHIFT_M_PER_RAD] * phi
    F0, F1, F2 = row[0], row[1], row[2]
    row[3] -= dz * (zb1 * F2 - zb2 * F1)
    row[4] -= dz * (zb2 * F0 - zb0 * F2)
    row[5] -= dz * (zb0 * F1 - zb1 * F0)
    f = -prm[L.P_WING_MASS] * prm[L.P_WING_CG_R] * phi_ddot
    add_force_at(row, x_cg[0], x_cg[1], x_cg[2], f * zb0, f * zb1, f * zb2)
