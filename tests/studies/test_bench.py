"""`fwuav bench`'s measurements are there and consistent (no wall-clock
threshold is asserted: speed targets live in the bench, not in tests)."""
from __future__ import annotations

import pytest

from fwuav_mj.studies.bench import STEP_KINDS, run_bench
from fwuav_mj.vehicle import load_vehicle


def test_bench_reports_every_step_kind_and_their_ratios():
    """One bench run gives the four step times (bare, native aero, and both
    with the servos driven from Python), positive and finite; the ratios
    are their quotients; the native aero step and the driven one both cost
    more than their aero-off counterparts (the kernel does work)."""
    res = run_bench(load_vehicle(), steps=200, repeats=2)
    for key in STEP_KINDS:
        assert 0.0 < res[key] < 1e4, key
    assert res["aero_step_ratio"] == pytest.approx(res["aero_step_us"] / res["bare_step_us"], rel=1e-12)
    assert res["driven_aero_step_ratio"] == pytest.approx(res["aero_on_step_us"] / res["aero_off_step_us"], rel=1e-12)
    assert res["aero_step_us"] > res["bare_step_us"] and res["aero_on_step_us"] > res["aero_off_step_us"]
    assert res["run_status"] == "ok" and res["realtime_factor"] > 0.0
    assert res["flight_overhead_ratio"] == pytest.approx(res["flight_step_us"] / res["bare_step_us"], rel=1e-12)


def test_batch_speedup_reports_identical_results():
    """The batch measurement flies the same flights on 1 and 2 threads; it
    reports their times, their quotient and that the results are identical."""
    from fwuav_mj.sim.config import FlightConfig
    from fwuav_mj.studies.bench import batch_speedup
    vehicle = load_vehicle()
    res = batch_speedup(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.2), threads=2, flights=4)
    assert res["batch_identical"] is True and res["batch_threads"] == 2 and res["batch_flights"] == 4
    assert res["batch_speedup"] == pytest.approx(res["batch_serial_s"] / res["batch_threaded_s"], rel=1e-12)
