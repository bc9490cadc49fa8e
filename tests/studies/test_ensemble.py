"""Ensembles of flights with drawn parameters (fwuav_mj.studies.ensemble)."""
from __future__ import annotations

import numpy as np
import pytest

import fwuav_mj
from fwuav_mj.studies.ensemble import OUTPUTS, draw, ensemble_flight, estimate_names, physical, run_ensemble
from fwuav_mj.vehicle import load_vehicle

VEHICLE = load_vehicle()


def test_draws_are_inside_the_bounds_physical_and_seeded():
    """Every drawn value lies inside its parameter's bounds, every draw is
    a physical vehicle (the fuselage's inertia share included), the same
    seed gives the same draws and another seed others; the estimates of the
    thesis model exclude the unsteady section and every calibrated value."""
    names = estimate_names(VEHICLE)
    assert names and not any(n.startswith("unsteady.") for n in names)
    assert all(VEHICLE.params[n].source.startswith("estimate:") for n in names)
    values, tries = draw(VEHICLE, names, 12, seed=3)
    assert tries >= 12
    lo = np.array([VEHICLE.params[n].bounds[0] for n in names])
    hi = np.array([VEHICLE.params[n].bounds[1] for n in names])
    assert np.all(values >= lo) and np.all(values <= hi)
    assert all(physical(VEHICLE, dict(zip(names, map(float, v)))) for v in values)
    np.testing.assert_array_equal(draw(VEHICLE, names, 12, seed=3)[0], values)
    assert not np.array_equal(draw(VEHICLE, names, 12, seed=4)[0], values)


def test_member_with_the_nominal_values_is_the_nominal_flight():
    """A member whose drawn values are the file's own flies bit for bit the
    nominal flight (fwuav_mj.fly of the case)."""
    name = "tail.area_m2"
    member = ensemble_flight(None, "trim-3hz", "thesis", {name: VEHICLE.params[name].value}, 2.0)
    nominal = fwuav_mj.fly(case="trim-3hz", duration_s=2.0).summary.to_dict()
    assert member["status"] == "ok"
    assert all(member[k] == nominal[k] for k in OUTPUTS)


def test_tail_arm_sets_the_trim_and_the_bands_hold_the_nominal():
    """Varying only the tail arm (0.2-0.4 m): a longer arm trims at a higher
    angle of attack and a lower airspeed (more tail volume; the rank
    correlation of the arm with the AoA is +1 and with the airspeed -1 over
    5 members of 3 s flights); the percentiles are ordered and the
    nominal arm's AoA lies inside the members' 5-95 % band (the nominal arm
    is inside the drawn ones' range)."""
    res = run_ensemble(VEHICLE, "trim-3hz", 5, ["tail.arm_m"], seed=2, duration_s=3.0)
    assert res.flown.all()
    rho = res.rank_correlation
    assert rho["mean_aoa_deg"]["tail.arm_m"] == pytest.approx(1.0)
    assert rho["mean_airspeed_mps"]["tail.arm_m"] == pytest.approx(-1.0)
    for k in OUTPUTS:
        p5, p50, p95 = res.percentiles[k]
        assert p5 <= p50 <= p95
    arm = VEHICLE.params["tail.arm_m"].value
    assert res.values.min() < arm < res.values.max()          # seed 2 draws 0.218 ... 0.363 m about 0.30 m
    p5, _, p95 = res.percentiles["mean_aoa_deg"]
    assert p5 <= res.nominal["mean_aoa_deg"] <= p95


def test_threads_do_not_change_the_members():
    """Members flown on 2 threads are the members flown serially, in order,
    to the last digit (each flight's arithmetic is its own)."""
    serial = run_ensemble(VEHICLE, "trim-3hz", 3, ["tail.arm_m"], seed=4, duration_s=1.0)
    threaded = run_ensemble(VEHICLE, "trim-3hz", 3, ["tail.arm_m"], seed=4, duration_s=1.0, threads=2)
    assert threaded.rows == serial.rows and threaded.nominal == serial.nominal


def test_local_dask_gives_the_serial_members():
    """On a local Dask cluster (2 processes, each task a chunk of members on
    2 threads) the members are the serial ones, in order."""
    pytest.importorskip("dask.distributed")
    serial = run_ensemble(VEHICLE, "trim-3hz", 3, ["tail.arm_m"], seed=4, duration_s=1.0)
    on_dask = run_ensemble(VEHICLE, "trim-3hz", 3, ["tail.arm_m"], seed=4, duration_s=1.0, workers=2, threads=2,
                           local_dask=True)
    assert on_dask.rows == serial.rows and on_dask.nominal == serial.nominal
