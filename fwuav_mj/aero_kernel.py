"""The per-step aerodynamics kernel of the passive callback (numba).

From MuJoCo's state of the wing, tail and fuselage bodies it forms every
strip's air velocity, runs the shared strip-load code of ``aero.loads`` and
returns one wrench (force, torque, point; world frame) per wing, one for the
tail and one for the fuselage drag.

MuJoCo facts relied on (tests/test_mujoco_conventions.py proves them):
- xpos[b], xmat[b]: body frame origin and body-to-world rotation (row-major).
- cvel[b] = [omega; v] in world axes, v being the velocity of the point of b
  at subtree_com[body_rootid[b]]: a point p of b moves with
  v + omega x (p - subtree_com[root]).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from aero.kinematics import flap_state
from aero.loads import fuselage_drag, strip_loads, tail_lift, twist_at_stations
from aero.twist import downstroke_weight

# Layout of the float parameter vector ``prm``.
P_RHO, P_CD0, P_OMEGA, P_TOP, P_BOT, P_BLEND = 0, 1, 2, 3, 4, 5
P_TAIL_AC_X, P_TAIL_AREA, P_TAIL_CL0, P_TAIL_CLA, P_TAIL_AV = 6, 7, 8, 9, 10
P_FUS_CDA, P_WIND_X, P_WIND_Y, P_WIND_Z = 11, 12, 13, 14
N_PRM = 15
# Layout of the integer id vector ``ids``.
I_ROOT, I_WING_L, I_WING_R, I_TAIL, I_FUS = 0, 1, 2, 3, 4  # I_TAIL < 0: no tail
# Rows of the wrench output (force 0:3, torque 3:6, point 6:9, world frame).
W_WING_L, W_WING_R, W_TAIL, W_FUS = 0, 1, 2, 3
# Columns of the per-station output ``st``.
S_UX, S_UZ, S_TWIST, S_FX, S_FZ, S_AMX, S_AMZ, S_GAMMA, S_AI, S_AE, S_V = range(11)
N_ST = 11
# Entries of the scalar output ``sc``.
C_PHI, C_PHI_DOT, C_PHI_DDOT, C_W_DOWN, C_TAIL_ANGLE, C_TAIL_LIFT, C_TAIL_SPEED = range(7)
N_SC = 7


@njit(cache=True)
def _point_velocity(cvel, b, com, p, out):
    w0, w1, w2 = cvel[b, 0], cvel[b, 1], cvel[b, 2]
    r0, r1, r2 = p[0] - com[0], p[1] - com[1], p[2] - com[2]
    out[0] = cvel[b, 3] + w1 * r2 - w2 * r1
    out[1] = cvel[b, 4] + w2 * r0 - w0 * r2
    out[2] = cvel[b, 5] + w0 * r1 - w1 * r0


@njit(cache=True)
def strip_air_velocity(xpos, xmat, cvel, subtree_com, ids, strip_r, strip_wing, wind, u_x, u_z):
    """Air velocity at every strip in its wing frame (chordwise u_x, normal u_z)."""
    com = subtree_com[ids[I_ROOT]]
    p = np.empty(3)
    v = np.empty(3)
    for k in range(strip_r.shape[0]):
        b = ids[I_WING_L] if strip_wing[k] == 0 else ids[I_WING_R]
        R = xmat[b]
        rx, ry, rz = strip_r[k, 0], strip_r[k, 1], strip_r[k, 2]
        for i in range(3):
            p[i] = xpos[b, i] + R[3 * i] * rx + R[3 * i + 1] * ry + R[3 * i + 2] * rz
        _point_velocity(cvel, b, com, p, v)
        a0, a1, a2 = wind[0] - v[0], wind[1] - v[1], wind[2] - v[2]
        # R^T (world -> wing frame); keep chordwise (x) and normal (z).
        u_x[k] = R[0] * a0 + R[3] * a1 + R[6] * a2
        u_z[k] = R[2] * a0 + R[5] * a1 + R[8] * a2


@njit(cache=True)
def vehicle_loads(t, xpos, xmat, cvel, subtree_com, ids, prm, fourier_a, fourier_b,
                  strip_r, strip_wing, span_y, chord, width, G, W,
                  phi_down, table_down, phi_up, table_up, wrench, st, sc):
    """All aerodynamic wrenches of the vehicle at time t (see module docstring).

    strip_r (2N, 3): strip quarter-chord points in their wing frame, m;
    strip_wing (2N,): 0 left, 1 right; span_y, chord, width (2N,), m.
    Outputs in place: wrench (4, 9), st (2N, N_ST), sc (N_SC,).
    """
    n = strip_r.shape[0]
    wind = prm[P_WIND_X:P_WIND_Z + 1]
    phi, phi_dot, phi_ddot = flap_state(t, fourier_a, fourier_b, prm[P_OMEGA])
    phase = (t * prm[P_OMEGA] / (2.0 * np.pi)) % 1.0
    w_down = downstroke_weight(phase, prm[P_TOP], prm[P_BOT], prm[P_BLEND])
    sc[C_PHI], sc[C_PHI_DOT], sc[C_PHI_DDOT], sc[C_W_DOWN] = phi, phi_dot, phi_ddot, w_down

    u_x = np.empty(n)
    u_z = np.empty(n)
    strip_air_velocity(xpos, xmat, cvel, subtree_com, ids, strip_r, strip_wing, wind, u_x, u_z)
    twist = np.empty(n)
    twist_at_stations(phi, w_down, phi_down, table_down, phi_up, table_up, twist)
    hddot = np.empty(n)
    for k in range(n):
        hddot[k] = span_y[k] * phi_ddot
    f_aero = np.empty((n, 2))
    f_am = np.empty((n, 2))
    gamma = np.empty(n)
    a_i = np.empty(n)
    a_e = np.empty(n)
    speed = np.empty(n)
    strip_loads(u_x, u_z, twist, G, W, chord, width, prm[P_RHO], prm[P_CD0], hddot,
                f_aero, f_am, gamma, a_i, a_e, speed)

    # One wrench per wing about its hinge (body origin): sum in the wing frame,
    # then rotate to world once.
    for wing in range(2):
        fx = fz = tx = ty = tz = 0.0
        for k in range(n):
            if strip_wing[k] != wing:
                continue
            gx = f_aero[k, 0] + f_am[k, 0]
            gz = f_aero[k, 1] + f_am[k, 1]
            rx, ry, rz = strip_r[k, 0], strip_r[k, 1], strip_r[k, 2]
            fx += gx
            fz += gz
            # r x (gx, 0, gz)
            tx += ry * gz
            ty += rz * gx - rx * gz
            tz += -ry * gx
        b = ids[I_WING_L] if wing == 0 else ids[I_WING_R]
        R = xmat[b]
        row = W_WING_L if wing == 0 else W_WING_R
        for i in range(3):
            wrench[row, i] = R[3 * i] * fx + R[3 * i + 2] * fz
            wrench[row, 3 + i] = R[3 * i] * tx + R[3 * i + 1] * ty + R[3 * i + 2] * tz
            wrench[row, 6 + i] = xpos[b, i]

    for k in range(n):
        st[k, S_UX] = u_x[k]
        st[k, S_UZ] = u_z[k]
        st[k, S_TWIST] = twist[k]
        st[k, S_FX] = f_aero[k, 0]
        st[k, S_FZ] = f_aero[k, 1]
        st[k, S_AMX] = f_am[k, 0]
        st[k, S_AMZ] = f_am[k, 1]
        st[k, S_GAMMA] = gamma[k]
        st[k, S_AI] = a_i[k]
        st[k, S_AE] = a_e[k]
        st[k, S_V] = speed[k]

    com = subtree_com[ids[I_ROOT]]
    p = np.empty(3)
    v = np.empty(3)
    for i in range(9):
        wrench[W_TAIL, i] = 0.0
    sc[C_TAIL_ANGLE] = 0.0
    sc[C_TAIL_LIFT] = 0.0
    sc[C_TAIL_SPEED] = 0.0
    bt = ids[I_TAIL]
    if bt >= 0:
        R = xmat[bt]
        for i in range(3):
            p[i] = xpos[bt, i] + R[3 * i] * prm[P_TAIL_AC_X]
        _point_velocity(cvel, bt, com, p, v)
        a0, a1, a2 = wind[0] - v[0], wind[1] - v[1], wind[2] - v[2]
        ux = R[0] * a0 + R[3] * a1 + R[6] * a2
        uz = R[2] * a0 + R[5] * a1 + R[8] * a2
        f = np.empty(2)
        sc[C_TAIL_ANGLE] = tail_lift(ux, uz, prm[P_RHO], prm[P_TAIL_AREA], prm[P_TAIL_CL0],
                                     prm[P_TAIL_CLA], prm[P_TAIL_AV], f)
        vt = np.sqrt(ux * ux + uz * uz)
        sc[C_TAIL_SPEED] = vt
        # signed lift along e_L = (u_z, -u_x) / V (up for air from ahead)
        sc[C_TAIL_LIFT] = (f[0] * uz - f[1] * ux) / vt if vt > 0.0 else 0.0
        for i in range(3):
            wrench[W_TAIL, i] = R[3 * i] * f[0] + R[3 * i + 2] * f[1]
            wrench[W_TAIL, 6 + i] = p[i]

    bf = ids[I_FUS]
    for i in range(3):
        p[i] = xpos[bf, i]
    _point_velocity(cvel, bf, com, p, v)
    u = np.empty(3)
    for i in range(3):
        u[i] = wind[i] - v[i]
    fd = np.empty(3)
    fuselage_drag(u, prm[P_RHO], prm[P_FUS_CDA], fd)
    for i in range(3):
        wrench[W_FUS, i] = fd[i]
        wrench[W_FUS, 3 + i] = 0.0
        wrench[W_FUS, 6 + i] = p[i]
