"""Dryden turbulence and the 1-cosine gust (aero.turbulence) against
MIL-F-8785C: intensities and scale lengths, the fields' variance and
autocorrelation, determinism by seed."""
from __future__ import annotations

import numpy as np
import pytest

from aero.errors import ParameterError
from aero.turbulence import (
    FT,
    KT,
    autocorrelation_u,
    autocorrelation_vw,
    dryden_field,
    dryden_low_altitude,
    one_minus_cosine,
    wind_field,
)


def test_low_altitude_scales_meet_the_medium_altitude_model_at_1000_ft():
    """At h = 1000 ft the low-altitude formulas give L_u = L_v = L_w = 1000 ft
    and sigma_u = sigma_v = sigma_w = 0.1 W20 (isotropic, as the standard's
    medium-altitude model): W20 = 15, 30, 45 kt."""
    for severity, w20 in (("light", 15.0), ("moderate", 30.0), ("severe", 45.0)):
        s = dryden_low_altitude(1000.0 * FT, severity)
        for length in (s.length_u, s.length_v, s.length_w):
            assert length == pytest.approx(1000.0 * FT, rel=1e-12)
        for sigma in (s.sigma_u, s.sigma_v, s.sigma_w):
            assert sigma == pytest.approx(0.1 * w20 * KT, rel=1e-12)


def test_low_altitude_scales_at_100_m():
    """At h = 100 m (328 ft): L_w = h, L_u = h / (0.177 + 0.000823 h)^1.2
    (h in ft), sigma_u / sigma_w = 1 / (0.177 + 0.000823 h)^0.4; light:
    sigma_w = 1.5 kt."""
    s = dryden_low_altitude(100.0, "light")
    h = 100.0 / FT
    assert s.length_w == pytest.approx(100.0, rel=1e-12)
    assert s.length_u == pytest.approx(h / (0.177 + 0.000823 * h) ** 1.2 * FT, rel=1e-12)
    assert s.sigma_w == pytest.approx(1.5 * KT, rel=1e-12)
    assert s.sigma_u / s.sigma_w == pytest.approx(1.0 / (0.177 + 0.000823 * h) ** 0.4, rel=1e-12)
    with pytest.raises(ParameterError, match="turbulence: one of light, moderate, severe"):
        dryden_low_altitude(100.0, "strong")


@pytest.fixture(scope="module")
def field():
    s = dryden_low_altitude(60.0, "moderate")
    step = s.length_w / 25.0
    return s, step, dryden_field(s, 3000.0 * s.length_u, step, seed=3)


def test_field_has_the_dryden_variance(field):
    """Over 3000 longitudinal scale lengths the sample variances are the
    Dryden sigma^2 within 6 % (the sampling error of so long a record is
    about 3 %)."""
    s, _, f = field
    for k, sigma in enumerate((s.sigma_u, s.sigma_v, s.sigma_w)):
        assert f[:, k].var() == pytest.approx(sigma ** 2, rel=0.06)


def test_field_has_the_dryden_autocorrelation(field):
    """Sample autocorrelations at lags 0.5, 1 and 2 scale lengths equal
    R_u = sigma^2 e^(-xi/L) and R_v = sigma^2 (1 - xi/(2L)) e^(-xi/L) within
    0.06 sigma^2."""
    s, step, f = field
    for k, (sigma, length, R) in enumerate(((s.sigma_u, s.length_u, autocorrelation_u),
                                            (s.sigma_v, s.length_v, autocorrelation_vw),
                                            (s.sigma_w, s.length_w, autocorrelation_vw))):
        x = f[:, k] - f[:, k].mean()
        for lag_scales in (0.5, 1.0, 2.0):
            lag = int(round(lag_scales * length / step))
            sample = float(np.mean(x[:-lag] * x[lag:]))
            assert sample == pytest.approx(float(R(lag * step, sigma, length)), abs=0.06 * sigma ** 2)


def test_same_seed_same_field():
    """Identical seeds give identical fields; another seed another."""
    s = dryden_low_altitude(50.0, "light")
    a, b = (dryden_field(s, 500.0, 1.0, seed=7) for _ in range(2))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, dryden_field(s, 500.0, 1.0, seed=8))


def test_intensity_scale_scales_the_turbulence_only():
    """intensity_scale multiplies the Dryden field (linear in its
    intensities, so the same as scaling sigma_u, sigma_v, sigma_w) and
    leaves the gust as it is; 1 is the standard's field exactly."""
    kw = dict(turbulence="light", altitude_m=100.0, length_m=300.0, seed=3, gust_mps=1.5)
    full, scaled = wind_field(**kw).samples_w_mps, wind_field(**kw, intensity_scale=0.25).samples_w_mps
    gust = wind_field(gust_mps=1.5, length_m=300.0).samples_w_mps
    np.testing.assert_allclose(scaled - gust, 0.25 * (full - gust), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(wind_field(**kw, intensity_scale=1.0).samples_w_mps, full)


def test_one_minus_cosine_gust():
    """V_m / 2 (1 - cos(pi x / d)): V_m at x = d, 0 at 0 and 2 d and
    outside, its integral V_m d."""
    x = np.linspace(-5.0, 25.0, 30001)
    g = one_minus_cosine(x, 2.0, 10.0)
    assert g.max() == pytest.approx(2.0, abs=1e-6) and x[np.argmax(g)] == pytest.approx(10.0, abs=1e-3)
    assert np.all(g[(x < 0) | (x > 20)] == 0.0)
    assert np.trapezoid(g, x) == pytest.approx(20.0, rel=1e-6)
