"""Atmospheric turbulence and gusts: the Dryden model and the 1-cosine gust.

Low-altitude Dryden turbulence (MIL-F-8785C, MIL-HDBK-1797), altitude h
below 1000 ft. In feet and knots, as the standard states them:

    L_w = h,   L_u = L_v = h / (0.177 + 0.000823 h)^1.2
    sigma_w = 0.1 W20,   sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4

with the wind speed at 20 ft W20 = 15, 30, 45 kt for light, moderate and
severe turbulence. The field is frozen and the vehicle flies through it, so
each component is a random function of the distance xi along the flight
path with the Dryden autocorrelations

    R_u(xi) = sigma_u^2 exp(-xi / L_u)                       (longitudinal)
    R_v(xi) = sigma_v^2 (1 - xi / (2 L_v)) exp(-xi / L_v)    (lateral, vertical)

realised exactly on a grid of step d_xi: u as the first-order
autoregression it is, v and w as the two-state Markov process of the Dryden
filter (1 + sqrt(3) L s) / (1 + L s)^2, discretised exactly (matrix
exponential, Van Loan's method for the noise covariance), driven by seeded
white noise (numpy Generator). Everything in SI inside: m, m/s.

The discrete gust (MIL-F-8785C): v(x) = V_m / 2 (1 - cos(pi x / d_m)) for
0 <= x <= 2 d_m, zero elsewhere.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aero.errors import ParameterError, check_range

FT = 0.3048                    # m
KT = 0.514444                  # m/s
W20_KT = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
SEVERITIES = tuple(W20_KT)
MAX_ALTITUDE_FT = 1000.0       # the low-altitude model's range


@dataclass(frozen=True)
class DrydenScales:
    """Intensities (m/s) and scale lengths (m) of the three components, in
    the path axes (u along the flight path, v lateral, w vertical)."""
    sigma_u: float
    sigma_v: float
    sigma_w: float
    length_u: float
    length_v: float
    length_w: float


def dryden_low_altitude(altitude_m: float, severity: str) -> DrydenScales:
    """MIL-F-8785C low-altitude intensities and scale lengths at altitude_m
    (m above ground, 0 < h <= 1000 ft; clamped to 10 ft below, as the
    standard's 10 ft lower end of the model)."""
    if severity not in W20_KT:
        raise ParameterError(f"turbulence: one of {', '.join(SEVERITIES)}, got {severity!r}")
    h_ft = check_range("altitude", altitude_m, 0.0, MAX_ALTITUDE_FT * FT, "m", low_open=True) / FT
    h_ft = max(h_ft, 10.0)
    denom = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * W20_KT[severity] * KT
    sigma_uv = sigma_w / denom ** 0.4
    length_uv = h_ft / denom ** 1.2 * FT
    return DrydenScales(sigma_uv, sigma_uv, sigma_w, length_uv, length_uv, h_ft * FT)


def autocorrelation_u(xi_m: float | np.ndarray, sigma: float, length_m: float) -> np.ndarray:
    """Dryden longitudinal autocorrelation R_u(xi), (m/s)^2."""
    return sigma ** 2 * np.exp(-np.abs(np.asarray(xi_m, dtype=float)) / length_m)


def autocorrelation_vw(xi_m: float | np.ndarray, sigma: float, length_m: float) -> np.ndarray:
    """Dryden lateral and vertical autocorrelation R_v(xi), (m/s)^2."""
    x = np.abs(np.asarray(xi_m, dtype=float)) / length_m
    return sigma ** 2 * (1.0 - 0.5 * x) * np.exp(-x)


def _first_order(n: int, step_m: float, sigma: float, length_m: float, noise: np.ndarray) -> np.ndarray:
    a = math.exp(-step_m / length_m)
    out = np.empty(n)
    x = sigma * noise[0]                         # stationary start
    b = sigma * math.sqrt(1.0 - a * a)
    for k in range(n):
        out[k] = x
        x = a * x + b * noise[k + 1]
    return out


def _second_order(n: int, step_m: float, sigma: float, length_m: float, noise: np.ndarray) -> np.ndarray:
    """The Dryden v/w process: white noise of unit spectral density through
    sigma sqrt(L / pi) (1 + sqrt(3) L s) / (1 + L s)^2 in the path variable,
    as a two-state system z' = A z + B n, v = C z, sampled exactly."""
    from scipy.linalg import cholesky, expm
    L = length_m
    A = np.array([[0.0, 1.0], [-1.0 / L ** 2, -2.0 / L]])
    B = np.array([[0.0], [1.0 / L ** 2]])
    gain = sigma * math.sqrt(L / math.pi)
    C = gain * np.array([1.0, math.sqrt(3.0) * L])
    # Van Loan: the exact transition and the covariance of the accumulated noise. With
    # one-sided spectra (the standard's, integral over 0..inf = sigma^2) and this gain, the
    # driving white noise has intensity pi: variance = (q / pi) int_0^inf |H|^2 dOmega = sigma^2
    q = math.pi
    M = np.zeros((4, 4))
    M[:2, :2], M[:2, 2:], M[2:, 2:] = -A, q * B @ B.T, A.T
    E = expm(M * step_m)
    Phi = E[2:, 2:].T
    Qd = Phi @ E[:2, 2:]
    Qd = 0.5 * (Qd + Qd.T)
    Lq = cholesky(Qd, lower=True)
    # the stationary covariance P solves P = Phi P Phi^T + Qd
    P = _stationary(Phi, Qd)
    z = cholesky(P, lower=True) @ noise[0:2]
    out = np.empty(n)
    for k in range(n):
        out[k] = C @ z
        z = Phi @ z + Lq @ noise[2 + 2 * k:4 + 2 * k]
    return out


def _stationary(Phi: np.ndarray, Qd: np.ndarray) -> np.ndarray:
    from scipy.linalg import solve_discrete_lyapunov
    P = solve_discrete_lyapunov(Phi, Qd)
    return 0.5 * (P + P.T)


def dryden_field(scales: DrydenScales, length_m: float, step_m: float, seed: int) -> np.ndarray:
    """A frozen Dryden field along the flight path: (n, 3) velocities (u, v,
    w), m/s, at xi = 0, step, 2 step, ... up to length_m; the same seed gives
    the same field. step_m should be well below the shortest scale length."""
    check_range("turbulence step", step_m, 0.0, 0.25 * min(scales.length_u, scales.length_w), "m", low_open=True)
    n = int(check_range("turbulence length", length_m, step_m, 1e8, "m") / step_m) + 1
    rng = np.random.default_rng(int(seed))
    u = _first_order(n, step_m, scales.sigma_u, scales.length_u, rng.standard_normal(n + 1))
    v = _second_order(n, step_m, scales.sigma_v, scales.length_v, rng.standard_normal(2 * n + 2))
    w = _second_order(n, step_m, scales.sigma_w, scales.length_w, rng.standard_normal(2 * n + 2))
    return np.column_stack([u, v, w])


def one_minus_cosine(x_m: float | np.ndarray, amplitude_mps: float, half_length_m: float) -> np.ndarray:
    """The MIL-F-8785C discrete gust: V_m / 2 (1 - cos(pi x / d_m)) on
    0 <= x <= 2 d_m (x the distance into the gust, m), 0 elsewhere; m/s."""
    d = check_range("gust length", half_length_m, 0.0, 1e5, "m", low_open=True)
    x = np.asarray(x_m, dtype=float)
    inside = (x >= 0.0) & (x <= 2.0 * d)
    return np.where(inside, 0.5 * amplitude_mps * (1.0 - np.cos(np.pi * x / d)), 0.0)


@dataclass(frozen=True)
class WindField:
    """The wind a flight flies through, world axes (x forward along the
    initial flight path, y left, z up), m/s: a steady wind plus a frozen
    field sampled along world x from x0_m every step_m (None: steady only).
    at(x) is what the MuJoCo kernel interpolates (fwuav_mj.sim.wind_kernel)."""
    steady_w_mps: tuple = (0.0, 0.0, 0.0)
    x0_m: float = 0.0
    step_m: float = 1.0
    samples_w_mps: np.ndarray | None = None      # (n >= 2, 3)

    def at(self, x_m: float | np.ndarray) -> np.ndarray:
        """The wind at world x (any shape), (..., 3) m/s: linear, held at the ends."""
        x = np.asarray(x_m, dtype=float)
        out = np.broadcast_to(np.asarray(self.steady_w_mps, dtype=float), x.shape + (3,)).copy()
        if self.samples_w_mps is not None:
            n = self.samples_w_mps.shape[0]
            s = np.clip((x - self.x0_m) / self.step_m, 0.0, n - 1)
            i = np.minimum(s.astype(int), n - 2)
            t = (s - i)[..., None]
            out += (1.0 - t) * self.samples_w_mps[i] + t * self.samples_w_mps[i + 1]
        return out


def wind_field(steady_w_mps: tuple = (0.0, 0.0, 0.0), turbulence: str | None = None, altitude_m: float = 100.0,
               x0_m: float = -20.0, length_m: float = 1000.0, seed: int = 0, gust_mps: float = 0.0,
               gust_half_length_m: float = 10.0, gust_start_m: float = 50.0, step_m: float = 0.5,
               intensity_scale: float = 1.0) -> WindField:
    """A flight's wind: steady, plus Dryden turbulence of a severity
    (light, moderate, severe; its u, v, w along world x, y, z) with its
    intensities times intensity_scale (the field is linear in them), plus a
    vertical 1-cosine gust starting at world x = gust_start_m, over world x
    from x0_m for length_m. Seeded: the same arguments give the same field."""
    if turbulence is None and gust_mps == 0.0:
        return WindField(tuple(float(w) for w in steady_w_mps))
    x = x0_m + step_m * np.arange(int(length_m / step_m) + 2)
    samples = np.zeros((x.size, 3))
    if turbulence is not None:
        scales = dryden_low_altitude(altitude_m, turbulence)
        samples += intensity_scale * dryden_field(scales, (x.size - 1) * step_m, step_m, seed)[:x.size]
    if gust_mps != 0.0:
        samples[:, 2] += one_minus_cosine(x - gust_start_m, gust_mps, gust_half_length_m)
    return WindField(tuple(float(w) for w in steady_w_mps), float(x0_m), float(step_m), samples)
