"""Flap kinematics of thesis eq 3.1.

phi_w(t) = a0 + sum_{k=1..3} [a_k cos(k w t) + b_k sin(k w t)],  w = 2 pi f.

Angles in rad, time in s. phi_w > 0 is wing up for both wings; phi_w_dot < 0 is
the downstroke. The derivatives are exact derivatives of the series.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aero.errors import check_range


@dataclass(frozen=True)
class FlapKinematics:
    """The Fourier flap law at one flapping frequency.

    fourier_a_rad: (a0, a1, ..., an) cosine coefficients, rad.
    fourier_b_rad: (b1, ..., bn) sine coefficients, rad.
    freq_hz: flapping frequency, Hz.
    """
    fourier_a_rad: tuple
    fourier_b_rad: tuple
    freq_hz: float

    def __post_init__(self):
        check_range("freq_hz", self.freq_hz, 0.0, 1e3, "Hz", low_open=True)
        if len(self.fourier_a_rad) != len(self.fourier_b_rad) + 1:
            raise ValueError("fourier_a_rad needs one more entry (a0) than fourier_b_rad")

    @classmethod
    def from_vehicle(cls, vehicle, freq_hz: float) -> "FlapKinematics":
        k = vehicle.kinematics
        return cls(tuple(k.fourier_a_rad), tuple(k.fourier_b_rad), float(freq_hz))

    @property
    def omega_radps(self) -> float:
        return 2.0 * np.pi * self.freq_hz

    @property
    def period_s(self) -> float:
        return 1.0 / self.freq_hz

    def _terms(self, t_s):
        t = np.asarray(t_s, dtype=float)
        k = np.arange(1, len(self.fourier_b_rad) + 1)
        kw = k * self.omega_radps
        arg = np.multiply.outer(t, kw)
        return np.asarray(self.fourier_a_rad[1:]), np.asarray(self.fourier_b_rad), kw, np.cos(arg), np.sin(arg)

    def angle_rad(self, t_s):
        """phi_w(t), rad. Same shape as t_s."""
        a, b, _, c, s = self._terms(t_s)
        return self.fourier_a_rad[0] + c @ a + s @ b

    def rate_radps(self, t_s):
        """d phi_w / dt, rad/s."""
        a, b, kw, c, s = self._terms(t_s)
        return s @ (-a * kw) + c @ (b * kw)

    def accel_radps2(self, t_s):
        """d2 phi_w / dt2, rad/s^2."""
        a, b, kw, c, s = self._terms(t_s)
        return c @ (-a * kw**2) + s @ (-b * kw**2)

    def state(self, t_s):
        """(phi_w, phi_w_dot, phi_w_ddot) at t_s."""
        return self.angle_rad(t_s), self.rate_radps(t_s), self.accel_radps2(t_s)

    def phase(self, t_s):
        """Cycle phase t/T in [0, 1)."""
        return np.mod(np.asarray(t_s, dtype=float) * self.freq_hz, 1.0)

    def reversal_phases(self, samples: int = 4096) -> tuple[float, float]:
        """Phases (t/T) of the top (up -> down) and bottom (down -> up) reversals.

        Found as the zero crossings of phi_w_dot, refined by bisection.
        """
        T = self.period_s
        ph = np.linspace(0.0, 1.0, samples + 1)
        rate = self.rate_radps(ph * T)
        top = bottom = None
        for i in range(samples):
            r0, r1 = rate[i], rate[i + 1]
            if r0 == 0.0 or r0 * r1 < 0.0:
                lo, hi = ph[i], ph[i + 1]
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if np.sign(self.rate_radps(mid * T)) == np.sign(r0):
                        lo = mid
                    else:
                        hi = mid
                p = 0.5 * (lo + hi) % 1.0
                if r0 > 0.0 and top is None:
                    top = p
                elif r0 < 0.0 and bottom is None:
                    bottom = p
        if top is None or bottom is None:
            raise ValueError("flap law has no stroke reversal")
        return float(top), float(bottom)
