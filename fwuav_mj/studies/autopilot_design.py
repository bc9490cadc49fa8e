"""The autopilot's gains, from the periodic trim's one-cycle map.

At the full-state periodic trim x* of the flap frequency
(fwuav_mj.studies.trim), the map from the flight state at the top of one
stroke to the next, with the commands u = (tail, f, rudder) held over the
cycle, linearises to

    x_{k+1} - x* = A (x_k - x*) + B (u_k - u*) + B_prev (u_{k-1} - u*)

over x = (V, alpha, q, theta, beta, p, r, phi, h, psi)
(fwuav_mj.sim.flight_state): A's body block is the trim's monodromy matrix,
its altitude and heading rows their change over the cycle (both otherwise
neutral); B_prev is the last cycle's command's share (the tail servo
ramps from it; a cycle flown at another frequency leaves the wings moving
at its rate). A, B and B_prev are central finite differences of flown cycles, each
sampled where the flap phase completes the cycle (a changed frequency
changes the cycle's length). Two integrators (altitude, airspeed) are
appended and a discrete LQR (scipy.linalg.solve_discrete_are) gives the
gains, with Bryson's weights from the vehicle file's [autopilot] section:
1/typical^2 per state, 1/authority^2 per command.
"""
from __future__ import annotations

import math
import os

import numpy as np

from fwuav_mj.errors import InputError
from fwuav_mj.sim.autopilot import N_INPUTS, N_INTEGRATORS, U_FREQ, U_RUDDER, U_TAIL, AutopilotDesign
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.flight_state import N_FLIGHT_STATE, X_H, X_PSI, X_V
from fwuav_mj.studies.trim import CycleMap, exact_dt, find_trim, smooth_map_vehicle
from fwuav_mj.vehicle import Vehicle

N_BODY = 8
INPUT_STEPS = np.array([1e-4, 1e-4, 1e-4])          # rad, Hz, rad


