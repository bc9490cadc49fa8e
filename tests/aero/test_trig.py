"""aero.trig.atan2 and sincos against math.atan2, sin and cos (glibc, correctly rounded to within an ulp)."""
import math

import numpy as np
import pytest
from numba import njit

from aero.trig import atan2, sincos


@njit(error_model="numpy")
def _many(y, x, out):
    for k in range(x.shape[0]):
        out[k] = atan2(y[k], x[k])


def _ulps(y, x):
    ours = np.empty_like(x)
    _many(y, x, ours)
    ref = np.array([math.atan2(a, b) for a, b in zip(y, x)])
    return np.abs(ours - ref) / np.spacing(np.abs(ref))


def test_within_two_ulp_over_ten_decades():
    rng = np.random.default_rng(7)
    n = 400_000
    y = rng.standard_normal(n) * 10.0 ** rng.uniform(-5, 5, n)
    x = rng.standard_normal(n) * 10.0 ** rng.uniform(-5, 5, n)
    assert _ulps(y, x).max() <= 2.0


def test_within_two_ulp_over_flight_inflows():
    # a strip's (u_z, -u_x): air from ahead at 3-10 m/s, normal parts up to +-6 m/s
    rng = np.random.default_rng(8)
    n = 400_000
    ulps = _ulps(rng.uniform(-6.0, 6.0, n), rng.uniform(3.0, 10.0, n))
    assert ulps.max() <= 2.0
    assert np.mean(ulps > 1.0) < 1e-4        # 2 ulp is rare: most differ by 0 or 1


@pytest.mark.parametrize("y, x", [(0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0), (1.0, 1.0), (-1.0, -1.0),
                                  (1.0, -1.0), (1e-300, 1.0), (math.inf, 1.0), (1.0, -math.inf), (0.0, 0.0),
                                  (0.66, 1.0), (1.0, 0.66), (-3.0, -1e-12), (-0.0, -1.0), (-0.0, 1.0),
                                  (0.0, -0.0), (-0.0, -0.0), (-0.0, 0.0)])
def test_octants_axes_and_limits(y, x):
    out = np.empty(1)
    _many(np.array([y]), np.array([x]), out)
    assert out[0] == pytest.approx(math.atan2(y, x), rel=3e-16, abs=0.0)
    assert math.copysign(1.0, out[0]) == math.copysign(1.0, math.atan2(y, x))    # signed zeros and pi


@pytest.mark.parametrize("y, x", [(math.nan, 1.0), (1.0, math.nan), (math.nan, math.nan), (math.inf, math.nan)])
def test_nan_propagates(y, x):
    out = np.empty(1)
    _many(np.array([y]), np.array([x]), out)
    assert math.isnan(out[0])


@njit(error_model="numpy")
def _many_sincos(x, s, c):
    for k in range(x.shape[0]):
        s[k], c[k] = sincos(x[k])


def _sincos_ulps(x):
    s, c = np.empty_like(x), np.empty_like(x)
    _many_sincos(x, s, c)
    ref_s = np.array([math.sin(v) for v in x])
    ref_c = np.array([math.cos(v) for v in x])
    return np.abs(s - ref_s) / np.spacing(np.abs(ref_s)), np.abs(c - ref_c) / np.spacing(np.abs(ref_c))


@pytest.mark.parametrize("half_range", [1.0, 4.0, 100.0])
def test_sincos_within_two_ulp(half_range):
    """Cephes' sin and cos on one reduction: within 2 ulp of glibc's (which
    is within 1 ulp of the exact value) over the kernels' angles and beyond."""
    x = np.random.default_rng(9).uniform(-half_range, half_range, 400_000)
    us, uc = _sincos_ulps(x)
    assert us.max() <= 2.0 and uc.max() <= 2.0
    assert np.mean(us > 1.0) < 1e-4 and np.mean(uc > 1.0) < 1e-4


@pytest.mark.parametrize("x", [0.0, -0.0, 1e-300, -1e-300, math.pi / 4, -math.pi / 4, math.pi / 2, 3 * math.pi / 4,
                               math.pi, -math.pi, 1.5 * math.pi, 2 * math.pi, 1e6 + 0.5])
def test_sincos_octants_and_signed_zero(x):
    """At the zeros of sin and cos (multiples of pi / 2) the result is the
    reduction's remainder: pi / 4 in three parts carries about 100 bits, so it
    is exact to about 1e-30 in absolute terms there, not in relative."""
    s, c = np.empty(1), np.empty(1)
    _many_sincos(np.array([x]), s, c)
    assert s[0] == pytest.approx(math.sin(x), rel=4.5e-16, abs=1e-30)
    assert c[0] == pytest.approx(math.cos(x), rel=4.5e-16, abs=1e-30)
    assert math.copysign(1.0, s[0]) == math.copysign(1.0, math.sin(x))      # sin(-0) = -0


@pytest.mark.parametrize("x", [math.nan, math.inf, -math.inf])
def test_sincos_of_nan_and_infinity_is_nan(x):
    s, c = np.empty(1), np.empty(1)
    _many_sincos(np.array([x]), s, c)
    assert math.isnan(s[0]) and math.isnan(c[0])
