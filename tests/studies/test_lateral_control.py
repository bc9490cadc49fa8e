"""The rudder and the lateral design on the Floquet map
(fwuav_mj.studies.lateral_control)."""
from __future__ import annotations

import numpy as np
import pytest

from fwuav_mj.studies.lateral_control import rudder_design
from fwuav_mj.vehicle import load_vehicle


@pytest.fixture(scope="module")
def design():
    return rudder_design(load_vehicle(), 3.0)


def test_rudder_yaws_the_nose_right(design):
    """A positive rudder pushes the tail left: over a cycle it yaws the nose
    right (r > 0) and turns the heading right (psi grows)."""
    assert design.b[2] > 0.0 and design.b[4] > 0.0


def test_lateral_model_is_the_floquet_lateral_block(design):
    """The identified lateral model has the trim's lateral multipliers (the
    spiral 1.153 and the Dutch roll pair 0.358, docs/validation.md, to 1e-3)
    and the neutral heading (1)."""
    mods = np.sort(np.abs(design.open_loop))[::-1]
    assert mods[0] == pytest.approx(1.1534, abs=1e-3)
    assert mods[1] == pytest.approx(1.0, abs=1e-9)
    assert mods[2] == pytest.approx(0.3575, abs=1e-3) and mods[3] == pytest.approx(0.3575, abs=1e-3)


def test_rudder_can_hold_the_spiral(design):
    """The spiral and the heading are controllable by the rudder: the LQR
    on the lateral model puts every closed-loop multiplier inside the unit
    circle (open loop the spiral is outside)."""
    assert np.max(np.abs(design.open_loop)) > 1.0
    assert np.max(np.abs(design.closed_loop)) < 1.0
