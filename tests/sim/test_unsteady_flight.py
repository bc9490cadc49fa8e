"""The unsteady model in free flight: its calibration on Cleo 1.1's real
flight (thesis section 5.3: level at about 7 m/s at 4.7 Hz) and the section
loads it allows (docs/calibration.md, docs/model.md)."""
from __future__ import annotations

import pytest

import fwuav_mj
from fwuav_mj.studies.calibration_unsteady import (
    CALIBRATION_FLIGHT,
    CASE,
    CLIMB_TOLERANCE_MPS,
    SPEED_TOLERANCE,
    TARGET_SPEED_MPS,
)
from fwuav_mj.vehicle import load_vehicle

# Dynamic stall lets c_l overshoot the static maximum; pitching-airfoil data
# show 30-60 % (McCroskey 1981, NASA TM-81264). The model must stay within 30 %.
DYNAMIC_OVERSHOOT = 0.30


@pytest.fixture(scope="module")
def flight() -> dict:
    return fwuav_mj.fly(case=CASE, aero_model="unsteady", **CALIBRATION_FLIGHT).summary.to_dict()


def test_real_flight_is_met(flight):
    """freeflight-4.7hz under --aero unsteady, flown and averaged as the
    calibration reads it (40 s, the last 47 cycles: whole periods of its
    phugoid): mean airspeed within 5 % of 7.0 m/s and |mean climb rate|
    < 0.15 m/s."""
    assert flight["status"] == "ok"
    assert abs(flight["mean_airspeed_mps"] / TARGET_SPEED_MPS - 1.0) < SPEED_TOLERANCE
    assert abs(flight["mean_climb_rate_mps"]) < CLIMB_TOLERANCE_MPS


@pytest.mark.parametrize("case", ["tailless", "trim-3hz", "climb-3.5hz", "freeflight-4.7hz"])
def test_sections_stay_within_the_dynamic_stall_overshoot(case):
    """No strip sample of any of the four flights exceeds the static c_l,max
    by more than the stated dynamic-stall overshoot (every aero evaluation
    counts, fwuav_mj.sim.section_kernel)."""
    cl_max = load_vehicle().for_model("unsteady").unsteady.cl_max
    s = fwuav_mj.fly(case=case, aero_model="unsteady").summary.to_dict()
    assert s["max_section_cl"] <= (1.0 + DYNAMIC_OVERSHOOT) * cl_max


def test_thesis_model_exceeds_any_stall():
    """The thesis model, without stall, reaches section c_l > 2 in the same
    4.7 Hz flight: what the unsteady model is for."""
    thesis = fwuav_mj.fly(case="freeflight-4.7hz", duration_s=3.0).summary.to_dict()
    assert thesis["max_section_cl"] > 2.0


def test_calibrated_values_are_inside_and_off_their_bounds():
    """Every value in [unsteady_calibrated] lies inside its physical bounds
    and more than 1 % of the range away from either (no bound binds)."""
    own = load_vehicle().model_params["unsteady"]
    assert own, "the shipped vehicle carries the unsteady model's calibration"
    for name, p in own.items():
        lo, hi = p.bounds
        margin = 0.01 * (hi - lo)
        assert lo + margin < p.value < hi - margin, (name, p.value, p.bounds)
        assert p.source.startswith("calibrated:")
