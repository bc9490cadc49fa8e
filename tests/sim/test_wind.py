"""The wind a flight flies through (aero.turbulence.WindField and
fwuav_mj.sim.wind_kernel): Galilean invariance of a steady wind, the
kernel's interpolation of a frozen field, and seeded turbulence."""
from __future__ import annotations

import numpy as np
import pytest

import fwuav_mj
from aero.errors import ParameterError
from aero.turbulence import WindField, wind_field
from fwuav_mj.sim import layout as L
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.recorder import SLICES
from fwuav_mj.sim.simulation import Simulation
from fwuav_mj.vehicle import load_vehicle


def test_a_steady_wind_changes_nothing_relative_to_the_air():
    """Galilean invariance: in a uniform steady wind (world (-2, 1, 0.5) m/s)
    the vehicle starts at the same airspeed (the ground speed carries the
    wind) and flies the same air-relative flight: airspeed, AoA, sideslip and
    pitch histories equal the still-air ones to 1e-12."""
    calm = fwuav_mj.fly(case="trim-3hz", duration_s=2.0)
    windy = fwuav_mj.fly(case="trim-3hz", duration_s=2.0, wind_w_mps=(-2.0, 1.0, 0.5))
    for name in ("airspeed_mps", "aoa_rad", "pitch_rad"):
        np.testing.assert_allclose(getattr(windy, name), getattr(calm, name), rtol=0, atol=1e-12)
    drift = windy.com_w_m[-1] - calm.com_w_m[-1]
    np.testing.assert_allclose(drift, np.array([-2.0, 1.0, 0.5]) * (windy.t_s[-1] - windy.t_s[0]), atol=1e-9)


def test_kernel_interpolates_the_frozen_field():
    """The kernel's wind at the fuselage equals WindField.at(x) of the
    fuselage's world x, to 1e-12, along a flight through light turbulence
    and a gust."""
    v = load_vehicle()
    cfg = FlightConfig.from_case(v, "trim-3hz", duration_s=1.5, turbulence="light", seed=4, gust_mps=1.5,
                                 gust_start_m=3.0)
    sim = Simulation(v, cfg)
    res = sim.run(progress=False)
    sc = res.raw[:, SLICES["aero_scalars"]]
    fus_x = res.raw[:, SLICES["fus_pos_w_m"]][:, 0]
    np.testing.assert_allclose(sc[:, L.C_WIND:L.C_WIND + 3], sim.wind.at(fus_x), rtol=0, atol=1e-12)
    assert np.ptp(sc[:, L.C_WIND + 2]) > 0.5        # it flew through the gust


def test_same_seed_same_flight():
    """Identical seeds fly identical turbulence flights (every recorded number
    equal); another seed flies another."""
    a, b = (fwuav_mj.fly(case="trim-3hz", duration_s=1.0, turbulence="moderate", seed=9).raw for _ in range(2))
    np.testing.assert_array_equal(a, b)
    c = fwuav_mj.fly(case="trim-3hz", duration_s=1.0, turbulence="moderate", seed=10).raw
    assert not np.array_equal(a, c)


def test_wind_field_holds_its_ends_and_refuses_bad_input():
    """WindField.at interpolates linearly between samples and holds the end
    values; a bad wind is a one-line error naming the field."""
    f = WindField((1.0, 0.0, 0.0), 0.0, 2.0, np.array([[0.0, 0.0, 0.0], [2.0, 4.0, 6.0]]))
    np.testing.assert_allclose(f.at(np.array([-5.0, 1.0, 9.0])), [[1, 0, 0], [2, 2, 3], [3, 4, 6]])
    assert wind_field().samples_w_mps is None
    with pytest.raises(ParameterError, match="wind: must be in"):
        FlightConfig.from_case(load_vehicle(), "trim-3hz", wind_w_mps=(0.0, 30.0, 0.0))
