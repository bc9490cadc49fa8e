"""Unsteady lifting line: wake lag, dynamic stall and added mass per strip.

The ``unsteady`` aerodynamic model (docs/model.md). Per strip k, in its wing
frame (aero.loads: x chordwise forward, z wing normal; air velocity (u_x,
u_z) at the quarter chord, V its magnitude):

1. Quasi-steady angle from the 3/4-chord normal velocity:
       alpha_qs = inflow + theta_gt + (c/2) alpha_dot_p / V,
   alpha_dot_p the section's nose-up pitch rate (twist rate plus the wing
   frame's rotation); the plunge is in the inflow.
2. Wake lag, one of two kinds (aero.lag):
   - the vortex wake (aero.wake): the 3-D shed and trailing wake's upwash
     u = sum_m C_m (z_m - Gamma) on top of the lifting line, with states
     z_m, dz_m/dt = (U / l_m) (Gamma - z_m), U the chordwise flow at the
     strip (max(-u_x, 0), the speed its wake leaves at; a strip flying
     backwards sheds nothing); alpha_circ = alpha_qs and
     the lifting line's product is G' (alpha V + sum_m C_m z_m);
   - a per-strip lag of the angle (Wagner's function as exponentials):
     states x_i with dx_i/dt = b_i (2V/c) (A_i alpha_qs - x_i) and
         alpha_circ = (1 - A_1 - A_2) alpha_qs + x_1 + x_2,
     Jones' 2-D coefficients, or Jones' finite-span form C'(k) (one state,
     DeLaurier 1993) whose steady part AR/(2+AR) the lifting line supplies.
3. Nonlinear lifting line: Gamma = 0.5 V c c_l(alpha_circ - alpha0 - w/V, f)
   with the trailing vortices' downwash w of aero.lifting_line (less the
   vortex wake's upwash), or Weissinger's line (aero.weissinger: w at
   3/4 chord, the same form), solved by
   alpha corrections (decambering): the linear solution for the corrected
   angles, a correction r/a0 per strip from the section's residual r, until
   max |r| <= tolerance; warm-started from the last call's corrections.
4. Dynamic stall (Goman-Khrabrov): the attached fraction f of aero.polar is a
   state, tau1 (c/2V) df/dt = f_static(alpha_E - tau2 (c/2V) alpha_dot) - f.
5. Loads per span: the section's normal and suction forces 0.5 rho V^2 c
   (c_n, c_c) at alpha_E in the axes of its zero-lift line (so the suction
   follows the lagged angle, as in Garrick's thrust); with Weissinger's
   line turned forward by atan((B Gamma)/V), from the 3/4-chord wash to the
   quarter-chord line's, where the Kutta-Joukowski force acts; profile drag
   0.5 rho V^2 c c_d0 along the effective flow (the local flow turned by the
   induced angle w/V), and the non-circulatory force at mid-chord along the
   section normal,
       (pi/4) rho c^2 (V alpha_dot_p - h_ddot),
   h_ddot the heave acceleration along the normal (the pitch acceleration
   term is left out: the twist tables are piecewise linear in phi_w), with
   the 2-D plate's added mass scaled by the wing's 3-D factor kappa for the
   flap mode (aero.added_mass: 0.78 on the test wing, 0.83 on Cleo 1.1).
   That is the rate of the section's added-mass impulse m_a u_n n (m_a =
   kappa (pi/4) rho c^2 per span, u_n the air's normal velocity at
   mid-chord) with the normal held. As the normal turns (omega its frame's
   rotation) the section's impulse turns with it: the added mass's and the
   bound vortex's, whose ring on the plate (from the quarter-chord line to
   the trailing edge, area A_b = (3/4) c per span) carries -rho Gamma A_b n.
   The force of that turn, (m_a u_n + rho Gamma A_b)(omega x n), is kept in
   its span part, am_y: without it a flapping wing whose stroke is not
   symmetric gets a mean vertical force of order (m_a u_n + rho Gamma
   A_b) phi_dot sin phi_w per strip that the fluid's momentum does not
   allow (the added mass alone: m_a r <phi_dot^2 sin phi_w>, where a body's
   periodic motion in potential flow gives none). Its chordwise part (times
   the pitch rate) belongs to 2-D theory's leading-edge suction and normal
   force, which the terms above model.

States per strip (rows of the (N_STATES, 2N) state array): two lag angles
(rad) or the vortex wake's two filtered circulations (m^2/s), and f (-).
Pure numba; SI units, angles in rad.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

import aero.lag
import aero.loads
import aero.polar
import aero.simd
import aero.trig
import aero.wake
from aero.lag import LAG_A1, LAG_A2, LAG_B1, LAG_B2, LAG_WAKE
from aero.loads import mirror_matvec
from aero.numba_cache import drop_stale_cache
from aero.polar import PL_A0, PL_ALPHA0, PL_CD0, forces_from_trig, lift_and_slope, static_fraction
from aero.trig import atan2, sincos
from aero.wake import wake_upwash

# the modules whose kernels or constants these kernels compile in (aero.numba_cache)
drop_stale_cache(__file__, (aero.lag, aero.loads, aero.polar, aero.simd, aero.trig, aero.wake))

X_LAG1, X_LAG2, X_ATTACHED = range(3)
N_STATES = 3
# the solver, stall-lag and added-mass vector (U_AM_FACTOR: the strips' 3-D added
# mass over strip theory's, aero.added_mass)
U_TAU1, U_TAU2, U_TOL, U_MAX_ITER, U_AM_FACTOR = range(5)
N_UNSTEADY = 5
# the bound vortex's ring on the plate, from the quarter-chord line to the trailing
# edge, as a fraction of the chord: the area whose impulse turns with the wing
BOUND_RING_CHORDS = 0.75
N_SCRATCH_ROWS = 8      # rows of the kernel's (N_SCRATCH_ROWS, 2N) scratch
# The update of the angle corrections is a Newton step for a strip whose own
# downwash angle is KAPPA c_l (a finite wing's low spanwise modes have about
# 1/(pi AR) = 0.06, its high ones more): a damped, stable choice measured to
# need 1-2 iterations a step in flapping flight (docs/model.md).
KAPPA = 0.2


def rest_states(alpha_qs_rad: np.ndarray, alpha_e_rad: np.ndarray, lag: np.ndarray, polar: np.ndarray,
                states: np.ndarray, gamma_m2ps: np.ndarray) -> None:
    """The states at rest for held inputs (every rate zero) into states
    (N_STATES, 2N): lag states A_i alpha_qs (the vortex wake's: the
    circulation gamma_m2ps) and f = f_static(alpha_e - alpha0), for
    alpha_qs, alpha_e (2N,), rad. alpha_e and gamma depend on the states,
    so callers alternate this with an evaluation to a fixed point."""
    if lag[LAG_WAKE] != 0.0:
        states[X_LAG1] = gamma_m2ps
        states[X_LAG2] = gamma_m2ps
    else:
        states[X_LAG1] = lag[LAG_A1] * alpha_qs_rad
        states[X_LAG2] = lag[LAG_A2] * alpha_qs_rad
    states[X_ATTACHED] = [static_fraction(a - polar[PL_ALPHA0], polar) for a in alpha_e_rad]


@njit(cache=True, error_model="numpy")
def unsteady_strip_loads(u_x: np.ndarray, u_z: np.ndarray, twist_rad: np.ndarray, pitch_rate_radps: np.ndarray,
                         hddot_mps2: np.ndarray, spin_radps: np.ndarray, states: np.ndarray, G_halves: np.ndarray,
                         tilt_halves: np.ndarray,
                         wake_v: np.ndarray, wake_ut: np.ndarray, w_per_gamma: np.ndarray, chord_m: np.ndarray,
                         width_m: np.ndarray, rho: float, polar: np.ndarray, lag: np.ndarray, solver: np.ndarray,
                         correction: np.ndarray, f_x: np.ndarray, f_z: np.ndarray, am_z: np.ndarray,
                         am_y: np.ndarray, gamma: np.ndarray, alpha_i: np.ndarray, alpha_e: np.ndarray, speed: np.ndarray,
                         alpha_qs: np.ndarray, section_cl: np.ndarray, rates: np.ndarray, scratch: np.ndarray) -> int:
    """Loads and state rates of all 2N stations (module docstring).

    Inputs (2N,): u_x, u_z air velocity [m/s]; twist_rad [rad];
    pitch_rate_radps: the section's nose-up pitch rate [rad/s]; hddot_mps2
    heave acceleration along the normal [m/s^2]; chord_m, width_m [m].
    spin_radps (4,): the angular velocity of each wing's frame about its
    chordwise x and normal z axes [rad/s], (x, z) of the left wing (stations
    0..N-1), then of the right, in those frames' own axes.
    states (N_STATES, 2N): two lag angles [rad] (the vortex wake's: two
    filtered circulations [m^2/s]) and the attached fraction f.
    G_halves: the mirror blocks of the matrix the lifting line solves with
    (WingPair.solve_halves: G, or G' for the vortex wake), and
    w_per_gamma its 2 / (a0 c) [1/m] (both built with the polar's
    a0: w = rhs - w_per_gamma Gamma); tilt_halves: Weissinger's tilt B as
    mirror blocks (aero.lifting_line.WeissingerLine; (2, 0, 0) for
    Prandtl's line, which turns nothing); wake_v, wake_ut: the vortex wake's
    C_1, C_2 as low-rank mirror factors [1/m] (aero.wake.vortex_wake; read
    only with the vortex wake).
    polar (N_POLAR,), lag (N_LAG,), solver (N_UNSTEADY,: with the 3-D added-mass factor).
    correction (2N,): the angle corrections [rad], read as the warm start and
    left converged. Outputs (2N,), written: f_x, f_z aerodynamic strip force
    [N] (non-circulatory x part included); am_z non-circulatory force along
    the wing normal [N]; am_y the force along the span (wing frame y) of
    the section's turning impulse, added mass and bound vortex [N];
    gamma [m^2/s]; alpha_i, alpha_e (alpha_circ - w/V,
    from the chord) [rad]; speed [m/s]; alpha_qs [rad]; section_cl [-];
    rates (N_STATES, 2N) the states' time derivatives. scratch
    (N_SCRATCH_ROWS, 2N).
    Returns the lifting-line iterations used.
    """
    n = u_x.shape[0]
    if scratch.shape[0] < N_SCRATCH_ROWS or scratch.shape[1] < n:
        raise ValueError("unsteady_strip_loads: scratch must be at least (N_SCRATCH_ROWS, 2N)")
    a0_line = polar[PL_A0]
    alpha0 = polar[PL_ALPHA0]
    a_qs = 1.0 - lag[LAG_A1] - lag[LAG_A2]
    rhs = scratch[0]
    target = scratch[1]          # alpha_circ - alpha0
    sin_e, cos_e = scratch[2], scratch[3]   # of alpha_E' at the last iteration, reused by the loads
    inv_v, two_over_vc = scratch[4], scratch[5]   # 1/V and 2/(V c), 0 where V = 0
    wake_up, wake_tmp = scratch[6], scratch[7]    # the vortex wake's sum_m C_m z_m, m/s, and its scratch
    wake = lag[LAG_WAKE] != 0.0
    keep = 0.0 if wake else 1.0                   # the angle lag's states enter alpha_circ
    if wake:
        wake_upwash(wake_v, wake_ut, states, wake_up[:n], wake_tmp[:n])
    else:
        wake_up[:n] = 0.0
    for k in range(n):
        v = math.sqrt(u_x[k] * u_x[k] + u_z[k] * u_z[k])
        speed[k] = v
        iv = 1.0 / v if v > 1e-9 else 0.0
        inv_v[k] = iv
        two_over_vc[k] = 2.0 * iv / chord_m[k]
        aq = atan2(u_z[k], -u_x[k]) + twist_rad[k] + 0.5 * chord_m[k] * pitch_rate_radps[k] * iv
        alpha_qs[k] = aq
        target[k] = a_qs * aq + keep * states[X_LAG1, k] + keep * states[X_LAG2, k] - alpha0
        rhs[k] = (target[k] + correction[k]) * v + wake_up[k]
    tol = solver[U_TOL]
    max_iter = int(solver[U_MAX_ITER])
    step_gain = (1.0 + a0_line * KAPPA) / a0_line      # the Newton step r / (a0 (1 + s k) / (1 + a0 k))
    iterations = 0
    while True:
        iterations += 1
        mirror_matvec(G_halves, rhs, gamma)
        # branch-free, so that it runs four strips at a time: a strip at rest
        # (V = 0, where inv_v and two_over_vc are 0) keeps its correction and
        # counts as converged
        unconverged = 0
        for k in range(n):
            alpha_i[k] = rhs[k] - wake_up[k] - w_per_gamma[k] * gamma[k]   # the downwash w for now
            ae = target[k] - alpha_i[k] * inv_v[k]
            s, c = sincos(ae)
            sin_e[k], cos_e[k] = s, c
            cl, slope = lift_and_slope(s, c, states[X_ATTACHED, k], polar)
            r = cl - gamma[k] * two_over_vc[k] if speed[k] > 1e-9 else 0.0
            unconverged += abs(r) > tol
            slope = min(max(slope, 0.25 * a0_line), a0_line)
            correction[k] += r * step_gain / (1.0 + slope * KAPPA)
            rhs[k] = (target[k] + correction[k]) * speed[k] + wake_up[k]
        if unconverged == 0 or iterations >= max_iter:
            break
    tilt = tilt_halves.shape[1] > 0
    if tilt:      # B Gamma, m/s, in the wake's scratch row (free once its upwash is in wake_up)
        mirror_matvec(tilt_halves, gamma, wake_tmp)
    inv_tau1, half_tau2 = 1.0 / solver[U_TAU1], 0.5 * solver[U_TAU2]
    am_factor = solver[U_AM_FACTOR]
    half = n // 2
    cos_a0, sin_a0 = math.cos(alpha0), math.sin(alpha0)
    cd0 = polar[PL_CD0]
    for k in range(n):
        v = speed[k]
        c = chord_m[k]
        dy = width_m[k]
        if v <= 1e-9:
            alpha_i[k] = 0.0
            alpha_e[k] = target[k] + alpha0
            gamma[k] = 0.0
            section_cl[k] = 0.0
            f_x[k] = 0.0
            f_z[k] = 0.0
            am_z[k] = 0.0
            am_y[k] = 0.0
            for i in range(N_STATES):
                rates[i, k] = 0.0
            continue
        iv = inv_v[k]
        ai = alpha_i[k] * iv
        alpha_i[k] = ai
        ae_p = target[k] - ai                          # from the zero-lift line
        alpha_e[k] = ae_p + alpha0
        f = states[X_ATTACHED, k]
        cn, cc, cl = forces_from_trig(sin_e[k], cos_e[k], f, polar)   # alpha_E' of the last iteration
        if tilt:     # turned forward by atan(B Gamma / V), from the 3/4-chord wash to the quarter-chord line's
            d = wake_tmp[k] * iv
            cd = 1.0 / math.sqrt(1.0 + d * d)
            sd = d * cd
            cn, cc = cn * cd - cc * sd, cc * cd + cn * sd
        section_cl[k] = cl
        gamma[k] = 0.5 * v * c * cl
        q = 0.5 * rho * v * v * c * dy
        # zero-lift line at psi = twist - alpha0 in the wing frame: chord (cos, sin), normal (-sin, cos)
        ct, st = math.cos(twist_rad[k]), math.sin(twist_rad[k])
        cp, sp = ct * cos_a0 + st * sin_a0, st * cos_a0 - ct * sin_a0
        # profile drag along the effective flow: the local flow (u_x, u_z) / V with the
        # downwash w = alpha_i V added normal to it (turned by atan(alpha_i))
        ca = 1.0 / math.sqrt(1.0 + ai * ai)
        sa = ai * ca
        dx = (ca * u_x[k] - sa * u_z[k]) * iv
        dz = (ca * u_z[k] + sa * u_x[k]) * iv
        # non-circulatory force at mid-chord along the twisted section normal (-sin t, cos t)
        m_a = am_factor * 0.25 * math.pi * rho * c * c * dy
        nc = m_a * (v * pitch_rate_radps[k] - hddot_mps2[k])
        f_x[k] = q * (cc * cp - cn * sp + cd0 * dx) - nc * st
        f_z[k] = q * (cc * sp + cn * cp + cd0 * dz)
        am_z[k] = nc * ct
        # ... and the turn of the section's impulse as its normal n turns, (m_a u_n +
        # rho Gamma A_b)(omega x n): the added mass's (u_n the air's normal velocity at
        # mid-chord) and the bound vortex ring's on the plate; the span part is kept
        wx = spin_radps[0] if k < half else spin_radps[2]
        wz = spin_radps[1] if k < half else spin_radps[3]
        u_n = u_z[k] * ct - u_x[k] * st + 0.25 * c * pitch_rate_radps[k]
        impulse = m_a * u_n + rho * gamma[k] * BOUND_RING_CHORDS * c * dy
        am_y[k] = -impulse * (wz * st + wx * ct)
        rate = v * v * two_over_vc[k]                  # 2V/c
        if wake:     # the filters of the circulation, at the speed the strip's wake leaves
            u_wake = max(-u_x[k], 0.0)
            rates[X_LAG1, k] = lag[LAG_B1] * u_wake * (gamma[k] - states[X_LAG1, k])
            rates[X_LAG2, k] = lag[LAG_B2] * u_wake * (gamma[k] - states[X_LAG2, k])
        else:
            rates[X_LAG1, k] = lag[LAG_B1] * rate * (lag[LAG_A1] * alpha_qs[k] - states[X_LAG1, k])
            rates[X_LAG2, k] = lag[LAG_B2] * rate * (lag[LAG_A2] * alpha_qs[k] - states[X_LAG2, k])
        # alpha_dot of the section: pitch rate plus the plunge acceleration's turn of the inflow
        alpha_dot = pitch_rate_radps[k] + u_x[k] * hddot_mps2[k] * iv * iv
        f_target = static_fraction(ae_p - half_tau2 * c * iv * alpha_dot, polar)   # tau2 in units of c/(2V)
        rates[X_ATTACHED, k] = rate * inv_tau1 * (f_target - f)
    return iterations
