"""Flap kinematics of thesis eq 3.1.

phi_w(t) = a0 + sum_{k=1..3} [a_k cos(k w t) + b_k sin(k w t)],  w = 2 pi f.

Angles in rad, time in s. phi_w > 0 is wing up for both wings; phi_w_dot < 0 is
the downstroke. The derivatives are exact derivatives of the series.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

from aero.errors import check_range


@njit(cache=True, inline="always")
def flap_state(t_s: float, fourier_a: np.ndarray, fourier_b: np.ndarray,
               omega_radps: float, phase0_rad: float = 0.0) -> tuple[float, float, float]:
    """(phi_w, phi_w_dot, phi_w_ddot) of eq 3.1 at one time, rad, rad/s, rad/s^2.

    fourier_a: (a0, a1, ..., an); fourier_b: (b1, ..., bn); float arrays.
    The law is evaluated at the flap phase omega t_s + phase0_rad (rad):
    t_s is the time since the frequency was last set (FlapClock), 0 phase
    the top of the stroke. The one implementation of the series:
    FlapKinematics and the MuJoCo callback both call it.
    """
    phi = fourier_a[0]
    rate = 0.0
    acc = 0.0
    for k in range(1, fourier_a.shape[0]):
        kw = k * omega_radps
        c = np.cos(kw * t_s + k * phase0_rad)
        s = np.sin(kw * t_s + k * phase0_rad)
        a = fourier_a[k]
        b = fourier_b[k - 1]
        phi += a * c + b * s
        rate += kw * (-a * s + b * c)
        acc += -kw * kw * (a * c + b * s)
    return phi, rate, acc


@njit(cache=True, inline="always")
def cycle_phase(t_s: float, omega_radps: float, phase0_rad: float = 0.0) -> float:
    """The flap cycle's phase in [0, 1) at the flap phase omega t_s + phase0_rad (flap_state)."""
    return ((t_s * omega_radps + phase0_rad) / (2.0 * np.pi)) % 1.0


@njit(cache=True)
def _flap_state_array(t_s: np.ndarray, fourier_a: np.ndarray, fourier_b: np.ndarray, omega_radps: float,
                      out: np.ndarray) -> None:
    for i in range(t_s.shape[0]):
        out[0, i], out[1, i], out[2, i] = flap_state(t_s[i], fourier_a, fourier_b, omega_radps)


@dataclass
class FlapClock:
    """The flap phase of a law whose frequency may change in flight (a throttle).

    theta(t) = phase0_rad + omega_radps (t - t0_s), rad: continuous when
    retime() changes the frequency at t, so the wings never jump. With t0 = 0
    and phase0 = 0 it is omega t, bit for bit.
    """
    omega_radps: float
    t0_s: float = 0.0
    phase0_rad: float = 0.0       # in [0, 2 pi)
    turns: int = 0                # whole cycles flown before t0

    def flap_time(self, t_s: float) -> float:
        """Time since the frequency was last set, s (flap_state's t_s)."""
        return t_s - self.t0_s

    def total_phase_rad(self, t_s: float) -> float:
        """The phase flown since the start, rad (2 pi a cycle)."""
        return 2.0 * np.pi * self.turns + self.phase0_rad + self.omega_radps * (t_s - self.t0_s)

    def retime(self, t_s: float, omega_radps: float) -> None:
        """Flap at omega_radps from time t_s on, continuing the phase."""
        phase = self.phase0_rad + self.omega_radps * (t_s - self.t0_s)
        whole = int(phase // (2.0 * np.pi))
        self.turns += whole
        self.phase0_rad = phase - 2.0 * np.pi * whole
        self.t0_s, self.omega_radps = t_s, omega_radps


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

    @property
    def omega_radps(self) -> float:
        return 2.0 * np.pi * self.freq_hz

    @property
    def period_s(self) -> float:
        return 1.0 / self.freq_hz

    @property
    def a_array(self) -> np.ndarray:
        return np.asarray(self.fourier_a_rad, dtype=float)

    @property
    def b_array(self) -> np.ndarray:
        return np.asarray(self.fourier_b_rad, dtype=float)

    def state(self, t_s: float | np.ndarray) -> tuple[float, float, float] | tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(phi_w, phi_w_dot, phi_w_ddot) at t_s (scalar or array, same shape)."""
        t = np.asarray(t_s, dtype=float)
        out = np.empty((3, t.size))
        _flap_state_array(t.ravel(), self.a_array, self.b_array, self.omega_radps, out)
        if t.ndim == 0:
            return float(out[0, 0]), float(out[1, 0]), float(out[2, 0])
        return tuple(o.reshape(t.shape) for o in out)

    def angle_rad(self, t_s: float | np.ndarray) -> float | np.ndarray:
        """phi_w(t), rad. Same shape as t_s."""
        return self.state(t_s)[0]

    def rate_radps(self, t_s: float | np.ndarray) -> float | np.ndarray:
        """d phi_w / dt, rad/s."""
        return self.state(t_s)[1]

    def accel_radps2(self, t_s: float | np.ndarray) -> float | np.ndarray:
        """d2 phi_w / dt2, rad/s^2."""
        return self.state(t_s)[2]

    def phase(self, t_s: float | np.ndarray) -> float | np.ndarray:
        """Cycle phase t/T in [0, 1)."""
        return np.mod(np.asarray(t_s, dtype=float) * self.freq_hz, 1.0)

    def reversal_phases(self, samples: int = 4096) -> tuple[float, float]:
        """Phases (t/T) of the top (up -> down) and bottom (down -> up) reversals.

        Found as the zero crossings of phi_w_dot, refined by bisection.
        """
        return _reversal_phases(self, samples)


@lru_cache(maxsize=256)   # the law is frozen (hashable by its coefficients): found once per law, not per model built
def _reversal_phases(kin: FlapKinematics, samples: int) -> tuple[float, float]:
    """FlapKinematics.reversal_phases."""
    T = kin.period_s
    ph = np.linspace(0.0, 1.0, samples + 1)
    rate = kin.rate_radps(ph * T)
    top = bottom = None
    for i in range(samples):
        r0, r1 = rate[i], rate[i + 1]
        if r0 == 0.0 or r0 * r1 < 0.0:
            lo, hi = ph[i], ph[i + 1]
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                if np.sign(kin.rate_radps(mid * T)) == np.sign(r0):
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

