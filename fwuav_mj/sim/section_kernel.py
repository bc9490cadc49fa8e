"""The sections' physical check and log sample (numba).

section_extremes runs in fwuav_mj.sim.kernel.vehicle_loads after the strip
loads, whichever aerodynamic model flies: the section lift coefficients and
effective angles against the real section's stall (the vehicle file's
[unsteady] polar). capture_strips fills one /wings/strips log sample.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from aero.unsteady import N_SCRATCH_ROWS
from aero.wake import N_FILTERS, wake_upwash
from fwuav_mj.sim import layout as L


@njit(cache=True, inline="always")
def section_extremes(prm: np.ndarray, stat: np.ndarray, st: np.ndarray, sc: np.ndarray) -> None:
    """Largest |c_l| (c_l = 2 Gamma / (V c)) and |alpha_e| over the strips, the
    fraction past the section's static stall (|alpha_e - alpha0| beyond the
    stall angle), and their running values over the run, into sc."""
    cl_max = ae_max = 0.0
    stalled = 0
    n = stat.shape[1]
    for k in range(n):
        v = st[L.S_V, k]
        cl = 2.0 * st[L.S_GAMMA, k] / (v * stat[L.T_CHORD, k]) if v > 1e-9 else 0.0
        cl_max = max(cl_max, abs(cl))
        ae = st[L.S_AE, k]
        ae_max = max(ae_max, abs(ae))
        if abs(ae - prm[L.P_STALL_ALPHA0]) > prm[L.P_STALL_RANGE]:
            stalled += 1
    sc[L.C_MAX_CL], sc[L.C_MAX_AE], sc[L.C_STALLED] = cl_max, ae_max, stalled / n
    sc[L.C_RUN_MAX_CL] = max(sc[L.C_RUN_MAX_CL], cl_max)
    sc[L.C_RUN_MAX_AE] = max(sc[L.C_RUN_MAX_AE], ae_max)
    sc[L.C_RUN_STALLED_SUM] += stalled / n
    sc[L.C_RUN_EVALS] += 1.0


@njit(cache=True)
def capture_strips(row: np.ndarray, stations: np.ndarray, chord_m: np.ndarray, states: np.ndarray,
                   rho: float, wake_v: np.ndarray, wake_ut: np.ndarray) -> None:
    """One /wings/strips log sample (N_STRIP_LOG, 2N) from the station
    outputs (rows SL_* of fwuav_mj.sim.layout): lift per span rho V Gamma,
    alpha_e, Gamma, twist, c_l = 2 Gamma / (V c), and the unsteady model's
    states (N_STATES, 2N) as its lag angle and f (empty states: the thesis
    model, 0 and 1). The lag angle is x1 + x2 of a per-strip lag, and the
    vortex wake's upwash angle sum_m C_m (z_m - Gamma) / V (aero.wake) when
    its factors wake_v, wake_ut are given (non-empty); that product uses the
    station outputs' scratch rows, which the kernel rewrites before it reads
    them. The kernel's stale-cache guard covers this module."""
    n = stations.shape[1]
    unsteady = states.shape[1] == n
    if unsteady and wake_v.shape[2] > 0:
        scratch = stations[L.S_SCRATCH:L.S_SCRATCH + N_SCRATCH_ROWS]
        for m in range(N_FILTERS):
            for k in range(n):
                scratch[m, k] = states[m, k] - stations[L.S_GAMMA, k]
        wake_upwash(wake_v, wake_ut, scratch, scratch[N_FILTERS], scratch[N_FILTERS + 1])
        for k in range(n):
            v = stations[L.S_V, k]
            row[L.SL_LAG, k] = scratch[N_FILTERS, k] / v if v > 1e-9 else 0.0
    elif unsteady:
        for k in range(n):
            row[L.SL_LAG, k] = states[0, k] + states[1, k]
    else:
        for k in range(n):
            row[L.SL_LAG, k] = 0.0
    for k in range(n):
        v = stations[L.S_V, k]
        row[L.SL_LIFT, k] = rho * v * stations[L.S_GAMMA, k]
        row[L.SL_AE, k] = stations[L.S_AE, k]
        row[L.SL_GAMMA, k] = stations[L.S_GAMMA, k]
        row[L.SL_TWIST, k] = stations[L.S_TWIST, k]
        row[L.SL_CL, k] = 2.0 * stations[L.S_GAMMA, k] / (v * chord_m[k]) if v > 1e-9 else 0.0
        row[L.SL_ATTACHED, k] = states[2, k] if unsteady else 1.0
