"""Periodic trim, Floquet multipliers, altitude hold and sweeps."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

import fwuav_mj
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.simulation import Simulation
from fwuav_mj.studies.autopilot_design import design_autopilot
from fwuav_mj.studies.sweep import run_sweep, sweep_points, trim_map, write_csv
from fwuav_mj.studies.trim import find_trim
from fwuav_mj.vehicle import load_vehicle


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle()


@pytest.fixture(scope="module")
def trim3(vehicle):
    return find_trim(vehicle, 3.0)


def test_trim_residual_below_1e6(trim3):
    """The trim is a fixed point of the one-cycle map: max |P(x) - x| < 1e-6,
    Newton from the thesis' initial conditions (V0 6 m/s, 4 deg)."""
    assert trim3.converged
    assert trim3.residual < 1e-6


def test_trim_matches_long_flight_last_cycle(vehicle, trim3):
    """The periodic trim at 3 Hz is what a long free flight settles to: the
    trim's cycle means equal the last flap cycle's means of a 60 s
    `trim-3hz` flight within 1 % (airspeed, relative; pitch and AoA, 1 % of
    their value). The phugoid decays with the trim's own time constant
    (~9 s), so after 60 s the thesis start's ~1 m/s error is ~1e-3 m/s."""
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=60.0, window_cycles=1)
    s = Simulation(vehicle, cfg).run(progress=False).summary.to_dict()
    m = trim3.means
    assert s["status"] == "ok"
    assert m["mean_airspeed_mps"] == pytest.approx(s["mean_airspeed_mps"], rel=0.01)
    assert m["mean_pitch_deg"] == pytest.approx(s["mean_pitch_deg"], rel=0.01)
    assert m["mean_aoa_deg"] == pytest.approx(s["mean_aoa_deg"], rel=0.01)
    assert m["mean_tail_angle_deg"] == pytest.approx(s["mean_tail_angle_deg"], rel=0.01)


def test_multipliers_invariant_to_fd_step(vehicle, trim3):
    """Floquet multipliers from the finite-difference monodromy matrix do not
    depend on the difference step: steps 3x larger give the same
    multipliers within 1e-3."""
    other = find_trim(vehicle, 3.0, fd_scale=3.0)
    a = np.sort_complex(trim3.multipliers)
    b = np.sort_complex(other.multipliers)
    assert np.max(np.abs(a - b)) < 1e-3


def test_multipliers_predict_the_phugoid(vehicle, trim3):
    """The slow Floquet pair is the phugoid: a free flight from the trim
    state plus a 0.2 m/s speed perturbation decays, cycle to cycle, like the
    leading multipliers' modulus: after N = 30 cycles the airspeed deviation
    at phase 0 is about |mu|^N of its size (within a factor 2: the fast pair
    has died out, the phugoid's phase changes the ratio at most by that)."""
    from fwuav_mj.studies.trim import CycleMap, exact_dt
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=1.0, dt_s=exact_dt(3.0, 1e-3))
    cmap = CycleMap(vehicle, cfg)
    x = trim3.state.copy()
    x[0] += 0.2
    mu = max(m["modulus"] for m in trim3.modes if m["label"] == "phugoid")
    devs = []
    with cmap.sim:
        for _ in range(31):
            devs.append(np.linalg.norm((x - trim3.state)[:4] / np.array([1.0, 0.1, 1.0, 0.1])))
            x = cmap(x)
    assert 0.5 < devs[30] / (devs[0] * mu ** 30) < 2.0


