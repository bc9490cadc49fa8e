"""The twist rate the unsteady model uses is the exact time derivative of
the interpolated, blended twist table (aero.loads.twist_rate_at_stations)."""
from __future__ import annotations

import numpy as np

from fwuav_mj.vehicle import load_vehicle
from fwuav_mj.vehicle.aero_model import wing_pair

WING = wing_pair(load_vehicle().for_model("unsteady"), 4.7)


def test_rate_is_the_derivative_of_the_twist():
    """At 400 times over a cycle, away from the table's phi nodes and the
    blend windows' edges (where the derivative jumps), the analytic rate
    equals a central difference of the twist, h = 1e-7 s, to 1e-4 rad/s;
    where it jumps the difference lies between the one-sided rates."""
    T = WING.kinematics.period_s
    h = 1e-7
    checked = 0
    for t in np.linspace(0.0, T, 400, endpoint=False) + 0.1234e-3:
        fd = (WING.twist_rad(t + h) - WING.twist_rad(t - h)) / (2 * h)
        left, right = WING.twist_rate_radps(t - 2 * h), WING.twist_rate_radps(t + 2 * h)
        smooth = np.abs(left - right) < 1e-3     # no jump within +-2h (jumps are 0.1-20 rad/s)
        exact = WING.twist_rate_radps(t)
        np.testing.assert_allclose(exact[smooth], fd[smooth], rtol=0, atol=1e-4)
        lo, hi = np.minimum(left, right), np.maximum(left, right)
        assert np.all((fd[~smooth] >= lo[~smooth] - 1e-5) & (fd[~smooth] <= hi[~smooth] + 1e-5))
        checked += int(smooth.sum())
    assert checked > 0.9 * 400 * WING.n_stations


def test_rate_integrates_to_the_twist_change():
    """Integrating the rate over a stretch of the cycle (trapezoids, 20000
    steps) gives the change of the twist over it, to 1e-4 rad."""
    T = WING.kinematics.period_s
    t = np.linspace(0.1 * T, 0.7 * T, 20001)
    rates = np.array([WING.twist_rate_radps(x) for x in t])
    change = np.trapezoid(rates, t, axis=0)
    np.testing.assert_allclose(change, WING.twist_rad(t[-1]) - WING.twist_rad(t[0]), rtol=0, atol=1e-4)
