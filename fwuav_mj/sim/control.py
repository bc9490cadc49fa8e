"""Altitude hold through the tail (``fwuav fly --hold-altitude``).

Two PI loops, on signals low-passed over one flap period (the fuselage rocks
about +-15 deg at the flap frequency; the loops act on the cycle-mean
motion):

  outer:  theta_cmd = theta_0 + K_h e_h + K_hi int(e_h) dt - K_hd h_dot
  inner:  delta     = delta_0 - [K_th e_th + K_thi int(e_th) dt] + K_q q

with e_h = h_ref - h (m), e_th = theta_cmd - theta (rad), delta the tail
setting command (rad, trailing edge down +; a more negative tail angle pushes
the tail down and the nose up, hence the minus sign), theta_0 the initial
pitch and delta_0 the tail setting of the run. The command is limited to
delta_0 +- MAX_DEFLECTION_RAD and the integrators stop winding up at the
limit. Gains (SI, per rad):
"""
from __future__ import annotations

import math
from dataclasses import dataclass

GAINS = dict(
    K_h=0.10,      # rad of pitch per m of altitude error
    K_hi=0.02,     # rad per m s
    K_hd=0.15,     # rad per m/s of climb rate
    K_th=0.8,      # rad of tail per rad of pitch error
    K_thi=0.4,     # rad of tail per rad s
    K_q=0.05,      # rad of tail per rad/s of pitch rate
)
MAX_PITCH_CMD_RAD = math.radians(15.0)
MAX_DEFLECTION_RAD = math.radians(15.0)
__doc__ += "\n".join(f"  {k} = {v}" for k, v in GAINS.items())
# What the controller reports each step (the recorder's "control" channel and
# the logs' /control topic, in this order).
TERMS = ("altitude_ref_m", "altitude_error_m", "pitch_cmd_rad", "tail_cmd_rad", "altitude_integral_m_s")


@dataclass
class AltitudeHold:
    """State of the controller; update() once a step."""
    altitude_ref_m: float
    pitch_0_rad: float
    tail_0_rad: float
    period_s: float            # low-pass time constant: one flap period
    gains: dict = None

    def __post_init__(self) -> None:
        self.gains = dict(GAINS if self.gains is None else self.gains)
        self.h_f = None
        self.hdot_f = 0.0
        self.theta_f = self.pitch_0_rad
        self.q_f = 0.0
        self.int_h = 0.0
        self.int_th = 0.0
        self.terms = (self.altitude_ref_m, 0.0, self.pitch_0_rad, self.tail_0_rad, 0.0)

    def update(self, dt_s: float, h_m: float, hdot_mps: float, theta_rad: float, q_radps: float) -> float:
        """New tail command (rad) from the current state."""
        g = self.gains
        a = dt_s / (self.period_s + dt_s)
        if self.h_f is None:
            self.h_f = h_m
        self.h_f += a * (h_m - self.h_f)
        self.hdot_f += a * (hdot_mps - self.hdot_f)
        self.theta_f += a * (theta_rad - self.theta_f)
        self.q_f += a * (q_radps - self.q_f)
        e_h = self.altitude_ref_m - self.h_f
        theta_cmd = self.pitch_0_rad + g["K_h"] * e_h + g["K_hi"] * self.int_h - g["K_hd"] * self.hdot_f
        theta_sat = max(self.pitch_0_rad - MAX_PITCH_CMD_RAD, min(self.pitch_0_rad + MAX_PITCH_CMD_RAD, theta_cmd))
        e_th = theta_sat - self.theta_f
        delta = self.tail_0_rad - (g["K_th"] * e_th + g["K_thi"] * self.int_th) + g["K_q"] * self.q_f
        lo, hi = self.tail_0_rad - MAX_DEFLECTION_RAD, self.tail_0_rad + MAX_DEFLECTION_RAD
        delta_sat = max(lo, min(hi, delta))
        if delta_sat == delta and theta_sat == theta_cmd:   # no wind-up at the limits
            self.int_h += e_h * dt_s
            self.int_th += e_th * dt_s
        self.terms = (self.altitude_ref_m, e_h, theta_sat, delta_sat, self.int_h)
        return delta_sat