def test_trim_json_and_modes(tmp_path):
    """`fwuav trim --freq 3 --json` has the keys of docs/validation.md; multipliers are
    [re, im] pairs, modes carry the longitudinal and lateral labels."""
    out = tmp_path / "t.json"
    r = subprocess.run([sys.executable, "-m", "fwuav_mj.cli", "trim", "--freq", "3", "--json", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(out.read_text())
    for key in ("residual", "mean_airspeed_mps", "mean_pitch_deg", "mean_aoa_deg", "mean_climb_rate_mps",
                "mean_tail_angle_deg", "mean_power_W", "floquet_multipliers", "stable", "modes"):
        assert key in d
    assert all(len(m) == 2 for m in d["floquet_multipliers"])
    labels = {m["label"] for m in d["modes"]}
    assert {"phugoid", "short period", "Dutch roll", "spiral", "roll subsidence"} <= labels
    assert labels <= {"phugoid", "short period", "Dutch roll", "spiral", "roll subsidence", "lateral",
                      "heading (neutral)", "altitude (neutral)"}
    assert d["stable"] == all(math.hypot(*m) < 1 for m in d["floquet_multipliers"])


def test_altitude_hold_keeps_climb_case_level():
    """the altitude hold (the autopilot, fwuav_mj.sim.autopilot) keeps
    `climb-3.5hz` within 1 m of its start altitude after 10 s; without it
    the case climbs out of that band."""
    vehicle = load_vehicle()
    free = Simulation(vehicle, FlightConfig.from_case(vehicle, "climb-3.5hz", duration_s=10.0)).run(progress=False)
    cfg = FlightConfig.from_case(vehicle, "climb-3.5hz", duration_s=10.0, hold_altitude_m=100.0)
    res = Simulation(vehicle, cfg, autopilot=design_autopilot(vehicle, cfg)).run(progress=False)
    assert free.altitude_m[-1] - free.altitude_m[0] > 1.0           # the case leaves the band
    assert res.status == "ok"
    assert abs(res.altitude_m[-1] - res.altitude_m[0]) < 1.0


def test_altitude_hold_logs_tail_and_terms(tmp_path):
    """The tail's motion and the controller's terms are logged (/tail
    command and joint angle, /control) on a 3 s `climb-3.5hz` flight holding
    its start altitude (fwuav fly --hold-altitude): the tail follows its
    command (the servo error stays below 0.5 deg) and the logged altitude
    error is the reference minus the low-passed altitude (within the filter's
    lag)."""
    from fwuav_mj.logs import load
    log = tmp_path / "h.mcap"
    res = fwuav_mj.fly(case="climb-3.5hz", duration_s=3.0, hold_altitude_m=100.0, log=log)
    assert res.summary.status == "ok", res.summary.message
    assert res.log_error is None, res.log_error
    run = load(log)
    ctl, tail, state = run["/control"], run["/tail"], run["/state"]
    assert np.allclose(ctl["altitude_ref_m"], 100.0)
    assert np.max(np.abs(tail["joint_angle_deg"][10:] - tail["command_deg"][9:-1])) < 0.5
    assert np.max(np.abs(ctl["altitude_error_m"] - (100.0 - state["altitude_m"]))) < 0.2
    assert np.ptp(ctl["tail_cmd_deg"]) > 0.1                          # the tail moves


@pytest.fixture(scope="module")
def serial_sweep():
    return run_sweep(sweep_points([3.0, 3.5, 4.0, 4.5]), workers=1)


def test_sweep_process_pool_equals_serial(serial_sweep):
    """A 4-point sweep on 2 worker processes equals the serial sweep exactly
    (every point is deterministic)."""
    pool = run_sweep(sweep_points([3.0, 3.5, 4.0, 4.5]), workers=2)
    assert pool == serial_sweep
    assert all(r["converged"] for r in pool)


def test_sweep_local_dask_equals_serial(serial_sweep):
    """The same sweep on a local Dask cluster equals the serial one exactly."""
    pytest.importorskip("dask.distributed")
    rows = run_sweep(sweep_points([3.0, 3.5, 4.0, 4.5]), workers=2, local_dask=True)
    assert rows == serial_sweep


def test_sweep_trends(serial_sweep):
    """Thesis section 5.2.3: flapping faster pitches the trim up and climbs
    (pitch and climb rate rise with frequency); flapping power rises too."""
    rows = serial_sweep
    for key in ("mean_pitch_deg", "mean_climb_rate_mps", "mean_power_W"):
        values = [r[key] for r in rows]
        assert all(b > a for a, b in zip(values, values[1:])), (key, values)


def test_sweep_writes_csv_and_map(serial_sweep, tmp_path):
    """A sweep's table (what `fwuav sweep --freqs 3 4 --csv` writes, here the
    3 and 4 Hz points of the serial sweep): write_csv writes a CSV row per
    point with the sweep columns, trim_map a trim-map PNG beside it."""
    import csv
    out = tmp_path / "s.csv"
    points = [r for r in serial_sweep if r["freq_hz"] in (3.0, 4.0)]
    assert all(r["converged"] for r in points)
    write_csv(points, out)
    trim_map(points, out.with_suffix(".png"))
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 2
    for col in ("freq_hz", "mean_airspeed_mps", "mean_pitch_deg", "mean_climb_rate_mps", "mean_power_W", "stable"):
        assert col in rows[0]
    assert out.with_suffix(".png").stat().st_size > 1000


@pytest.mark.parametrize("args", [["trim"], ["trim", "--freq", "0"], ["sweep", "--freqs", "-1"],
                                  ["fly", "--hold-altitude", "-5"], ["fly", "--no-tail", "--hold-altitude"]])
def test_bad_input_is_one_line(args):
    """Bad values are one-line errors with a non-zero exit."""
    r = subprocess.run([sys.executable, "-m", "fwuav_mj.cli", *args, "--help"] if False else
                       [sys.executable, "-m", "fwuav_mj.cli", *args] + (["--no-log", "--duration", "0.1"]
                                                                        if args[0] == "fly" else []),
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_threaded_jacobian_is_the_serial_one(vehicle):
    """The Jacobian's columns flown on 2 threads (each with its own copy of
    the cycle map) give the serial trim bit for bit: P(x) depends on x alone."""
    serial = find_trim(vehicle, 3.0, lateral=False, max_iter=3)
    threaded = find_trim(vehicle, 3.0, lateral=False, max_iter=3, threads=2)
    np.testing.assert_array_equal(threaded.monodromy, serial.monodromy)
    np.testing.assert_array_equal(threaded.state, serial.state)
