"""The autopilot's gains, from the periodic trim's one-cycle map.

At the full-state periodic trim x* of the flap frequency
(fwuav_mj.studies.trim), the map from the flight state at the top of one
stroke to the next, with the commands u = (tail, f, rudder) held over the
cycle, linearises to

    x_{k+1} - x* = A (x_k - x*) + B (u_k - u*)

over x = (V, alpha, q, theta, beta, p, r, phi, h, psi)
(fwuav_mj.sim.flight_state): A's body block is the trim's monodromy matrix,
its altitude and heading rows their change over the cycle (both otherwise
neutral). A and B are central finite differences of flown cycles, each
sampled where the flap phase completes the cycle (a changed frequency
changes the cycle's length). Two integrators (altitude, airspeed) are
appended and a discrete LQR (scipy.linalg.solve_discrete_are) gives the
gains, with Bryson's weights from the vehicle file's [autopilot] section:
1/typical^2 per state, 1/authority^2 per command.
"""
from __future__ import annotations

import math

import numpy as np

from fwuav_mj.sim.autopilot import N_INPUTS, N_INTEGRATORS, U_FREQ, U_RUDDER, U_TAIL, AutopilotDesign
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.flight_state import N_FLIGHT_STATE, X_H, X_PSI, X_V
from fwuav_mj.studies.trim import CycleMap, exact_dt, find_trim
from fwuav_mj.vehicle import Vehicle

N_BODY = 8
INPUT_STEPS = np.array([1e-4, 1e-4, 1e-4])          # rad, Hz, rad


def _cycle(cmap: CycleMap, x_body: np.ndarray, altitude_m: float, u: np.ndarray) -> np.ndarray:
    """The flight state after one cycle from body state x_body with commands u (rad, Hz, rad)."""
    sim = cmap.sim
    cmap.set_state(x_body)
    sim.set_commands(*u)
    z = sim.sample_cycle()
    z[X_H] -= altitude_m
    return z


def cycle_model(cmap: CycleMap, x_star: np.ndarray, u_star: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the one-cycle map at the trim (module docstring)."""
    altitude = cmap.sim.config.altitude_m
    steps = cmap.fd_steps()[:N_BODY]
    A = np.eye(N_FLIGHT_STATE)
    B = np.zeros((N_FLIGHT_STATE, N_INPUTS))
    for j in range(N_BODY):
        e = np.zeros(N_BODY)
        e[j] = steps[j]
        A[:, j] = (_cycle(cmap, x_star + e, altitude, u_star) - _cycle(cmap, x_star - e, altitude, u_star)) / (2 * steps[j])
    for j in range(N_INPUTS):
        e = np.zeros(N_INPUTS)
        e[j] = INPUT_STEPS[j]
        B[:, j] = (_cycle(cmap, x_star, altitude, u_star + e) - _cycle(cmap, x_star, altitude, u_star - e)) / (2 * INPUT_STEPS[j])
    A[X_H, X_H] = A[X_PSI, X_PSI] = 1.0      # altitude and heading carry over
    return A, B


def augmented(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cycle model with the altitude and airspeed integrators appended (sums of the errors)."""
    n = N_FLIGHT_STATE
    Aa = np.eye(n + N_INTEGRATORS)
    Aa[:n, :n] = A
    Aa[n, X_H] = Aa[n + 1, X_V] = 1.0
    return Aa, np.vstack([B, np.zeros((N_INTEGRATORS, B.shape[1]))])


def lqr_gains(A: np.ndarray, B: np.ndarray, typical: np.ndarray, authority: np.ndarray) -> np.ndarray:
    """Discrete LQR gains (N_INPUTS, N_FLIGHT_STATE + N_INTEGRATORS) with the altitude and airspeed integrators."""
    from scipy.linalg import solve_discrete_are
    Aa, Ba = augmented(A, B)
    Q = np.diag(1.0 / np.asarray(typical) ** 2)
    R = np.diag(1.0 / np.asarray(authority) ** 2)
    P = solve_discrete_are(Aa, Ba, Q, R)
    return np.linalg.solve(R + Ba.T @ P @ Ba, Ba.T @ P @ Aa)


def design_autopilot(vehicle: Vehicle, config: FlightConfig) -> AutopilotDesign:
    """The autopilot of a flight at config's flap frequency (module docstring)."""
    ap = vehicle.autopilot
    f = config.freq_hz
    case = config.case or "trim-3hz"
    trim = find_trim(vehicle.for_model(config.aero_model.value), f, tail_pitch_deg=config.tail_pitch_deg, case=case,
                     dt_s=config.dt_s)
    if not trim.converged:
        raise RuntimeError(f"autopilot: no periodic trim at {f:g} Hz (residual {trim.residual:.2e})")
    cfg = FlightConfig.from_case(vehicle, case, freq_hz=f, dt_s=exact_dt(f, config.dt_s), duration_s=1.0,
                                 tail_pitch_deg=config.tail_pitch_deg, aero_model=config.aero_model, autopilot=False)
    cmap = CycleMap(vehicle, cfg)
    x_star = trim.state[:N_BODY]
    tail0 = cmap.sim.tail_setting_rad
    u_star = np.array([tail0, f, 0.0])
    with cmap.sim:
        A, B = cycle_model(cmap, x_star, u_star)
    typical = np.array([ap.typical_airspeed_mps, math.radians(ap.typical_aoa_deg), math.radians(ap.typical_rate_degps),
                        math.radians(ap.typical_attitude_deg), math.radians(ap.typical_aoa_deg),
                        math.radians(ap.typical_rate_degps), math.radians(ap.typical_rate_degps),
                        math.radians(ap.typical_attitude_deg), ap.typical_altitude_m,
                        math.radians(ap.typical_heading_deg), ap.typical_altitude_m * ap.integral_cycles,
                        ap.typical_airspeed_mps * ap.integral_cycles])
    authority = np.empty(N_INPUTS)
    authority[U_TAIL], authority[U_FREQ] = math.radians(ap.tail_authority_deg), ap.freq_authority_hz
    authority[U_RUDDER] = math.radians(ap.rudder_authority_deg)
    K = lqr_gains(A, B, typical, authority)
    lower = np.array([tail0 - math.radians(ap.tail_range_deg), ap.freq_min_hz, -math.radians(ap.rudder_max_deg)])
    upper = np.array([tail0 + math.radians(ap.tail_range_deg), ap.freq_max_hz, math.radians(ap.rudder_max_deg)])
    x_full = np.zeros(N_FLIGHT_STATE)
    x_full[:N_BODY] = x_star
    Aa, Ba = augmented(A, B)
    closed = np.linalg.eigvals(Aa - Ba @ K)
    return AutopilotDesign(f, x_full, u_star, K, lower, upper, A, B, closed)
