"""The per-step aerodynamics kernel of the passive callback (numba).

From MuJoCo's state of the wing, tail and fuselage bodies it forms every
strip's air velocity, runs the shared strip-load code of ``aero.loads``, sums
one wrench per wing (about its hinge), one for the tail and one for the
fuselage drag, and adds each to ``qfrc_passive`` as J^T [f; tau].

MuJoCo facts relied on (docs/mujoco_conventions.md; tests/sim prove them):
- xpos[b], xmat[b]: body frame origin and body-to-world rotation (row-major).
- cvel[b] = [omega; v] in world axes, v being the velocity of the point of b
  at subtree_com[body_rootid[b]]: a point p of b moves with
  v + omega x (p - subtree_com[root]).
- cdof[j] is dof j's motion in the same com-based form, so a wrench (f at p,
  tau) on a body does generalized work
  qfrc[j] = cdof[j, 3:] . f + cdof[j, :3] . (tau + (p - com) x f)
  over the body's chain of dofs (what mj_jac / mj_applyFT compute; doing it
  here saves four Python-to-C calls, ~6 us a step, and a test shows the
  result equals mj_applyFT).

The buffers ``ints``, ``static`` and ``out`` are laid out by
fwuav_mj.sim.layout (offsets in the ``ints`` header); fwuav_mj.sim.callback
fills them.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from numba import njit

import aero.kinematics
import aero.lag
import aero.loads
import aero.polar
import aero.simd
import aero.trig
import aero.twist
import aero.unsteady
import aero.wake
from aero.kinematics import cycle_phase, flap_state
from aero.loads import fuselage_drag, strip_loads, tail_lift, twist_at_stations
from aero.numba_cache import drop_stale_cache
from aero.twist import downstroke_weight
from fwuav_mj.sim import lateral_kernel, rigid_motion, section_kernel, unsteady_kernel, views, wind_kernel
from fwuav_mj.sim import layout as L
from fwuav_mj.sim.lateral_kernel import fin_wrench, fuselage_side_force
from fwuav_mj.sim.rigid_motion import axis_rotation, point_velocity, rigid_wing_terms
from fwuav_mj.sim.section_kernel import section_extremes
from fwuav_mj.sim.unsteady_kernel import unsteady_strip_state
from fwuav_mj.sim.views import c_view
from fwuav_mj.sim.wind_kernel import wind_at

# the modules whose kernels this one calls or whose constants it reads (aero.numba_cache)
CACHE_DEPENDENCIES = (aero.lag, aero.loads, aero.kinematics, aero.twist, aero.polar, aero.simd, aero.trig, aero.unsteady,
                      aero.wake, lateral_kernel, rigid_motion, section_kernel, unsteady_kernel, views, wind_kernel, L)
drop_stale_cache(__file__, CACHE_DEPENDENCIES)


def needs_compiling() -> bool:
    """True if the kernel is neither compiled in this process nor cached on
    disk: its first call will compile it (several seconds)."""
    if vehicle_loads.signatures:
        return False
    cache = Path(__file__).parent / "__pycache__"
    return not any(cache.glob("kernel.vehicle_loads-*.nbi"))


@njit(cache=True, inline="always")
def apply_wrench(cdof: np.ndarray, com: np.ndarray, chain: np.ndarray, wrench_row: np.ndarray, qfrc: np.ndarray) -> None:
    """qfrc += J^T [f; tau] for a wrench row (f, tau, point) on a dof chain."""
    f0, f1, f2 = wrench_row[0], wrench_row[1], wrench_row[2]
    r0, r1, r2 = wrench_row[6] - com[0], wrench_row[7] - com[1], wrench_row[8] - com[2]
    m0 = wrench_row[3] + r1 * f2 - r2 * f1
    m1 = wrench_row[4] + r2 * f0 - r0 * f2
    m2 = wrench_row[5] + r0 * f1 - r1 * f0
    for i in range(chain.shape[0]):
        j = chain[i]
        if j < 0:
            break
        qfrc[j] += (cdof[j, 0] * m0 + cdof[j, 1] * m1 + cdof[j, 2] * m2
                    + cdof[j, 3] * f0 + cdof[j, 4] * f1 + cdof[j, 5] * f2)


@njit(cache=True, inline="always")
def wing_poses(xpos: np.ndarray, xmat: np.ndarray, cvel: np.ndarray, com: np.ndarray, ids: np.ndarray, prm: np.ndarray,
               phi: float, phi_dot: float, pose: np.ndarray, Rh: np.ndarray) -> None:
    """Each wing's frame: pose[w] = R (9, row-major, wing to world), origin (3),
    angular velocity (3), origin velocity (3); world frame. Rh (9,): scratch.

    Multibody: MuJoCo's state of the wing bodies. Rigid: the fuselage's state
    with the wing turned by the prescribed phi_w about its hinge axis.
    """
    for w in range(2):
        if prm[L.P_RIGID] == 0.0:
            b = ids[L.I_WING_L] if w == 0 else ids[L.I_WING_R]
            for i in range(9):
                pose[w, i] = xmat[b, i]
            for i in range(3):
                pose[w, 9 + i] = xpos[b, i]
                pose[w, 12 + i] = cvel[b, i]
            point_velocity(cvel, b, com, xpos[b], pose[w, 15:18])
        else:
            bf = ids[L.I_FUS]
            Rf = xmat[bf]
            axis = prm[L.P_AXIS + 3 * w:L.P_AXIS + 3 * w + 3]
            hinge = prm[L.P_HINGE + 3 * w:L.P_HINGE + 3 * w + 3]
            axis_rotation(axis, phi, Rh)
            for i in range(3):
                for j in range(3):
                    pose[w, 3 * i + j] = Rf[3 * i] * Rh[j] + Rf[3 * i + 1] * Rh[3 + j] + Rf[3 * i + 2] * Rh[6 + j]
                pose[w, 9 + i] = xpos[bf, i] + Rf[3 * i] * hinge[0] + Rf[3 * i + 1] * hinge[1] + Rf[3 * i + 2] * hinge[2]
                pose[w, 12 + i] = cvel[bf, i] + phi_dot * (Rf[3 * i] * axis[0] + Rf[3 * i + 1] * axis[1]
                                                            + Rf[3 * i + 2] * axis[2])
            point_velocity(cvel, bf, com, pose[w, 9:12], pose[w, 15:18])


@njit(cache=True, inline="always")
def _strip_air(R: tuple, omega: tuple, v_origin: tuple, rx: float, ry: float, wx: float, wy: float,
               wz: float) -> tuple[float, float]:
    """(u_x, u_z) of the strip point (rx, ry, 0) of a wing (rotation R, 9
    row-major, angular velocity omega and origin velocity, world) in the
    wind (wx, wy, wz) (strip_air_velocity)."""
    r0, r1, r2 = R[0] * rx + R[1] * ry, R[3] * rx + R[4] * ry, R[6] * rx + R[7] * ry
    w0, w1, w2 = omega
    a0 = wx - (v_origin[0] + w1 * r2 - w2 * r1)
    a1 = wy - (v_origin[1] + w2 * r0 - w0 * r2)
    a2 = wz - (v_origin[2] + w0 * r1 - w1 * r0)
    # R^T (world -> wing frame); keep chordwise (x) and normal (z).
    return R[0] * a0 + R[3] * a1 + R[6] * a2, R[2] * a0 + R[5] * a1 + R[8] * a2


@njit(cache=True, inline="always")
def strip_air_velocity(pose: np.ndarray, stat: np.ndarray, prm: np.ndarray, field: np.ndarray, u_x: np.ndarray,
                       u_z: np.ndarray) -> None:
    """Air velocity at every strip in its wing frame (chordwise u_x, normal u_z).

    Strip quarter-chord points sit at (r_x, r_y, 0) in their wing frame; a
    point p of a wing moves with v_origin + omega x (p - origin). The wind is
    the one at the strip's own position (fwuav_mj.sim.wind_kernel). Stations
    0..N-1 are the left wing, N..2N-1 the right (aero.lifting_line), so each
    wing's pose is read once; without a wind field the loop has no branch
    and vectorises.
    """
    n = stat.shape[1]
    half = n // 2
    for w in range(2):
        p = pose[w]
        R = (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8])
        omega, v_origin = (p[12], p[13], p[14]), (p[15], p[16], p[17])
        if field.shape[0] == 0:
            wx, wy, wz = wind_at(prm, field, 0.0)          # the steady wind
            for k in range(w * half, (w + 1) * half):
                u_x[k], u_z[k] = _strip_air(R, omega, v_origin, stat[L.T_RX, k], stat[L.T_RY, k], wx, wy, wz)
            continue
        for k in range(w * half, (w + 1) * half):
            rx, ry = stat[L.T_RX, k], stat[L.T_RY, k]
            wx, wy, wz = wind_at(prm, field, p[9] + (R[0] * rx + R[1] * ry))   # at the strip's world x
            u_x[k], u_z[k] = _strip_air(R, omega, v_origin, rx, ry, wx, wy, wz)


@njit(cache=True, inline="always")
def _strip_terms(aero: float, mid_chord: float, stat: np.ndarray, st: np.ndarray, k: int) -> tuple:
    """Strip k's force (x, z) and lever r_y in its wing frame and its moment
    about y (the non-circulatory force at mid_chord of the chord behind the
    strip point), the loads scaled by aero (0 or 1)."""
    gx = aero * st[L.S_FX, k]
    gz = aero * (st[L.S_FZ, k] + st[L.S_AMZ, k])
    my = mid_chord * stat[L.T_CHORD, k] * aero * st[L.S_AMZ, k] - stat[L.T_RX, k] * gz
    return gx, gz, stat[L.T_RY, k], my


@njit(cache=True, inline="always")
def _span_terms(aero: float, mid_chord: float, stat: np.ndarray, st: np.ndarray, k: int) -> tuple:
    """Strip k's span force f_y (wing frame) and its moment about z, acting
    at mid_chord of the chord behind the strip point, scaled by aero."""
    gy = aero * st[L.S_AMY, k]
    return gy, (stat[L.T_RX, k] - mid_chord * stat[L.T_CHORD, k]) * gy


@njit(cache=True, inline="always")
def wing_wrenches(xmat: np.ndarray, xpos: np.ndarray, ids: np.ndarray, prm: np.ndarray, stat: np.ndarray, st: np.ndarray,
                  pose: np.ndarray, phi: float, phi_ddot: float, wrench: np.ndarray, sc: np.ndarray) -> None:
    """One wrench per wing about its hinge (the wing body's origin), world axes.

    Sums the strips in the wing frame (strip at (r_x, r_y, 0), force
    (f_x, 0, f_z); the unsteady model's added mass also (0, f_y, 0) at
    mid-chord) and rotates to world once; the rigid mode adds its
    thesis terms (rigid_motion.rigid_wing_terms). Also the hinge moments sc[C_HINGE_*].
    """
    aero = prm[L.P_AERO]   # 0 or 1: the loads are still evaluated (logs), not applied
    n = stat.shape[1]
    # the unsteady model's non-circulatory force acts at mid-chord, c/4 behind the strip
    # point, and has a span part (the turning impulse, aero.unsteady)
    unsteady = prm[L.P_MODEL] == L.MODEL_UNSTEADY
    mid_chord = 0.25 if unsteady else 0.0
    # both wings in one pass (stations 0..N-1 left, N..2N-1 right), each summed
    # over its strips in ascending order: ten independent sums
    half = n // 2
    fxl = fzl = txl = tyl = tzl = fxr = fzr = txr = tyr = tzr = 0.0
    for i in range(half):
        gx, gz, ry, my = _strip_terms(aero, mid_chord, stat, st, i)
        fxl, fzl, txl, tyl, tzl = fxl + gx, fzl + gz, txl + ry * gz, tyl + my, tzl - ry * gx
        gx, gz, ry, my = _strip_terms(aero, mid_chord, stat, st, half + i)
        fxr, fzr, txr, tyr, tzr = fxr + gx, fzr + gz, txr + ry * gz, tyr + my, tzr - ry * gx
    fyl = fyr = 0.0
    if unsteady:    # the span force (0, f_y, 0) at mid-chord: no hinge moment
        for i in range(half):
            gy, gz_arm = _span_terms(aero, mid_chord, stat, st, i)
            fyl, tzl = fyl + gy, tzl + gz_arm
            gy, gz_arm = _span_terms(aero, mid_chord, stat, st, half + i)
            fyr, tzr = fyr + gy, tzr + gz_arm
    for wing in range(2):
        fx, fy, fz, tx, ty, tz = (fxl, fyl, fzl, txl, tyl, tzl) if wing == 0 else (fxr, fyr, fzr, txr, tyr, tzr)
        # tx is about the wing frame's x; the right wing's flap axis is -x.
        sc[L.C_HINGE_L if wing == 0 else L.C_HINGE_R] = tx if wing == 0 else -tx
        R = pose[wing, 0:9]
        row = L.W_WING_L if wing == 0 else L.W_WING_R
        for i in range(3):
            wrench[row, i] = R[3 * i] * fx + R[3 * i + 2] * fz
            if unsteady:
                wrench[row, i] += R[3 * i + 1] * fy
            wrench[row, 3 + i] = R[3 * i] * tx + R[3 * i + 1] * ty + R[3 * i + 2] * tz
            wrench[row, 6 + i] = pose[wing, 9 + i]
        if prm[L.P_RIGID] != 0.0:
            rigid_wing_terms(xmat[ids[L.I_FUS]], xpos[ids[L.I_FUS]], R, prm, phi, phi_ddot, wrench[row])


@njit(cache=True, inline="always")
def tail_wrench(xpos: np.ndarray, xmat: np.ndarray, cvel: np.ndarray, com: np.ndarray, ids: np.ndarray, prm: np.ndarray,
                field: np.ndarray, wrench: np.ndarray, sc: np.ndarray, scratch: np.ndarray) -> None:
    """The tail's lift at its aerodynamic centre from its own local air
    velocity (thesis eqs 5.11-5.15, docs/model.md), and its angle, signed lift
    and speed in sc; zeros without a tail."""
    aero = prm[L.P_AERO]
    for i in range(9):
        wrench[L.W_TAIL, i] = 0.0
    sc[L.C_TAIL_ANGLE] = 0.0
    sc[L.C_TAIL_LIFT] = 0.0
    sc[L.C_TAIL_SPEED] = 0.0
    bt = ids[L.I_TAIL]
    if bt < 0:
        return
    p, v, f = scratch[0:3], scratch[3:6], scratch[9:11]
    R = xmat[bt]
    for i in range(3):
        p[i] = xpos[bt, i] + R[3 * i] * prm[L.P_TAIL_AC_X]
    point_velocity(cvel, bt, com, p, v)
    wx, wy, wz = wind_at(prm, field, p[0])
    a0, a1, a2 = wx - v[0], wy - v[1], wz - v[2]
    ux = R[0] * a0 + R[3] * a1 + R[6] * a2
    uz = R[2] * a0 + R[5] * a1 + R[8] * a2
    sc[L.C_TAIL_ANGLE] = tail_lift(ux, uz, prm[L.P_RHO], prm[L.P_TAIL_AREA], prm[L.P_TAIL_CL0],
                                 prm[L.P_TAIL_CLA], prm[L.P_TAIL_AV], f)
    vt = np.sqrt(ux * ux + uz * uz)
    sc[L.C_TAIL_SPEED] = vt
    # signed lift along e_L = (u_z, -u_x) / V (up for air from ahead)
    sc[L.C_TAIL_LIFT] = (f[0] * uz - f[1] * ux) / vt if vt > 0.0 else 0.0
    for i in range(3):
        wrench[L.W_TAIL, i] = aero * (R[3 * i] * f[0] + R[3 * i + 2] * f[1])
        wrench[L.W_TAIL, 6 + i] = p[i]


@njit(cache=True, inline="always")
def fuselage_wrench(xpos: np.ndarray, cvel: np.ndarray, com: np.ndarray, ids: np.ndarray, prm: np.ndarray, field: np.ndarray,
                    wrench: np.ndarray, sc: np.ndarray, scratch: np.ndarray) -> None:
    """Fuselage drag (thesis eq 5.1) at the fuselage body's origin; the wind
    there into sc[C_WIND:C_WIND + 3] (the air data's reference)."""
    bf = ids[L.I_FUS]
    p, v, u = scratch[0:3], scratch[3:6], scratch[6:9]
    for i in range(3):
        p[i] = xpos[bf, i]
    point_velocity(cvel, bf, com, p, v)
    wind = sc[L.C_WIND:L.C_WIND + 3]
    wind[0], wind[1], wind[2] = wind_at(prm, field, p[0])
    for i in range(3):
        u[i] = wind[i] - v[i]
    fuselage_drag(u, prm[L.P_RHO], prm[L.P_FUS_CDA], v)
    aero = prm[L.P_AERO]
    for i in range(3):
        wrench[L.W_FUS, i] = aero * v[i]
        wrench[L.W_FUS, 3 + i] = 0.0
        wrench[L.W_FUS, 6 + i] = p[i]


@njit(cache=True, inline="always")
def extra_moments(xmat: np.ndarray, cvel: np.ndarray, ids: np.ndarray, prm: np.ndarray, wrench: np.ndarray) -> None:
    """The named damping options, as moments on the fuselage row: the pitch
    rate damping -c q (thesis §5.1.3) and the gyroscopic correction of
    eq 5.17's doubled I_yy (rigid model)."""
    bf = ids[L.I_FUS]
    Rf = xmat[bf]
    q = cvel[bf, 0] * Rf[1] + cvel[bf, 1] * Rf[4] + cvel[bf, 2] * Rf[7]   # omega . y_b
    if prm[L.P_PITCH_DAMPING] != 0.0:
        for i in range(3):
            wrench[L.W_FUS, 3 + i] -= prm[L.P_PITCH_DAMPING] * q * Rf[3 * i + 1]
    if prm[L.P_EQ517_IYY] != 0.0:
        # Eq 5.17's -q_dot I_yy is the rigid body's I_yy doubled (fwuav_mj.sim.model),
        # which also adds I_yy q (omega x y_b) to the gyroscopic terms of the
        # roll and yaw equations; this moment takes it out again.
        w0, w1, w2 = cvel[bf, 0], cvel[bf, 1], cvel[bf, 2]
        y0, y1, y2 = Rf[1], Rf[4], Rf[7]
        c = prm[L.P_EQ517_IYY] * q
        wrench[L.W_FUS, 3] += c * (w1 * y2 - w2 * y1)
        wrench[L.W_FUS, 4] += c * (w2 * y0 - w0 * y2)
        wrench[L.W_FUS, 5] += c * (w0 * y1 - w1 * y0)


@njit(cache=True, inline="always")
def strip_state(t: float, xpos: np.ndarray, xmat: np.ndarray, cvel: np.ndarray, com: np.ndarray, act: np.ndarray,
                userdata: np.ndarray, ints: np.ndarray, static: np.ndarray, out: np.ndarray, st: np.ndarray, sc: np.ndarray,
                pose: np.ndarray, field: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Flap state, wing poses, every strip's air velocity and twist, and the
    strip loads, into st and sc (rows of fwuav_mj.sim.layout); field: the
    wind field, rot: scratch (9,). Returns the static station rows."""
    n = ints[L.H_N_STATIONS]
    prm = static[:L.N_PRM]
    stat = c_view(static, ints[L.H_STAT], (L.N_STAT, n))
    half = n // 2
    g_halves = c_view(static, ints[L.H_G], (2, half, half))
    n_phi = ints[L.H_N_PHI_MAX]
    tw_grid = c_view(static, ints[L.H_GRID], (2, n_phi))
    tw_tab = c_view(static, ints[L.H_TABLE], (2, n_phi, n))
    ids = ints[L.N_HEADER:L.N_HEADER + L.N_IDS]
    nh = ints[L.H_N_HARM]
    t_flap, phase0 = t - prm[L.P_FLAP_T0], prm[L.P_FLAP_PHASE0]
    phi, phi_dot, phi_ddot = flap_state(t_flap, prm[L.P_FOURIER:L.P_FOURIER + nh + 1],
                                        prm[L.P_FOURIER + nh + 1:L.P_FOURIER + 2 * nh + 1], prm[L.P_OMEGA], phase0)
    phase = cycle_phase(t_flap, prm[L.P_OMEGA], phase0)
    w_down = downstroke_weight(phase, prm[L.P_TOP], prm[L.P_BOT], prm[L.P_BLEND])
    sc[L.C_PHI], sc[L.C_PHI_DOT], sc[L.C_PHI_DDOT], sc[L.C_W_DOWN] = phi, phi_dot, phi_ddot, w_down
    wing_poses(xpos, xmat, cvel, com, ids, prm, phi, phi_dot, pose, rot)
    strip_air_velocity(pose, stat, prm, field, st[L.S_UX], st[L.S_UZ])
    n_dn, n_up = ints[L.H_N_PHI_DOWN], ints[L.H_N_PHI_UP]
    twist_at_stations(phi, w_down, tw_grid[0, :n_dn], tw_tab[0, :n_dn], tw_grid[1, :n_up],
                      tw_tab[1, :n_up], st[L.S_TWIST])
    hddot = st[L.S_HDDOT]
    span_y = stat[L.T_SPAN_Y]
    for k in range(n):
        hddot[k] = span_y[k] * phi_ddot
    if prm[L.P_MODEL] != L.MODEL_UNSTEADY:
        strip_loads(st[L.S_UX], st[L.S_UZ], st[L.S_TWIST], g_halves, stat[L.T_W_PER_GAMMA], stat[L.T_CHORD], stat[L.T_WIDTH],
                    prm[L.P_RHO], prm[L.P_CD0], hddot, st[L.S_FX], st[L.S_FZ], st[L.S_AMZ], st[L.S_GAMMA],
                    st[L.S_AI], st[L.S_AE], st[L.S_V])
        return stat
    unsteady_strip_state(t, act, userdata, ints, static, out, st, sc, stat, pose, tw_grid, tw_tab, n_dn, n_up, g_halves,
                         hddot)
    return stat


@njit(cache=True, error_model="numpy")
def vehicle_loads(t: float, xpos: np.ndarray, xmat: np.ndarray, cvel: np.ndarray, subtree_com: np.ndarray, cdof: np.ndarray,
                  qfrc: np.ndarray, act: np.ndarray, userdata: np.ndarray, ints: np.ndarray, static: np.ndarray,
                  out: np.ndarray) -> None:
    """All aerodynamic wrenches of the vehicle at time t (module docstring).

    MuJoCo arrays: xpos, xmat, cvel, subtree_com, cdof, qfrc (qfrc_passive,
    receives the wrenches when prm[L.P_APPLY] != 0), act (d.act: the
    unsteady model's states; their rates go to the "rates" block), userdata
    (d.userdata: the unsteady lifting line's warm start). ints,
    static, out: the buffers of fwuav_mj.sim.layout.
    """
    n = ints[L.H_N_STATIONS]
    prm = static[:L.N_PRM]
    ids = ints[L.N_HEADER:L.N_HEADER + L.N_IDS]
    # views of the buffers (fwuav_mj.sim.views: no reshape call, no allocation)
    chains = c_view(ints, L.N_HEADER + L.N_IDS, (L.N_WRENCH, ints[L.H_NV]))
    wrench = c_view(out, 0, (L.N_WRENCH, L.WRENCH_WIDTH))
    st = c_view(out, ints[L.H_ST], (L.N_ST, n))
    sc = out[ints[L.H_SC]:ints[L.H_RATES]]
    com = subtree_com[ids[L.I_ROOT]]
    field = c_view(static, ints[L.H_WIND], ((ints[L.H_WIND_END] - ints[L.H_WIND]) // 3, 3))
    k0 = ints[L.H_SCRATCH]
    pose = c_view(out, k0 + L.K_POSE, (2, L.POSE_WIDTH))
    scratch = out[k0 + L.K_PARTS:k0 + L.K_PARTS + L.N_PART_SCRATCH]   # points, velocities, air velocity, tail force
    rot = out[k0 + L.K_ROTATION:k0 + L.K_ROTATION + 9]
    stat = strip_state(t, xpos, xmat, cvel, com, act, userdata, ints, static, out, st, sc, pose, field, rot)
    section_extremes(prm, stat, st, sc)
    wing_wrenches(xmat, xpos, ids, prm, stat, st, pose, sc[L.C_PHI], sc[L.C_PHI_DDOT], wrench, sc)
    tail_wrench(xpos, xmat, cvel, com, ids, prm, field, wrench, sc, scratch)
    fin_wrench(xpos, xmat, cvel, com, ids, prm, field, wrench, sc, scratch)
    fuselage_wrench(xpos, cvel, com, ids, prm, field, wrench, sc, scratch)
    fuselage_side_force(xmat, ids, prm, wrench, scratch)
    extra_moments(xmat, cvel, ids, prm, wrench)
    if prm[L.P_APPLY] != 0.0:
        for row in range(L.N_WRENCH):
            apply_wrench(cdof, com, chains[row], wrench[row], qfrc)
