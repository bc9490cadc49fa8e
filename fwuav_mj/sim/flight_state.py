"""The vehicle's flight state, sampled once a flap cycle at the top of the stroke.

The periodic trim (fwuav_mj.studies.trim), the autopilot's design
(fwuav_mj.studies.autopilot_design) and the autopilot in flight
(fwuav_mj.sim.autopilot) all read the state through :func:`flight_state`, so
they agree on its definition:

    (V, alpha, q, theta, beta, p, r, phi, h, psi)

V the airspeed of the whole vehicle's centre of mass (m/s), alpha and beta
its angle of attack and sideslip (rad, fwuav_mj.sim.frames.air_data), q, p, r
the fuselage's pitch (nose up), roll (right wing down) and yaw (nose right)
rates (rad/s), theta, phi, psi its pitch, roll and heading (rad, aerospace
signs), h the altitude of the centre of mass (m). A flapping vehicle's state
swings over every cycle, so a controller or a Floquet map samples it at one
phase: :class:`CycleSampler` interpolates it to the instant the flap phase
passes a whole cycle.
"""
from __future__ import annotations

import math

import numpy as np

from fwuav_mj.sim.frames import air_data, euler_from_rotation, rotation_from_quat

FLIGHT_STATE = ("airspeed_mps", "aoa_rad", "pitch_rate_radps", "pitch_rad", "sideslip_rad", "roll_rate_radps",
                "yaw_rate_radps", "roll_rad", "altitude_m", "heading_rad")
N_FLIGHT_STATE = len(FLIGHT_STATE)
X_V, X_ALPHA, X_Q, X_THETA, X_BETA, X_P, X_R, X_PHI, X_H, X_PSI = range(N_FLIGHT_STATE)


def flight_state(sim: object, wind_w_mps: np.ndarray | None = None) -> np.ndarray:
    """The state (N_FLIGHT_STATE,) of a Simulation's data as it stands: its
    positions, velocities and subtree velocities must be current (after
    mj_step1 or mj_forward: the model's subtreelinvel sensor makes MuJoCo
    compute the subtree velocities). wind_w_mps
    (3,): the wind at the vehicle, world axes (None: still air)."""
    d, ix = sim.data, sim.index
    fid = ix.fuselage
    R = rotation_from_quat(d.xquat[fid])
    a = air_data(d.subtree_linvel[fid], R, (0.0, 0.0, 0.0) if wind_w_mps is None else wind_w_mps)
    roll, pitch, yaw = euler_from_rotation(R)
    w = d.qvel[ix.angular_velocity()]          # body axes x nose, y left, z up: p = w_x, q = -w_y, r = -w_z
    return np.array([a["airspeed_mps"], a["aoa_rad"], -w[1], pitch, a["sideslip_rad"], w[0], -w[2], roll,
                     d.subtree_com[fid][2], yaw])


def wrap_angle(angle_rad: float) -> float:
    """The angle in [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


class CycleSampler:
    """The flight state at each whole flap cycle, interpolated between the
    two steps around it (the flap phase is linear in time between them).

    Call :meth:`update` once a step with the time, the flap phase there
    (FlapClock.total_phase_rad) and a function that measures the state;
    it measures only on the steps on either side of a whole cycle and
    returns the state at the cycle's instant, else None.
    """

    def __init__(self, step_s: float) -> None:
        self.step_s = step_s
        self._before: tuple[float, np.ndarray] | None = None   # (phase, state) of the step before a crossing

    def quiet_steps(self, phase_rad: float, omega_radps: float, margin: int = 2) -> int:
        """How many of the coming steps after the one at phase_rad (this
        step's update done) surely need no update: none measures nor
        samples, at a constant frequency. ``margin`` steps are kept off the
        end, so that the round-off of the step times cannot matter."""
        if self._before is not None:
            return 0
        two_pi = 2.0 * math.pi
        edge = two_pi * (math.floor(phase_rad / two_pi) + 1.0)
        crossing = math.ceil((edge - phase_rad) / (omega_radps * self.step_s))   # steps to the first one past it
        return max(0, crossing - 2 - margin)     # the step before the crossing measures

    def update(self, phase_rad: float, omega_radps: float, measure: object) -> np.ndarray | None:
        """The state at the cycle just completed, or None (see class docstring)."""
        two_pi = 2.0 * math.pi
        sample = None
        if self._before is not None:
            phase0, x0 = self._before
            x1 = measure()
            edge = two_pi * math.floor(phase_rad / two_pi)
            w = (edge - phase0) / (phase_rad - phase0) if phase_rad > phase0 else 1.0
            sample = x0 + w * (x1 - x0)
            if sample.size > X_PSI:      # heading: interpolate across the +-pi cut
                sample[X_PSI] = wrap_angle(x0[X_PSI] + w * wrap_angle(x1[X_PSI] - x0[X_PSI]))
            self._before = None
        nxt = phase_rad + omega_radps * self.step_s
        if math.floor(nxt / two_pi) > math.floor(phase_rad / two_pi):
            self._before = (phase_rad, measure())
        return sample
