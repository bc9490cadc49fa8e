"""The vehicle's lateral aerodynamics besides the wings, for the numba kernel.

- The vertical fin on the rudder body (hinged on the tail at the tail
  hinge; welded in the rigid model): lift from its own local sideslip, at
  its aerodynamic centre (ac_from_hinge behind and ac_height above the
  hinge, rudder frame), so the body's yaw and roll rates and the rudder's
  deflection and rate enter through the point's velocity and the frame. It
  is aero.loads.tail_lift in the fin's plane (the rudder frame's x-y plane):
  L = 0.5 rho (a_v V)^2 S_f C_La,f beta_f, normal to the local flow in that
  plane, with the tail's wake factor a_v (the fin sits in the same flapping
  wake). Its own wrench row (W_FIN) acts on the rudder body, so the rudder's
  servo carries the hinge moment.
- The fuselage's side force from sideslip: 0.5 rho V (C_Y,beta S) u_y along
  the body y axis, u_y the air's body-y velocity at the fuselage origin
  (small sideslip: beta = u_y / V); added to the fuselage's wrench row.

Frames as fwuav_mj.sim.kernel (world axes in the wrench rows); body y is
left, so positive quantities are to the left.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from aero.loads import tail_lift
from fwuav_mj.sim import layout as L
from fwuav_mj.sim.rigid_motion import add_force_at, point_velocity
from fwuav_mj.sim.wind_kernel import wind_at


@njit(cache=True, inline="always")
def fin_wrench(xpos: np.ndarray, xmat: np.ndarray, cvel: np.ndarray, com: np.ndarray, ids: np.ndarray,
               prm: np.ndarray, field: np.ndarray, wrench: np.ndarray, sc: np.ndarray, scratch: np.ndarray) -> None:
    """The fin's lift into its wrench row (module docstring); its sideslip
    angle and side force in sc; zeros without a fin."""
    for i in range(9):
        wrench[L.W_FIN, i] = 0.0
    sc[L.C_FIN_ANGLE] = 0.0
    sc[L.C_FIN_LIFT] = 0.0
    bt = ids[L.I_FIN]       # the rudder body: the fin, turned by the rudder's hinge
    if bt < 0 or prm[L.P_FIN_AREA] == 0.0:
        return
    p, v, f = scratch[0:3], scratch[3:6], scratch[9:11]
    R = xmat[bt]
    for i in range(3):
        p[i] = xpos[bt, i] - R[3 * i] * prm[L.P_FIN_AC_X] + R[3 * i + 2] * prm[L.P_FIN_AC_Z]
    for i in range(3):
        wrench[L.W_FIN, 6 + i] = p[i]
    point_velocity(cvel, bt, com, p, v)
    wx, wy, wz = wind_at(prm, field, p[0])
    a0, a1, a2 = wx - v[0], wy - v[1], wz - v[2]
    ux = R[0] * a0 + R[3] * a1 + R[6] * a2
    uy = R[1] * a0 + R[4] * a1 + R[7] * a2
    # tail_lift in the fin's plane: (u_x, u_y) for (u_x, u_z); force (x, y) of the fin's frame
    beta = tail_lift(ux, uy, prm[L.P_RHO], prm[L.P_FIN_AREA], 0.0, prm[L.P_FIN_CLA], prm[L.P_TAIL_AV], f)
    sc[L.C_FIN_ANGLE] = beta
    sc[L.C_FIN_LIFT] = f[1]
    aero = prm[L.P_AERO]
    add_force_at(wrench[L.W_FIN], p[0], p[1], p[2], aero * (R[0] * f[0] + R[1] * f[1]),
                 aero * (R[3] * f[0] + R[4] * f[1]), aero * (R[6] * f[0] + R[7] * f[1]))


@njit(cache=True, inline="always")
def fuselage_side_force(xmat: np.ndarray, ids: np.ndarray, prm: np.ndarray, wrench: np.ndarray,
                        scratch: np.ndarray) -> None:
    """The fuselage's side force from sideslip into its wrench row; uses the
    air velocity fuselage_wrench left in scratch[6:9]."""
    if prm[L.P_FUS_SIDE] == 0.0:
        return
    bf = ids[L.I_FUS]
    R = xmat[bf]
    u = scratch[6:9]
    speed = np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    uy = R[1] * u[0] + R[4] * u[1] + R[7] * u[2]
    side = prm[L.P_AERO] * 0.5 * prm[L.P_RHO] * speed * prm[L.P_FUS_SIDE] * uy
    for i in range(3):
        wrench[L.W_FUS, i] += side * R[3 * i + 1]
