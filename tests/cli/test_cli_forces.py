"""``fwuav forces``, docs/calibration.md (held-fixed wing forces, thesis
section 3.4: 2.8 Hz, 7 m/s, 4 deg by default): its outputs and one-line errors
through the real command line (subprocess), the physics of its CSV and means
through the library calls it makes (aero.held_fixed, fwuav_mj.studies.reports)."""
from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import edit_field, thesis_phi_ddot

from aero.held_fixed import held_fixed_forces
from fwuav_mj.studies.reports import write_forces_csv
from fwuav_mj.vehicle.aero_model import wing_pair

PNGS = ("fig3_11_aero_forces.png", "fig3_12_inertia_total_forces.png", "fig3_13_power_torque.png",
        "fig3_14_spanwise_forces.png", "fig3_18_periodic_forces.png")


def fwuav(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "fwuav_mj.cli", "forces", *map(str, args)],
                          capture_output=True, text=True, timeout=300, cwd=cwd)


@pytest.fixture(scope="module")
def held_fixed_default(vehicle, tmp_path_factory):
    """What ``fwuav forces --cycles 2 --no-plots`` computes: the vehicle's
    'forces' case held fixed for 2 cycles of 200 samples, forces.csv in a
    directory, and the per-cycle means (its --json 'cycles')."""
    out = tmp_path_factory.mktemp("forces")
    case = vehicle.cases["forces"]
    wing = wing_pair(vehicle, case.freq_hz)
    res = held_fixed_forces(wing, case.speed_mps, np.radians(case.aoa_deg), 2, 200)
    write_forces_csv(res, out / "forces.csv")
    return dict(out=out, cycles=res.cycle_means())


