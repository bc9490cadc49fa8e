"""Every rigid-body Floquet mode of the 3 Hz trim, lateral ones included
(fwuav_mj.studies.trim), and the linear prediction against the nonlinear
flight."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.studies.trim import CycleMap, exact_dt, find_trim
from fwuav_mj.vehicle import load_vehicle

VEHICLE = load_vehicle()


@pytest.fixture(scope="module")
def full():
    return find_trim(VEHICLE, 3.0)


def _modulus(trim, label: str) -> float:
    return max(m["modulus"] for m in trim.modes if m["label"] == label)


def test_ten_labelled_rigid_body_modes(full):
    """Eight body states (V, alpha, q, theta, beta, p, r, phi) give eight
    multipliers; with heading and altitude (neutral, mu = 1) ten modes, each
    labelled: phugoid and short period pairs, Dutch roll pair, spiral, roll
    subsidence."""
    labels = [m["label"] for m in full.modes]
    assert len(full.multipliers) == 8 and len(labels) == 10
    for label, count in (("phugoid", 2), ("short period", 2), ("Dutch roll", 2), ("spiral", 1),
                         ("roll subsidence", 1), ("heading (neutral)", 1), ("altitude (neutral)", 1)):
        assert labels.count(label) == count, (label, labels)


def test_longitudinal_modes_do_not_depend_on_the_lateral_states(full):
    """At the symmetric trim the longitudinal and lateral motions decouple:
    the phugoid of the full state is the longitudinal-only trim's, and so is
    the orbit, to 1e-6."""
    longitudinal = find_trim(VEHICLE, 3.0, lateral=False)
    np.testing.assert_allclose(full.state[:4], longitudinal.state, atol=1e-9)
    np.testing.assert_allclose(full.state[4:8], 0.0, atol=1e-9)
    assert _modulus(full, "phugoid") == pytest.approx(_modulus(longitudinal, "phugoid"), abs=1e-6)


def test_roll_perturbation_grows_as_the_least_stable_mode_predicts(full):
    """1 deg of roll added to the trim: after the fast modes have died (3
    cycles) the roll grows per cycle as the spiral multiplier says, to 20 %
    of its growth rate ln|mu| (the flight is the nonlinear one-cycle map)."""
    mu = _modulus(full, "spiral")
    least_stable = max(m["modulus"] for m in full.modes if "neutral" not in m["label"])
    assert mu == least_stable
    cfg = FlightConfig.from_case(VEHICLE, "trim-3hz", duration_s=1.0, dt_s=exact_dt(3.0, 1e-3))
    cmap = CycleMap(VEHICLE, cfg)
    x = full.state.copy()
    x[7] += math.radians(1.0)
    rolls = []
    with cmap.sim:
        for _ in range(10):
            rolls.append(x[7] - full.state[7])
            x = cmap(x)
    growth = math.log(rolls[9] / rolls[3]) / 6.0
    assert growth == pytest.approx(math.log(mu), rel=0.2)


def test_fin_damps_the_dutch_roll():
    """The fin adds yaw damping and weathercock stiffness: the Dutch roll's
    multiplier is smaller with it than without."""
    with_fin = find_trim(VEHICLE, 3.0)
    without = find_trim(VEHICLE, 3.0, with_fin=False)
    assert _modulus(with_fin, "Dutch roll") < _modulus(without, "Dutch roll")
