"""aero.trig.atan2 against math.atan2 (glibc, correctly rounded to within an ulp)."""
import math

import numpy as np
import pytest
from numba import njit

from aero.trig import atan2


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
