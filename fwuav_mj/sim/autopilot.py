"""The flight controller (``fwuav fly --autopilot``): altitude, airspeed and heading hold.

A flapping vehicle's state swings over every flap cycle, so the controller
acts once a cycle, at the top of the stroke, on the state sampled there
(fwuav_mj.sim.flight_state.CycleSampler), and holds its commands over the
cycle. This is exactly the discrete system that the periodic trim's
one-cycle map linearises to (fwuav_mj.studies.autopilot_design):

    x_{k+1} = x* + A (x_k - x*) + B (u_k - u*) + B_prev (u_{k-1} - u*)

with x the flight state (V, alpha, q, theta, beta, p, r, phi, h, psi) and
u = (tail, f, rudder); B_prev is the last command's share (the tail servo
ramps from it, sim.commands). The gains are a discrete LQR on it with two
integrators, of the altitude and the airspeed errors (per cycle), so that
the vehicle holds its targets in a steady climb or off its trim speed:

    u_k = u* - K [x_k - x_ref; u_{k-1} - u*; sum_{j<k}(h_j - h_ref); sum_{j<k}(V_j - V_ref)]

The tail (trailing edge down +) and the flap frequency (a throttle; the flap
clock keeps the phase continuous, aero.kinematics.FlapClock) share the
longitudinal work, TECS-like; the rudder (the fin's all-moving deflection,
+ nose right) holds the wings level and the heading against the unstable
spiral. Each command is limited to the vehicle file's range; an integrator
stops at a limit (no wind-up). The controller reports which limit held and
for how long (saturation_s) and whether the targets were lost.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fwuav_mj.sim.flight_state import X_H, X_PHI, X_PSI, X_V, CycleSampler, flight_state, wrap_angle

INPUTS = ("tail_rad", "freq_hz", "rudder_rad")
N_INPUTS = len(INPUTS)
U_TAIL, U_FREQ, U_RUDDER = range(N_INPUTS)
N_INTEGRATORS = 2                       # altitude (m cycles) and airspeed (m/s cycles)
# What the controller reports each step (the recorder's "control" channel and the logs' /control topic).
TERMS = ("altitude_ref_m", "altitude_error_m", "airspeed_ref_mps", "airspeed_error_mps", "heading_ref_rad",
         "heading_error_rad", "roll_rad", "tail_cmd_rad", "freq_cmd_hz", "rudder_cmd_rad", "altitude_integral_m",
         "airspeed_integral_mps", "saturated")
N_TERMS = len(TERMS)
TAIL_TERM = TERMS.index("tail_cmd_rad")     # logged as the tail servo's target (on its ramp)
# A flight under the autopilot is not "ok" when a command stays at its limit
# longer than SATURATION_LIMIT_S, or a target is lost: the altitude or the
# heading beyond these at any sample, the airspeed after SETTLE_S.
SATURATION_LIMIT_S = 5.0
LOST_ALTITUDE_M = 10.0
LOST_HEADING_RAD = math.radians(20.0)
LOST_AIRSPEED_FRACTION = 0.2
SETTLE_S = 10.0


@dataclass
class AutopilotDesign:
    """The linear design at a periodic trim (fwuav_mj.studies.autopilot_design).

    trim_state (N_FLIGHT_STATE,): x* (its altitude and heading entries are
    not used: the references replace them); trim_inputs (N_INPUTS,): u*
    (rad, Hz, rad); gains (N_INPUTS, N_FLIGHT_STATE + N_INPUTS +
    N_INTEGRATORS) on (x - x_ref, u_{k-1} - u*, integrators); lower, upper
    (N_INPUTS,): the command limits; A, B, B_prev: the cycle model
    (x_{k+1} - x* = A (x_k - x*) + B (u_k - u*) + B_prev (u_{k-1} - u*));
    closed_loop: the multipliers of the closed loop."""
    freq_hz: float
    trim_state: np.ndarray
    trim_inputs: np.ndarray
    gains: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    A: np.ndarray
    B: np.ndarray
    B_prev: np.ndarray
    closed_loop: np.ndarray

    def to_dict(self) -> dict:
        return dict(freq_hz=self.freq_hz, inputs=list(INPUTS),
                    trim_inputs=[float(u) for u in self.trim_inputs],
                    gains=[[float(g) for g in row] for row in self.gains],
                    lower=[float(u) for u in self.lower], upper=[float(u) for u in self.upper],
                    closed_loop_max_modulus=float(np.max(np.abs(self.closed_loop))))


@dataclass
class Targets:
    """What the autopilot holds: altitude (m), airspeed (m/s), heading (rad)."""
    altitude_m: float
    airspeed_mps: float
    heading_rad: float = 0.0


class Autopilot:
    """The controller of one flight (module docstring). step() once a step."""

    def __init__(self, design: AutopilotDesign, targets: Targets, step_s: float) -> None:
        self.design, self.targets = design, targets
        self.sampler = CycleSampler(step_s)
        self.integrals = np.zeros(N_INTEGRATORS)
        self.commands = design.trim_inputs.copy()
        self.saturated_s = np.zeros(N_INPUTS)       # how long each command has been at its limit, s
        self.longest_saturation_s = np.zeros(N_INPUTS)
        self._last_sample_t = None
        self.lost: str | None = None                  # the first target lost, and when
        self._acquired: set[str] = set()              # the targets that have been inside their bands
        self.terms = np.zeros(N_TERMS)
        self.terms[:5:2] = targets.altitude_m, targets.airspeed_mps, targets.heading_rad
        self.terms[7:7 + N_INPUTS] = self.commands

    def reference(self) -> np.ndarray:
        """x_ref: the trim state at the targets."""
        x = self.design.trim_state.copy()
        x[X_V], x[X_H], x[X_PSI] = self.targets.airspeed_mps, self.targets.altitude_m, self.targets.heading_rad
        return x

    def step(self, sim: object) -> bool:
        """Sample the state at a whole cycle and set new commands on sim
        (Simulation.set_commands); True if it did (at this step)."""
        clock, t = sim.flap_clock, sim.data.time
        x = self.sampler.update(clock.total_phase_rad(t), clock.omega_radps,
                                lambda: flight_state(sim, sim.wind.at(sim.data.subtree_com[sim.index.fuselage][0])))
        if x is None:
            return False
        self.update(x, t)
        sim.set_commands(*self.commands)
        return True

    def quiet_steps(self, sim: object) -> int:
        """Steps after this one (its step() done) at which step() would do nothing (CycleSampler.quiet_steps)."""
        return self.sampler.quiet_steps(sim.flap_clock.total_phase_rad(sim.data.time), sim.flap_clock.omega_radps)

    def update(self, x: np.ndarray, t_s: float) -> np.ndarray:
        """The commands (N_INPUTS,) for the cycle that starts at state x (N_FLIGHT_STATE,) at time t_s."""
        d = self.design
        e = x - self.reference()
        e[X_PSI] = wrap_angle(e[X_PSI])
        u = d.trim_inputs - d.gains @ np.concatenate([e, self.commands - d.trim_inputs, self.integrals])
        limited = np.clip(u, d.lower, d.upper)
        at_limit = limited != u
        if not at_limit[U_TAIL] and not at_limit[U_FREQ]:      # no wind-up at the longitudinal limits
            self.integrals += (e[X_H], e[X_V])
        dt = 0.0 if self._last_sample_t is None else t_s - self._last_sample_t
        self._last_sample_t = t_s
        self.saturated_s = np.where(at_limit, self.saturated_s + dt, 0.0)
        self.longest_saturation_s = np.maximum(self.longest_saturation_s, self.saturated_s)
        self.commands = limited
        if self.lost is None:
            self.lost = self._lost(e, t_s)
        self.terms[:] = (self.targets.altitude_m, -e[X_H], self.targets.airspeed_mps, -e[X_V],
                         self.targets.heading_rad, -e[X_PSI], x[X_PHI], *limited, *(-self.integrals),
                         float(at_limit.any()))
        return limited

    def _lost(self, e: np.ndarray, t_s: float) -> str | None:
        """Which target the error e has lost at t_s, if any: a target is lost
        when its error leaves its band after having been inside it (a new
        heading far from the start is not lost while the vehicle turns)."""
        bands = ((X_H, LOST_ALTITUDE_M, "altitude", "m", 1.0),
                 (X_PSI, LOST_HEADING_RAD, "heading", "deg", 180.0 / math.pi),
                 (X_V, LOST_AIRSPEED_FRACTION * self.targets.airspeed_mps, "airspeed", "m/s", 1.0))
        for i, band, name, unit, scale in bands:
            if abs(e[i]) <= band:
                self._acquired.add(name)
            elif name in self._acquired and (i != X_V or t_s > SETTLE_S):
                return f"{name} off by {e[i] * scale:+.1f} {unit} at t = {t_s:.1f} s (band {band * scale:.3g} {unit})"
        return None

    def verdict(self) -> str | None:
        """Why the flight did not hold (None: it held): a lost target, or a command too long at its limit."""
        if self.lost is not None:
            return f"autopilot lost its target: {self.lost}"
        worst = int(np.argmax(self.longest_saturation_s))
        if self.longest_saturation_s[worst] > SATURATION_LIMIT_S:
            return (f"autopilot saturated: {INPUTS[worst].rsplit('_', 1)[0]} command at its limit for "
                    f"{self.longest_saturation_s[worst]:.1f} s (limit {SATURATION_LIMIT_S:g} s)")
        return None
