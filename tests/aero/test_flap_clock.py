"""The flap clock: a flap law whose frequency changes in flight (aero.kinematics.FlapClock)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aero.kinematics import FlapClock, cycle_phase, flap_state

A = np.array([0.05, 0.6, 0.02, -0.03])      # a0..a3, rad
B = np.array([0.1, -0.04, 0.01])             # b1..b3, rad


def test_clock_at_rest_is_omega_t_bit_for_bit():
    """A clock that was never retimed (t0 = 0, phase 0) gives eq 3.1 at
    omega t in the same floats as the series without a phase (phase 0 adds
    exactly 0), and the series agrees with eq 3.1 written out here (1e-15);
    the cycle phase is (t omega / 2 pi) mod 1 exactly."""
    omega = 2 * math.pi * 3.0
    clock = FlapClock(omega)
    for t in (0.0, 0.0123, 1.0 / 3.0, 17.77):
        at_rest = flap_state(clock.flap_time(t), A, B, clock.omega_radps, clock.phase0_rad)
        assert at_rest == flap_state(t, A, B, omega)
        ref = (A[0] + sum(A[k] * math.cos(k * omega * t) + B[k - 1] * math.sin(k * omega * t) for k in (1, 2, 3)))
        assert at_rest[0] == pytest.approx(ref, abs=1e-15)
        assert cycle_phase(clock.flap_time(t), omega, clock.phase0_rad) == (t * omega / (2.0 * np.pi)) % 1.0


def test_retime_keeps_the_wings_continuous():
    """Changing the frequency at t1 keeps the phase, so phi_w is continuous
    there (to round-off) and its rate scales with the new frequency; the
    total phase counts the whole cycles flown."""
    clock = FlapClock(2 * math.pi * 3.0)
    t1 = 2.345
    before = flap_state(clock.flap_time(t1), A, B, clock.omega_radps, clock.phase0_rad)
    total = clock.total_phase_rad(t1)
    clock.retime(t1, 2 * math.pi * 3.5)
    after = flap_state(clock.flap_time(t1), A, B, clock.omega_radps, clock.phase0_rad)
    assert after[0] == pytest.approx(before[0], abs=1e-12)
    assert after[1] == pytest.approx(before[1] * 3.5 / 3.0, rel=1e-12)
    assert clock.total_phase_rad(t1) == pytest.approx(total, abs=1e-12)
    assert clock.turns == math.floor(3.0 * t1)
    assert clock.total_phase_rad(t1 + 1.0) == pytest.approx(total + 2 * math.pi * 3.5, abs=1e-9)
