"""The shipped calibration and the calibration file writer."""
from __future__ import annotations

import shutil

from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.simulation import Simulation
from fwuav_mj.studies.calibration import FREE, errors_and_met, thesis_targets
from fwuav_mj.vehicle import load_vehicle
from fwuav_mj.vehicle.writer import write_calibrated


def test_calibrated_vehicle_meets_thesis_trim():
    """Thesis section 5.2.3 at 3 Hz: mean V within 3 % of 7.36 m/s, pitch and
    AoA within 1 deg of 5 and 5.42 deg, tail angle within 1 deg of -10.9
    deg, |climb rate| < 0.15 m/s, over the last 5 flap cycles of the 20 s
    `trim-3hz` flight of the shipped (calibrated) vehicle file."""
    vehicle = load_vehicle()
    summary = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz")).run(progress=False).summary.to_dict()
    errors, met = errors_and_met(summary, thesis_targets(vehicle))
    assert summary["status"] == "ok"
    assert all(met.values()), errors


def test_calibrated_values_are_sourced_and_inside_bounds():
    """Every tuned parameter is an estimate turned calibration: source
    'calibrated: fwuav calibrate', its starting estimate kept, both inside
    the docs/parameters.md bounds."""
    vehicle = load_vehicle()
    for name in FREE:
        p = vehicle.params[name]
        assert p.source.startswith("calibrated: fwuav calibrate"), name
        assert p.estimate is not None and p.bounds is not None
        assert p.bounds[0] <= p.value <= p.bounds[1]
        assert p.bounds[0] <= p.estimate <= p.bounds[1]


def test_write_calibrated_round_trip(tmp_path):
    """write_calibrated puts new values into a copy of the vehicle file, keeping
    its layout, bounds and starting estimates, also when written twice (a
    re-calibration); the file loads back with them."""
    src = load_vehicle().path
    dst = tmp_path / "v.toml"
    shutil.copy(src, dst)
    before = load_vehicle(dst)
    new = {"wing.profile_drag_coeff": 0.0123, "twist.compliance": 0.5}
    write_calibrated(dst, {k: 0.011 if "drag" in k else 0.3 for k in new}, before, "fwuav calibrate")
    write_calibrated(dst, new, load_vehicle(dst), "fwuav calibrate")   # a second calibration keeps the estimates
    after = load_vehicle(dst)
    for k, v in new.items():
        assert after.params[k].value == v
        assert after.params[k].bounds == before.params[k].bounds
        assert after.params[k].estimate == before.params[k].estimate
        assert after.params[k].source.startswith("calibrated: fwuav calibrate")
    untouched = [k for k in before.params if k not in new]
    assert all(after.params[k].value == before.params[k].value for k in untouched)
    assert len(dst.read_text().splitlines()) == len(src.read_text().splitlines())