def test_forces_runs_and_writes_outputs(tmp_path):
    """Default run (thesis validation case, section 3.4.1: f = 2.8 Hz, V = 7 m/s,
    alpha = 4 deg, 50 strips) with --cycles 2: exit 0, nothing on stderr; JSON with
    the case and a `cycles` list of 2 entries with finite mean_lift_N,
    mean_thrust_N, mean_power_W; forces.csv with 2 x 200 rows; the 5 PNGs of
    Figs 3.11-3.18 (PNG signature). The weight printed is (0.270 + 2 * 0.033) kg
    * 9.81 = 3.296 N (thesis section 1.1 masses)."""
    out = tmp_path / "forces"
    r = fwuav("--out", out, "--json", out / "means.json", "--cycles", 2)
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    data = json.loads((out / "means.json").read_text())
    assert (data["freq_hz"], data["speed_mps"], data["aoa_deg"], data["strips_per_wing"]) == (2.8, 7.0, 4.0, 50)
    assert isinstance(data["cycles"], list) and len(data["cycles"]) == 2
    for c in data["cycles"]:
        for key in ("mean_lift_N", "mean_thrust_N", "mean_power_W"):
            assert isinstance(c[key], float) and math.isfinite(c[key]), key
    # the linear thesis section: the largest c_l is a0 (2 pi) times the largest effective angle
    assert data["max_section_cl"] == pytest.approx(2 * math.pi * math.radians(data["max_effective_aoa_deg"]),
                                                   rel=1e-9)
    with (out / "forces.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * 200
    for name in PNGS:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert "weight 3.296 N" in r.stdout


def test_csv_and_json_agree_with_physics(held_fixed_default):
    """The CSV rows: t/T = t f at f = 2.8 Hz; the inertia column is eq 3.18 for
    both wings, -2 * 0.033 kg * 0.212 m * phi_ddot(t) (phi_ddot by hand from eq 3.1);
    power = 2 torque phi_dot; each cycle's JSON means equal the CSV means of
    lift, thrust and power (CSV has 10 significant digits: 1e-8 of the peak);
    held fixed, cycle 2 repeats cycle 1 (Fig 3.18) to 1e-9 of the peak."""
    out = held_fixed_default["out"]
    with (out / "forces.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    col = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    t = col["t_s"]
    np.testing.assert_allclose(col["t_over_T"], t * 2.8, rtol=1e-9, atol=1e-12)
    ref = -2 * 0.033 * 0.212 * thesis_phi_ddot(t, 2.8)
    np.testing.assert_allclose(col["fz_inertia_N"], ref, rtol=0, atol=1e-8 * np.abs(ref).max())
    np.testing.assert_allclose(col["power_W"], 2 * col["torque_per_wing_Nm"] * col["phi_w_dot_radps"],
                               rtol=0, atol=1e-8 * np.abs(col["power_W"]).max())
    data = dict(cycles=held_fixed_default["cycles"])
    for c in data["cycles"]:
        sl = slice(200 * c["cycle"], 200 * (c["cycle"] + 1))
        for key, csv_key in (("mean_lift_N", "lift_N"), ("mean_thrust_N", "thrust_N"), ("mean_power_W", "power_W")):
            scale = np.abs(col[csv_key]).max()
            assert c[key] == pytest.approx(col[csv_key][sl].mean(), abs=1e-8 * scale), key
    for key in ("mean_lift_N", "mean_thrust_N", "mean_power_W"):
        a, b = data["cycles"][0][key], data["cycles"][1][key]
        assert a == pytest.approx(b, abs=1e-9 * max(abs(a), 1e-3))


def _assert_one_line_error(r):
    assert r.returncode != 0
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip("\n").split("\n")
    assert len(lines) == 1 and lines[0].strip(), r.stderr


@pytest.mark.parametrize("args", [["--freq", "0"], ["--freq", "-1"], ["--freq", "nan"],
                                  ["--speed", "0"], ["--speed", "-3"], ["--speed", "nan"],
                                  ["--strips", "3"], ["--freq", "inf"], ["--cycles", "0"],
                                  ["--aoa", "45"]],
                         ids=lambda a: " ".join(a))
def test_bad_numbers_are_one_line_errors(tmp_path, args):
    """Physically impossible inputs (f <= 0 or NaN, V <= 0 or NaN, fewer than 4
    strips: the lifting line needs >= 4, zero cycles, |alpha| beyond 30 deg):
    non-zero exit, exactly one line on stderr naming the option, no traceback."""
    r = fwuav("--out", tmp_path, "--no-plots", *args)
    _assert_one_line_error(r)
    assert args[0].lstrip("-") in r.stderr


def test_vehicle_with_unknown_key(tmp_path, vehicle_text):
    """--vehicle with an unknown key: one-line error naming the key."""
    bad = vehicle_text.replace("[wing]\n", '[wing]\nwing_loading = { value = 1.0, unit = "1", source = "estimate: x" }\n', 1)
    assert bad != vehicle_text
    (tmp_path / "v.toml").write_text(bad)
    r = fwuav("--vehicle", tmp_path / "v.toml", "--out", tmp_path / "o", "--no-plots")
    _assert_one_line_error(r)
    assert "wing.wing_loading" in r.stderr


def test_vehicle_missing_file(tmp_path):
    """--vehicle naming a missing file: one-line error naming the file."""
    r = fwuav("--vehicle", tmp_path / "missing.toml", "--out", tmp_path / "o", "--no-plots")
    _assert_one_line_error(r)
    assert "missing.toml" in r.stderr


def test_twist_csv_with_wrong_columns(tmp_path, vehicle_text):
    """A vehicle copy with twist.source = "table" whose table_csv has the wrong
    columns: one-line error naming the CSV."""
    (tmp_path / "bad.csv").write_text("stroke,phi,y,theta\ndown,0,0,0\n")
    text = edit_field(vehicle_text, "twist", "source", "value", '"table"')
    text = edit_field(text, "twist", "table_csv", "value", '"bad.csv"')
    (tmp_path / "v.toml").write_text(text)
    r = fwuav("--vehicle", tmp_path / "v.toml", "--out", tmp_path / "o", "--no-plots")
    _assert_one_line_error(r)
    assert "bad.csv" in r.stderr


def test_vehicle_without_forces_case(tmp_path, vehicle_text):
    """A valid vehicle file without a [cases.forces] entry (cases are optional in
    the schema) and no --freq/--speed/--aoa: the command must not crash with a
    traceback; either it runs (exit 0) or it says in one line what is missing."""
    text = vehicle_text[:vehicle_text.index("[cases.forces]")]
    (tmp_path / "v.toml").write_text(text)
    r = fwuav("--vehicle", tmp_path / "v.toml", "--out", tmp_path / "o", "--no-plots")
    assert "Traceback" not in r.stderr, r.stderr
    if r.returncode != 0:
        _assert_one_line_error(r)


def test_unsteady_default_reaches_its_periodic_cycle(tmp_path):
    """With --aero unsteady and no --cycles the command evaluates 4 cycles
    (its lag and stall states start at rest): the --json cycle means of the
    last two agree to 1e-3 of the lift, while the first, from rest, does
    not (the transient the default leaves behind)."""
    out = tmp_path / "f.json"
    r = fwuav("--aero", "unsteady", "--no-plots", "--out", tmp_path / "o", "--json", out)
    assert r.returncode == 0, r.stderr
    cycles = json.loads(out.read_text())["cycles"]
    assert len(cycles) == 4
    lift = [c["mean_lift_N"] for c in cycles]
    assert abs(lift[3] - lift[2]) < 1e-3 * abs(lift[3])
    assert abs(lift[0] - lift[3]) > 1e-2 * abs(lift[3])
