"""Strip, tail and fuselage loads in vector form (thesis sections 3.3, 5.1, 5.2).

These are numba ``njit`` kernels so that the MuJoCo passive callback can call
them every step at a few microseconds; they are plain functions of arrays and
are called the same way from Python (held-fixed evaluation, tests).

Wing frame (per wing, see aero.flow): x chordwise forward, y outboard, z wing
normal. A station's air velocity relative to it, with the spanwise part
dropped, is (u_x, u_z); V = |(u_x, u_z)|.
  inflow  = atan2(u_z, -u_x)                   (positive with air from below)
  alpha_g = inflow + theta_gt
  Gamma   = G (alpha_g V)  (lifting line, aero.lifting_line, evaluated
            through its mirror blocks)
  w       = alpha_g V - 2 Gamma / (a0 c)  (its section law; the same as W (alpha_g V))
  drag direction e_D = (u_x, u_z) / V (along the air's motion)
  lift direction e_L = (u_z, -u_x) / V (normal to it, up for air from ahead)
Per span, Kutta-Joukowski with the downwash w tilting the lift back by
alpha_i = w / V, plus profile drag:
  F' = rho Gamma (V e_L + w e_D) + 0.5 rho V^2 c c_d0 e_D
Added mass (eq 3.17), along the wing normal: F'_am = -(pi/4) rho c^2 h_ddot.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

import aero.simd
import aero.trig
from aero.numba_cache import drop_stale_cache
from aero.simd import LANES, Vec4Type, vlane, vload, vmuladd, vzero
from aero.trig import atan2

# the modules whose kernels or constants these kernels compile in (aero.numba_cache)
drop_stale_cache(__file__, (aero.simd, aero.trig))

QUARTER_PI = 0.25 * math.pi


@njit(cache=True, inline="always")
def table_interval(grid: np.ndarray, phi_rad: float) -> tuple[int, float]:
    """(i, t): phi_rad lies t of the way from grid[i] to grid[i + 1] of an
    ascending grid, clamped to its ends (t = 0 at the first node, 1 at the last)."""
    m = grid.shape[0]
    if phi_rad <= grid[0]:
        return 0, 0.0
    if phi_rad >= grid[m - 1]:
        return m - 2, 1.0
    i = np.searchsorted(grid, phi_rad) - 1
    return i, (phi_rad - grid[i]) / (grid[i + 1] - grid[i])


@njit(cache=True, inline="always")
def twist_at_stations(phi_rad: float, w_down: float, phi_down: np.ndarray, table_down: np.ndarray,
                      phi_up: np.ndarray, table_up: np.ndarray, out: np.ndarray) -> None:
    """theta_gt at all stations for flap angle phi_rad, blended by w_down.

    phi_*: (nphi,) ascending grids; table_*: (nphi, n) twist at the stations
    (from TwistTable.at_stations). Linear in phi; phi is clamped to the grid,
    whose coverage of the flap range is checked when the table is built.
    out[k] = w_down theta_down + (1 - w_down) theta_up, in one pass.
    """
    i, t = table_interval(phi_down, phi_rad)
    m, u = table_interval(phi_up, phi_rad)
    w_up = 1.0 - w_down
    for k in range(out.shape[0]):
        down = (1.0 - t) * table_down[i, k] + t * table_down[i + 1, k]
        up = (1.0 - u) * table_up[m, k] + u * table_up[m + 1, k]
        out[k] = w_down * down + w_up * up


@njit(cache=True, inline="always")
def _table_slope(grid: np.ndarray, phi_rad: float, phi_dot_radps: float) -> tuple[int, float, float]:
    """(i, t, dphi): the table interval of phi_rad and phi_dot over its width
    (0 where phi is clamped to the grid)."""
    inside = grid[0] < phi_rad < grid[grid.shape[0] - 1]
    i, t = table_interval(grid, phi_rad)
    return i, t, phi_dot_radps / (grid[i + 1] - grid[i]) if inside else 0.0


@njit(cache=True)
def twist_rate_at_stations(phi_rad: float, phi_dot_radps: float, w_down: float, w_down_rate_per_s: float,
                           phi_down: np.ndarray, table_down: np.ndarray, phi_up: np.ndarray, table_up: np.ndarray,
                           out: np.ndarray) -> None:
    """d theta_gt / dt at all stations (rad/s): the time derivative of
    twist_at_stations, exactly, for a flap state (phi, phi_dot) and the
    blend weight's rate (1/s): sum_s w_s (d theta_s / d phi) phi_dot +
    w_dot (theta_down - theta_up). The slope is the table interval's (0
    where phi is clamped to the grid)."""
    i, t, di = _table_slope(phi_down, phi_rad, phi_dot_radps)
    m, u, dm = _table_slope(phi_up, phi_rad, phi_dot_radps)
    w_up, w_up_rate = 1.0 - w_down, -w_down_rate_per_s
    for k in range(out.shape[0]):
        down = (1.0 - t) * table_down[i, k] + t * table_down[i + 1, k]
        up = (1.0 - u) * table_up[m, k] + u * table_up[m + 1, k]
        rate_down = w_down * (table_down[i + 1, k] - table_down[i, k]) * di + w_down_rate_per_s * down
        rate_up = w_up * (table_up[m + 1, k] - table_up[m, k]) * dm + w_up_rate * up
        out[k] = rate_down + rate_up


@njit(cache=True, inline="always")
def _store_rows(out: np.ndarray, k: int, s: Vec4Type, a: Vec4Type) -> None:
    """Rows k..k+3 of the left half and their mirrors from the symmetric and
    antisymmetric partial sums."""
    n2 = out.shape[0]
    for i in range(LANES):
        si, ai = vlane(s, i), vlane(a, i)
        out[k + i] = si + ai
        out[n2 - 1 - k - i] = si - ai


@njit(cache=True, inline="always")
def _rows16(halves: np.ndarray, x: np.ndarray, k: int, out: np.ndarray) -> None:
    """Rows k..k+15 (and mirrors) of mirror_matvec: eight partial-sum vectors
    stay in registers while the j loop streams the blocks' rows once."""
    n2 = x.shape[0]
    n = n2 // 2
    s0 = s1 = s2 = s3 = a0 = a1 = a2 = a3 = vzero()
    for j in range(n):
        sj = x[j] + x[n2 - 1 - j]
        aj = x[j] - x[n2 - 1 - j]
        s0 = vmuladd(s0, vload(halves[0], j, k), sj)
        s1 = vmuladd(s1, vload(halves[0], j, k + 4), sj)
        s2 = vmuladd(s2, vload(halves[0], j, k + 8), sj)
        s3 = vmuladd(s3, vload(halves[0], j, k + 12), sj)
        a0 = vmuladd(a0, vload(halves[1], j, k), aj)
        a1 = vmuladd(a1, vload(halves[1], j, k + 4), aj)
        a2 = vmuladd(a2, vload(halves[1], j, k + 8), aj)
        a3 = vmuladd(a3, vload(halves[1], j, k + 12), aj)
    _store_rows(out, k, s0, a0)
    _store_rows(out, k + 4, s1, a1)
    _store_rows(out, k + 8, s2, a2)
    _store_rows(out, k + 12, s3, a3)


