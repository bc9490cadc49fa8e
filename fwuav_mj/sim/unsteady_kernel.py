"""The unsteady model's part of the passive-force kernel (numba).

Called from fwuav_mj.sim.kernel.strip_state when the kernel's parameters
select the unsteady model: each section's pitch rate, then
aero.unsteady.unsteady_strip_loads on the states that MuJoCo integrates in
d.act (their rates go to the kernel's "rates" block, which the act_dyn
callback copies into d.act_dot). Buffers as fwuav_mj.sim.layout.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from aero.kinematics import cycle_phase
from aero.lag import LAG_WAKE
from aero.loads import twist_rate_at_stations
from aero.twist import downstroke_weight_rate
from aero.unsteady import N_SCRATCH_ROWS, N_STATES, unsteady_strip_loads
from aero.wake import N_FILTERS, WAKE_RANK
from fwuav_mj.sim import layout as L
from fwuav_mj.sim.views import c_view


@njit(cache=True, inline="always")
def unsteady_strip_state(t: float, act: np.ndarray, userdata: np.ndarray, ints: np.ndarray, static: np.ndarray, out: np.ndarray,
                         st: np.ndarray, sc: np.ndarray, stat: np.ndarray, pose: np.ndarray, tw_grid: np.ndarray,
                         tw_tab: np.ndarray, n_dn: int, n_up: int, g_halves: np.ndarray,
                         hddot: np.ndarray) -> None:
    """Strip loads and state rates of the unsteady model into st, sc and the
    rates block, from the air velocities and twist already in st."""
    n = ints[L.H_N_STATIONS]
    prm = static[:L.N_PRM]
    section_pitch_rate(t, prm, stat, pose, tw_grid, tw_tab, n_dn, n_up, sc, st)
    unst = static[ints[L.H_UNST]:ints[L.H_STATIC_END]]
    lag = unst[L.U_LAG:L.U_SOLVER]
    wake_v, wake_ut = wake_factors(static, ints, n)
    nt = ints[L.H_TILT_N]
    tilt = c_view(static, ints[L.H_TILT], (2, nt, nt))
    states = c_view(act, ints[L.H_ACT], (N_STATES, n))
    rates = c_view(out, ints[L.H_RATES], (N_STATES, n))
    k0 = ints[L.H_SCRATCH] + L.K_SPIN
    spin = out[k0:k0 + 4]
    wing_frame_spin(pose, spin)
    sc[L.C_LL_ITER] = unsteady_strip_loads(
        st[L.S_UX], st[L.S_UZ], st[L.S_TWIST], st[L.S_PITCH_RATE], hddot, spin, states, g_halves, tilt, wake_v,
        wake_ut, stat[L.T_W_PER_GAMMA], stat[L.T_CHORD], stat[L.T_WIDTH], prm[L.P_RHO], unst[L.U_POLAR:L.U_LAG], lag,
        unst[L.U_SOLVER:], userdata[ints[L.H_WARM]:ints[L.H_WARM] + n], st[L.S_FX], st[L.S_FZ], st[L.S_AMZ],
        st[L.S_AMY], st[L.S_GAMMA], st[L.S_AI], st[L.S_AE], st[L.S_V], st[L.S_AQS], st[L.S_CL], rates,
        st[L.S_SCRATCH:L.S_SCRATCH + N_SCRATCH_ROWS])


@njit(cache=True, inline="always")
def wing_frame_spin(pose: np.ndarray, spin: np.ndarray) -> None:
    """Each wing frame's angular velocity about its own x (chordwise, the
    flap axis) and z (normal) axes, rad/s, into spin (4,): left (x, z), then
    right. pose (2, POSE_WIDTH): R row-major (its columns are the frame's
    axes in world), then origin, then omega (world)."""
    for wing in range(2):
        wx, wy, wz = pose[wing, 12], pose[wing, 13], pose[wing, 14]
        spin[2 * wing] = pose[wing, 0] * wx + pose[wing, 3] * wy + pose[wing, 6] * wz
        spin[2 * wing + 1] = pose[wing, 2] * wx + pose[wing, 5] * wy + pose[wing, 8] * wz


@njit(cache=True, inline="always")
def wake_factors(static: np.ndarray, ints: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The vortex wake's factors V (N_FILTERS, 2, N, WAKE_RANK) and
    (U Sigma)^T (N_FILTERS, 2, WAKE_RANK, N), one after the other in the
    static "wake" block (fwuav_mj.sim.layout.KernelLayout.wake); empty (N = 0)
    without the vortex wake (the lag vector's flag, 0 for the thesis model,
    whose unsteady block stays zero). n: the 2N stations."""
    nw = n // 2 if static[ints[L.H_UNST] + L.U_LAG + LAG_WAKE] != 0.0 else 0
    start = ints[L.H_WAKE]
    return (c_view(static, start, (N_FILTERS, 2, nw, WAKE_RANK)),
            c_view(static, start + N_FILTERS * 2 * nw * WAKE_RANK, (N_FILTERS, 2, WAKE_RANK, nw)))


@njit(cache=True, inline="always")
def section_pitch_rate(t: float, prm: np.ndarray, stat: np.ndarray, pose: np.ndarray, tw_grid: np.ndarray,
                       tw_tab: np.ndarray, n_dn: int, n_up: int, sc: np.ndarray, st: np.ndarray) -> None:
    """Each section's nose-up pitch rate (rad/s) into st[S_PITCH_RATE]: its
    twist rate (aero.loads.twist_rate_at_stations, the exact time derivative
    of the interpolated table, as aero.unsteady_wing) less the wing frame's
    rate about its span axis y. The flap state and the blend weight are the
    ones strip_state left in sc."""
    omega = prm[L.P_OMEGA]
    phase = cycle_phase(t - prm[L.P_FLAP_T0], omega, prm[L.P_FLAP_PHASE0])
    w_rate = downstroke_weight_rate(phase, prm[L.P_TOP], prm[L.P_BOT], prm[L.P_BLEND]) * omega / (2.0 * np.pi)
    rate = st[L.S_PITCH_RATE]
    twist_rate_at_stations(sc[L.C_PHI], sc[L.C_PHI_DOT], sc[L.C_W_DOWN], w_rate, tw_grid[0, :n_dn], tw_tab[0, :n_dn],
                           tw_grid[1, :n_up], tw_tab[1, :n_up], rate)
    half = stat.shape[1] // 2
    for wing in range(2):   # stations 0..N-1 are the left wing (aero.lifting_line), as in the kernel's loops
        omega_y = pose[wing, 1] * pose[wing, 12] + pose[wing, 4] * pose[wing, 13] + pose[wing, 7] * pose[wing, 14]
        for k in range(wing * half, (wing + 1) * half):
            rate[k] -= omega_y
