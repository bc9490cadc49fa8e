"""The periodic trim with the unsteady model: its lag and stall states are
part of the orbit and of the monodromy matrix (fwuav_mj.studies.trim; the
longitudinal states here, to keep the shooting small)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aero.unsteady import N_STATES
from fwuav_mj.studies.trim import CycleMap, find_trim
from fwuav_mj.vehicle import load_vehicle

STRIPS = 6    # a coarse wing keeps the (4 + 3 x 2N)-state shooting fast


@pytest.fixture(scope="module")
def vehicle():
    v = load_vehicle().for_model("unsteady")
    return dataclasses.replace(v, wing=dataclasses.replace(v.wing, strips_per_wing=STRIPS))


@pytest.fixture(scope="module")
def trim(vehicle):
    return find_trim(vehicle, 4.7, dt_s=2e-3, lateral=False)


def test_orbit_includes_the_aero_states(trim):
    """The fixed point has 4 body states and 3 x 2N aero states, converged
    (max |P(x) - x| < 1e-9), and as many Floquet multipliers."""
    n = 4 + N_STATES * 2 * STRIPS
    assert trim.converged and trim.residual < 1e-9
    assert trim.state.shape == (n,) and trim.monodromy.shape == (n, n) and len(trim.multipliers) == n
    assert np.all((trim.state[4 + 2 * 2 * STRIPS:] >= 0.0) & (trim.state[4 + 2 * 2 * STRIPS:] <= 1.0))


def test_one_cycle_from_the_orbit_returns_to_it(vehicle, trim):
    """Flying one flap cycle from x* in a fresh Simulation gives x* again,
    aero states included (the orbit is periodic in every state), to 1e-9."""
    from fwuav_mj.sim.config import FlightConfig
    from fwuav_mj.studies.trim import exact_dt
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", freq_hz=4.7, dt_s=exact_dt(4.7, 2e-3), duration_s=1.0)
    cmap = CycleMap(dataclasses.replace(vehicle, unsteady=dataclasses.replace(
        vehicle.unsteady, lifting_line_tolerance=1e-10, lifting_line_max_iterations=60)), cfg, lateral=False)
    with cmap.sim:
        np.testing.assert_allclose(cmap(trim.state), trim.state, rtol=0, atol=1e-9)


def test_modes_are_labelled_by_their_eigenvectors(trim):
    """One phugoid pair (the slowest body mode) and, beyond the body modes,
    aerodynamic lag modes that decay within the cycle (|mu| < 0.5: the lag
    time constants are a few semichord times, far below the period)."""
    labels = [m["label"] for m in trim.modes]
    assert labels.count("phugoid") == 2
    lag = [m["modulus"] for m in trim.modes if m["label"] == "aero lag"]
    assert len(lag) >= N_STATES * 2 * STRIPS - 2 and max(lag) < 0.5