@njit(cache=True, inline="always")
def _rows4(halves: np.ndarray, x: np.ndarray, k: int, out: np.ndarray) -> None:
    """Rows k..k+3 (and mirrors) of mirror_matvec (as _rows16)."""
    n2 = x.shape[0]
    n = n2 // 2
    s = a = vzero()
    for j in range(n):
        s = vmuladd(s, vload(halves[0], j, k), x[j] + x[n2 - 1 - j])
        a = vmuladd(a, vload(halves[1], j, k), x[j] - x[n2 - 1 - j])
    _store_rows(out, k, s, a)


@njit(cache=True, inline="always")
def _row1(halves: np.ndarray, x: np.ndarray, k: int, out: np.ndarray) -> None:
    """Row k (and its mirror) of mirror_matvec, in scalars (N < 4 only)."""
    n2 = x.shape[0]
    n = n2 // 2
    s = a = 0.0
    for j in range(n):
        s += halves[0, j, k] * (x[j] + x[n2 - 1 - j])
        a += halves[1, j, k] * (x[j] - x[n2 - 1 - j])
    out[k], out[n2 - 1 - k] = s + a, s - a


@njit(cache=True, inline="always")
def mirror_matvec(halves: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out = M x from the mirror blocks of M (the lifting line's G).

    halves: (2, N, N) C-contiguous, from aero.lifting_line.mirror_halves,
    each block stored transposed (row j holds column j). x and out (2N,),
    lifting-line station order.

    Every output is the sum over j ascending of its block's term in j,
    starting from 0, each term a multiply then an add: a fixed order that
    does not depend on memory alignment or on the process (no fastmath
    reassociation). The rows are done sixteen (then four) at a time with
    their partial sums in registers (aero.simd), so that the blocks are read
    once and nothing is allocated; the last block of four may overlap the
    one before it, which writes the same values again.
    """
    n = x.shape[0] // 2
    if n < LANES:
        for r in range(n):
            _row1(halves, x, r, out)
        return
    k = 0
    while k + 4 * LANES <= n:
        _rows16(halves, x, k, out)
        k += 4 * LANES
    while k < n:
        _rows4(halves, x, min(k, n - LANES), out)
        k += LANES


@njit(cache=True, inline="always", error_model="numpy")
def strip_loads(u_x: np.ndarray, u_z: np.ndarray, twist_rad: np.ndarray, G_halves: np.ndarray,
                w_per_gamma: np.ndarray, chord_m: np.ndarray, width_m: np.ndarray, rho: float, cd0: float,
                hddot_mps2: np.ndarray, f_x: np.ndarray, f_z: np.ndarray, am_z: np.ndarray, gamma: np.ndarray,
                alpha_i: np.ndarray, alpha_e: np.ndarray, speed: np.ndarray) -> None:
    """Loads on all 2N lifting-line stations, each in its wing frame.

    Inputs, (2N,): u_x, u_z air velocity [m/s], twist_rad [rad], chord_m,
    width_m [m], hddot_mps2 heave acceleration along the wing normal [m/s^2].
    G_halves: (2, N, N) mirror blocks of the lifting line's G
    (LiftingLine.G_halves); w_per_gamma (2N,): its downwash per circulation
    2 / (a0 c) [1/m] (LiftingLine.downwash_per_circulation), so that
    w = alpha_g V - w_per_gamma Gamma. rho [kg/m^3], cd0 [-].
    Outputs, (2N,), written in place: f_x, f_z aerodynamic strip force
    (chordwise, normal) [N] (per strip: times the width); am_z added-mass
    force along the normal [N]; gamma [m^2/s]; alpha_i, alpha_e [rad];
    speed [m/s]. alpha_e and f_x are used as scratch before their final values.
    Both loops have no call and no branch (aero.trig.atan2, selects), so they vectorise.
    """
    n = u_x.shape[0]
    for k in range(n):
        v = math.sqrt(u_x[k] * u_x[k] + u_z[k] * u_z[k])
        speed[k] = v
        alpha_g = atan2(u_z[k], -u_x[k]) + twist_rad[k]
        alpha_e[k] = alpha_g
        f_x[k] = alpha_g * v                      # right-hand side alpha_g V
    mirror_matvec(G_halves, f_x, gamma)
    for k in range(n):
        v = speed[k]
        w = f_x[k] - w_per_gamma[k] * gamma[k]    # the section law Gamma = 0.5 a0 c (alpha_g V - w)
        moving = v > 1e-9                          # selects, not branches: the loop vectorises
        v_or_1 = v if moving else 1.0
        ai = w / v_or_1 if moving else 0.0
        drag_over_v = rho * gamma[k] * w / v_or_1 + 0.5 * rho * v * chord_m[k] * cd0 if moving else 0.0
        alpha_i[k] = ai
        alpha_e[k] -= ai
        dy = width_m[k]
        # rho Gamma V e_L = rho Gamma (u_z, -u_x); drag terms along (u_x, u_z)
        f_x[k] = (rho * gamma[k] * u_z[k] + drag_over_v * u_x[k]) * dy
        f_z[k] = (-rho * gamma[k] * u_x[k] + drag_over_v * u_z[k]) * dy
        am_z[k] = -QUARTER_PI * rho * chord_m[k] * chord_m[k] * hddot_mps2[k] * dy


@njit(cache=True, inline="always")
def tail_lift(u_x: float, u_z: float, rho: float, area_m2: float, cl0: float, cla_per_rad: float,
              wake_factor: float, out: np.ndarray) -> float:
    """Tail lift (eqs 5.11, 5.12) in the tail frame; returns the tail angle.

    (u_x, u_z): air velocity at the tail's aerodynamic centre in the tail
    frame (x along the tail chord, forward; z its normal), m/s. The tail angle
    theta_t is the angle of the flow from the tail chord, so it holds the
    setting angle and the pitch-rate and heave increments of eqs 5.13-5.15.
    L = 0.5 rho (a_v V)^2 A (C_Lt0 + C_Lta theta_t), normal to the local flow
    (tail drag neglected, thesis section 5.2.2). out: (2,) force (x, z) [N].
    """
    v2 = u_x * u_x + u_z * u_z
    theta_t = math.atan2(u_z, -u_x)
    if v2 < 1e-18:
        out[0] = 0.0
        out[1] = 0.0
        return theta_t
    v = math.sqrt(v2)
    lift = 0.5 * rho * wake_factor * wake_factor * v2 * area_m2 * (cl0 + cla_per_rad * theta_t)
    out[0] = lift * u_z / v
    out[1] = -lift * u_x / v
    return theta_t


@njit(cache=True, inline="always")
def fuselage_drag(u: np.ndarray, rho: float, drag_area_m2: float, out: np.ndarray) -> None:
    """Fuselage drag (eq 5.1) along the air velocity u (3,) relative to it, N."""
    v = math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    q = 0.5 * rho * v * drag_area_m2
    for i in range(3):
        out[i] = q * u[i]


def wing_inertia_force_n(wing_mass_kg: float, cg_from_hinge_m: float,
                         phi_ddot_radps2: float | np.ndarray) -> float | np.ndarray:
    """Eq 3.18: F_zwi = -m_w r phi_w_ddot, per wing, N (rigid-body mode only)."""
    return -wing_mass_kg * cg_from_hinge_m * np.asarray(phi_ddot_radps2)
