"""Sampling the flight state once a flap cycle (fwuav_mj.sim.flight_state)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fwuav_mj.sim.flight_state import N_FLIGHT_STATE, X_PSI, CycleSampler, wrap_angle


def test_sampler_interpolates_to_the_whole_cycle():
    """A state linear in time, x = a + b t, sampled by steps of dt = 1 ms at
    3.3 Hz (the cycle is no whole number of steps), comes out at each
    whole cycle k / f exactly (linear interpolation of a linear signal,
    1e-12), once per cycle."""
    f, dt = 3.3, 1e-3
    omega = 2 * math.pi * f
    a, b = np.linspace(1.0, 2.0, N_FLIGHT_STATE), np.linspace(-0.5, 0.5, N_FLIGHT_STATE)
    b[X_PSI] = 0.01
    sampler = CycleSampler(dt)
    samples = []
    for i in range(2000):
        t = i * dt
        x = sampler.update(omega * t, omega, lambda t=t: a + b * t)
        if x is not None:
            samples.append(x)
    assert len(samples) == math.floor(1999 * dt * f)
    for k, x in enumerate(samples, start=1):
        assert np.allclose(x, a + b * k / f, rtol=0, atol=1e-12)


def test_sampler_interpolates_the_heading_across_the_cut():
    """A heading passing +pi to -pi between the two steps is interpolated on
    the circle, not through zero."""
    sampler = CycleSampler(0.1)
    before, after = np.zeros(N_FLIGHT_STATE), np.zeros(N_FLIGHT_STATE)
    before[X_PSI], after[X_PSI] = math.pi - 0.1, -math.pi + 0.1
    assert sampler.update(2 * math.pi - 0.5, 10.0, lambda: before) is None
    x = sampler.update(2 * math.pi + 0.5, 10.0, lambda: after)
    assert abs(wrap_angle(x[X_PSI] - math.pi)) == pytest.approx(0.0, abs=1e-12)
