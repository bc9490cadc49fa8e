"""Wagner's indicial response in Jones' form against its analytic step
response and Theodorsen's function (aero.wagner)."""
from __future__ import annotations

import numpy as np
import pytest

from aero.wagner import circulatory_angle, jones_transfer, lag_derivatives, lag_step, theodorsen, wagner_jones

V, C = 7.0, 0.18          # m/s, m: Cleo's airspeed and mean chord


def test_step_response_is_jones_wagner_function():
    """A unit step in alpha_qs from rest: the circulatory angle equals
    phi(s) = 1 - 0.165 e^(-0.0455 s) - 0.335 e^(-0.3 s), s = 2 V t / c, to
    1e-12 (the zero-order-hold update is exact for a held input); phi(0) =
    0.5 and phi -> 1."""
    dt, x = 1e-3, np.zeros(2)
    t = np.arange(1, 3001) * dt
    out = []
    for _ in t:
        lag_step(x, 1.0, V, C, dt)
        out.append(circulatory_angle(x, 1.0))
    np.testing.assert_allclose(out, wagner_jones(2 * V * t / C), rtol=0, atol=1e-12)
    assert wagner_jones(0.0) == pytest.approx(0.5, abs=1e-15)
    assert wagner_jones(1e4) == pytest.approx(1.0, abs=1e-12)


def test_derivatives_agree_with_the_exact_step():
    """lag_derivatives is the rate of lag_step: (x(dt) - x(0)) / dt -> dx/dt
    to first order (relative error b (2V/c) dt / 2 = 1.2e-6 at dt 1e-7 s)."""
    x0 = np.array([0.03, -0.02])
    d = np.empty(2)
    lag_derivatives(x0, 0.1, V, C, d)
    x = x0.copy()
    lag_step(x, 0.1, V, C, 1e-7)
    np.testing.assert_allclose((x - x0) / 1e-7, d, rtol=3e-6)


@pytest.mark.parametrize("k", [0.1, 0.3])
def test_time_response_to_a_sinusoid_is_the_transfer_function(k):
    """alpha_qs = sin(omega t), omega = 2 V k / c, integrated for 40 cycles:
    the last cycles' amplitude and phase equal jones_transfer(k) (0.2 % and
    0.2 deg; the steps are 1/2000 of a cycle)."""
    omega = 2 * V * k / C
    n_cycle = 2000
    dt = 2 * np.pi / omega / n_cycle
    x = np.zeros(2)
    t = np.arange(40 * n_cycle) * dt
    y = np.empty(t.size)
    for i, ti in enumerate(t):
        a = np.sin(omega * (ti + 0.5 * dt))     # the input held over the step, at its midpoint
        lag_step(x, a, V, C, dt)
        y[i] = circulatory_angle(x, np.sin(omega * (ti + dt)))
    last = slice(-10 * n_cycle, None)
    tt = t[last] + dt
    # least squares y = a sin + b cos  ->  response a + i b of e^(i omega t)
    basis = np.column_stack([np.sin(omega * tt), np.cos(omega * tt)])
    (a, b), *_ = np.linalg.lstsq(basis, y[last], rcond=None)
    H = jones_transfer(k)
    assert abs(complex(a, b)) == pytest.approx(abs(H), rel=2e-3)
    assert np.degrees(np.angle(complex(a, b))) == pytest.approx(np.degrees(np.angle(H)), abs=0.2)


@pytest.mark.parametrize("k", [0.05, 0.1, 0.2, 0.3, 0.5])
def test_jones_approximates_theodorsen(k):
    """Jones' two exponentials reproduce Theodorsen's C(k) within 2 % in
    magnitude and 2 deg in phase over k = 0.05-0.5 (the flapping range of
    Cleo: k = pi f c / V = 0.2 at 3 Hz); C(0.1) = 0.8319 - 0.1723 i
    (Theodorsen's tables)."""
    Cj, Ct = jones_transfer(k), theodorsen(k)
    assert abs(Cj) == pytest.approx(abs(Ct), rel=0.02)
    assert np.degrees(np.angle(Cj)) == pytest.approx(np.degrees(np.angle(Ct)), abs=2.0)
    if k == 0.1:
        assert Ct.real == pytest.approx(0.8319, abs=5e-4) and Ct.imag == pytest.approx(-0.1723, abs=5e-4)


def test_transfer_limits():
    """Quasi-steady (k -> 0): C -> 1; impulsive (k -> infinity): C -> 1/2,
    for both Jones' form and Theodorsen's function."""
    assert jones_transfer(1e-9) == pytest.approx(1.0, abs=1e-7)
    assert abs(jones_transfer(1e6) - 0.5) < 1e-5
    assert abs(theodorsen(1e-4) - 1.0) < 2e-3
    assert abs(theodorsen(1e4) - 0.5) < 1e-4