def _cycle(cmap: CycleMap, x: np.ndarray, altitude_m: float, u_prev: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The flight state after one cycle from the trim's full state x (the
    body states, then the unsteady model's aero states if any), the servos
    on the last cycle's commands u_prev, with commands u (rad, Hz, rad)."""
    sim = cmap.sim
    cmap.set_state(x)
    sim.hold_commands(*u_prev)
    sim.set_commands(*u)
    z = sim.sample_cycle()
    z[X_H] -= altitude_m
    return z


def _column(cmap: CycleMap, altitude_m: float, x: np.ndarray, u_prev: np.ndarray, u: np.ndarray, which: int,
            j: int, step: float) -> np.ndarray:
    """Central difference of the cycle in argument ``which`` (0 x, 1 u_prev, 2 u), entry j."""
    args = [x, u_prev, u]
    plus, minus = [a.copy() for a in args], [a.copy() for a in args]
    plus[which][j] += step
    minus[which][j] -= step
    return (_cycle(cmap, plus[0], altitude_m, plus[1], plus[2])
            - _cycle(cmap, minus[0], altitude_m, minus[1], minus[2])) / (2 * step)


def cycle_model(cmap: CycleMap, x_star: np.ndarray, u_star: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, B_prev) of the one-cycle map at the trim's full state x_star
    (module docstring): x_{k+1} - x* = A (x_k - x*) + B (u_k - u*) +
    B_prev (u_{k-1} - u*) over the flight state; the unsteady model's aero
    states (fast: |mu| <= 0.1) start each cycle at the trim's values."""
    altitude = cmap.sim.config.altitude_m
    steps = cmap.fd_steps()[:N_BODY]
    A = np.eye(N_FLIGHT_STATE)
    B = np.zeros((N_FLIGHT_STATE, N_INPUTS))
    B_prev = np.zeros((N_FLIGHT_STATE, N_INPUTS))
    for j in range(N_BODY):
        A[:, j] = _column(cmap, altitude, x_star, u_star, u_star, 0, j, steps[j])
    for j in range(N_INPUTS):
        B[:, j] = _column(cmap, altitude, x_star, u_star, u_star, 2, j, INPUT_STEPS[j])
        B_prev[:, j] = _column(cmap, altitude, x_star, u_star, u_star, 1, j, INPUT_STEPS[j])
    A[X_H, X_H] = A[X_PSI, X_PSI] = 1.0      # altitude and heading carry over
    return A, B, B_prev


def augmented(A: np.ndarray, B: np.ndarray, B_prev: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cycle model over (x, u_{k-1}, integrators): the last commands and
    the altitude and airspeed integrators (sums of the errors) appended."""
    n, m = N_FLIGHT_STATE, B.shape[1]
    Aa = np.zeros((n + m + N_INTEGRATORS, n + m + N_INTEGRATORS))
    Aa[:n, :n], Aa[:n, n:n + m] = A, B_prev
    Aa[n + m:, n + m:] = np.eye(N_INTEGRATORS)
    Aa[n + m, X_H] = Aa[n + m + 1, X_V] = 1.0
    Ba = np.vstack([B, np.eye(m), np.zeros((N_INTEGRATORS, m))])
    return Aa, Ba


def lqr_gains(Aa: np.ndarray, Ba: np.ndarray, typical: np.ndarray, authority: np.ndarray) -> np.ndarray:
    """Discrete LQR gains (N_INPUTS, size of Aa) on the augmented model;
    typical: the states' (N_FLIGHT_STATE) then the integrators' (N_INTEGRATORS)."""
    from scipy.linalg import solve_discrete_are
    m = Ba.shape[1]
    weights = 1.0 / np.asarray(typical) ** 2
    Q = np.diag(np.concatenate([weights[:N_FLIGHT_STATE], np.zeros(m), weights[N_FLIGHT_STATE:]]))
    R = np.diag(1.0 / np.asarray(authority) ** 2)
    P = solve_discrete_are(Aa, Ba, Q, R)
    return np.linalg.solve(R + Ba.T @ P @ Ba, Ba.T @ P @ Aa)


def design_autopilot(vehicle: Vehicle, config: FlightConfig, threads: int | None = None) -> AutopilotDesign:
    """The autopilot of a flight at config's flap frequency (module
    docstring); its trim's Jacobians on ``threads`` threads (default the
    cores; the same design for any number)."""
    ap = vehicle.autopilot
    f = config.freq_hz
    if not ap.freq_min_hz < ap.freq_max_hz:
        raise InputError(f"autopilot.freq_min_hz: must be below autopilot.freq_max_hz ({ap.freq_max_hz:g} Hz), "
                         f"got {ap.freq_min_hz:g}")
    if not ap.freq_min_hz <= f <= ap.freq_max_hz:
        raise InputError(f"freq: the autopilot flaps within [{ap.freq_min_hz:g}, {ap.freq_max_hz:g}] Hz "
                         f"(the vehicle file's [autopilot]), got {f:g}")
    case = config.case or "trim-3hz"
    vehicle = vehicle.for_model(config.aero_model.value)
    trim = find_trim(vehicle, f, tail_pitch_deg=config.tail_pitch_deg, case=case, dt_s=config.dt_s,
                     threads=threads or os.cpu_count() or 1)
    if not trim.converged:
        raise InputError(f"autopilot: no periodic trim at {f:g} Hz to design it on (residual {trim.residual:.2e})")
    cfg = FlightConfig.from_case(vehicle, case, freq_hz=f, dt_s=exact_dt(f, config.dt_s), duration_s=1.0,
                                 tail_pitch_deg=config.tail_pitch_deg, aero_model=config.aero_model, autopilot=False)
    cmap = CycleMap(smooth_map_vehicle(vehicle), cfg)
    x_star = trim.state
    tail0 = cmap.sim.tail_setting_rad
    u_star = np.array([tail0, f, 0.0])
    with cmap.sim:
        A, B, B_prev = cycle_model(cmap, x_star, u_star)
    typical = np.array([ap.typical_airspeed_mps, math.radians(ap.typical_aoa_deg), math.radians(ap.typical_rate_degps),
                        math.radians(ap.typical_attitude_deg), math.radians(ap.typical_aoa_deg),
                        math.radians(ap.typical_rate_degps), math.radians(ap.typical_rate_degps),
                        math.radians(ap.typical_attitude_deg), ap.typical_altitude_m,
                        math.radians(ap.typical_heading_deg), ap.typical_altitude_m * ap.integral_cycles,
                        ap.typical_airspeed_mps * ap.integral_cycles])
    authority = np.empty(N_INPUTS)
    authority[U_TAIL], authority[U_FREQ] = math.radians(ap.tail_authority_deg), ap.freq_authority_hz
    authority[U_RUDDER] = math.radians(ap.rudder_authority_deg)
    Aa, Ba = augmented(A, B, B_prev)
    K = lqr_gains(Aa, Ba, typical, authority)
    lower = np.array([tail0 - math.radians(ap.tail_range_deg), ap.freq_min_hz, -math.radians(ap.rudder_max_deg)])
    upper = np.array([tail0 + math.radians(ap.tail_range_deg), ap.freq_max_hz, math.radians(ap.rudder_max_deg)])
    x_full = np.zeros(N_FLIGHT_STATE)
    x_full[:N_BODY] = x_star[:N_BODY]
    closed = np.linalg.eigvals(Aa - Ba @ K)
    return AutopilotDesign(f, x_full, u_star, K, lower, upper, A, B, B_prev, closed)
