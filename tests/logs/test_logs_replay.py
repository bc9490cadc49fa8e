"""Replay and compare of logged runs: plots, video, exports, the comparison
table, and the cost of logging. The logs are flown with fwuav_mj.fly and the
plots drawn with fwuav_mj.logs.replay; the video (MUJOCO_GL must be set before
mujoco is imported), the exports and compare go through the command line.

References: docs/logs.md (logs readable by our own replay; 1. "MCAP
log replay (Python and Foxglove)", "comparing" runs)
(replay --plots writes the PNG panels of thesis Figs 5.4, 5.11, 5.12, at
least 8; --video writes an .mp4 rendered headless with MUJOCO_GL=egl;
compare --json gives B - A of the summaries), item 10 (replay --csv, --npz),
and the `fwuav bench --log` target (logging overhead <= 0.15 of the run).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fwuav_mj
from fwuav_mj.logs import load
from fwuav_mj.logs.replay import plot_runs

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "fwuav_mj.cli"]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
# Thesis Figs 5.4, 5.11, 5.12 panels: forces, moments, angular velocity,
# Euler angles, inertial velocity, position, AoA, airspeed.
THESIS_PANELS = 8


def _cli(*args, env=None, timeout=180):
    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True, timeout=timeout, cwd=ROOT,
                          env=env)


@pytest.fixture(scope="module")
def two_logs(tmp_path_factory):
    """A: trim-3hz for 1 s; B: the same at 3.5 Hz. Each with fly's own summary
    (FlightSummary.to_dict(), what --summary-json writes)."""
    d = tmp_path_factory.mktemp("replay")
    runs = dict(a={}, b=dict(freq_hz=3.5))
    summaries = {}
    for k, extra in runs.items():
        res = fwuav_mj.fly(case="trim-3hz", duration_s=1.0, log=d / f"{k}.mcap", **extra)
        assert res.summary.status == "ok", res.summary.message
        assert res.log_error is None, res.log_error
        summaries[k] = res.summary.to_dict()
    return dict(dir=d, a=d / "a.mcap", b=d / "b.mcap", sa=summaries["a"], sb=summaries["b"])


def test_replay_plots(two_logs, tmp_path):
    """plot_runs of a complete log (replay --plots DIR) writes at least the 8
    thesis panels (Figs 5.4, 5.11, 5.12) as PNG files."""
    out = tmp_path / "plots"
    run = load(two_logs["a"])
    assert run.complete
    plot_runs([run], [run.path.stem], out)
    pngs = sorted(out.glob("*.png"))
    assert len(pngs) >= THESIS_PANELS, [p.name for p in pngs]
    for p in pngs:
        assert p.read_bytes()[:8] == PNG_MAGIC, p.name


def _egl_renderer_available() -> tuple[bool, str]:
    code = ("import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"1\"/>"
            "</worldbody></mujoco>'); r = mujoco.Renderer(m, 32, 32); r.update_scene(mujoco.MjData(m)); "
            "r.render(); print('ok')")
    env = dict(os.environ, MUJOCO_GL="egl")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)
    return r.returncode == 0 and "ok" in r.stdout, (r.stderr.strip().splitlines() or ["?"])[-1]


def test_replay_video(two_logs, tmp_path):
    """and the replay docs (mujoco.Renderer, MUJOCO_GL=egl):
    replay --video F.mp4 exits 0 and writes a non-empty MP4 (an 'ftyp' box)
    with at least one frame per 1/30 s of the 1 s flight (default --fps 30).
    Skipped only when mujoco.Renderer cannot be created with EGL."""
    ok, why = _egl_renderer_available()
    if not ok:
        pytest.skip(f"mujoco.Renderer cannot be created with MUJOCO_GL=egl: {why}")
    video = tmp_path / "flight.mp4"
    r = _cli("replay", two_logs["a"], "--video", video, env=dict(os.environ, MUJOCO_GL="egl"))
    assert r.returncode == 0, r.stderr
    data = video.read_bytes()
    assert len(data) > 1000
    assert data[4:8] == b"ftyp"
    import imageio_ffmpeg
    n_frames, _secs = imageio_ffmpeg.count_frames_and_secs(str(video))
    assert n_frames >= 30


def test_replay_csv_and_npz_options(two_logs, tmp_path):
    """(replay --csv DIR --npz F): both exports are written and
    replay exits 0 without a traceback; the npz holds /state's arrays."""
    r = _cli("replay", two_logs["a"], "--csv", tmp_path / "csv", "--npz", tmp_path / "run.npz")
    assert "Traceback" not in r.stderr, r.stderr
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "csv" / "state.csv").is_file()
    run = load(two_logs["a"])
    with np.load(tmp_path / "run.npz") as npz:
        np.testing.assert_array_equal(npz["state/airspeed_mps"], run["/state"]["airspeed_mps"])


def test_compare_json_differences(two_logs, tmp_path):
    """(compare A B --json: B - A): every metric row holds A's
    and B's summary values (as fly reported them in --summary-json) and
    their difference B - A; the speeds and means actually differ between a
    3 Hz and a 3.5 Hz run. --plots writes the overlaid panels."""
    out = tmp_path / "cmp.json"
    r = _cli("compare", two_logs["a"], two_logs["b"], "--json", out, "--plots", tmp_path / "plots")
    assert r.returncode == 0, r.stderr
    cmp = json.loads(out.read_text())
    sa, sb = two_logs["sa"], two_logs["sb"]
    rows = {row["metric"]: row for row in cmp["metrics"]}
    expected = {"mean_airspeed_mps", "mean_pitch_deg", "mean_aoa_deg", "mean_flight_path_deg",
                "altitude_change_m", "duration_s"}
    assert expected <= set(rows)
    for key, row in rows.items():
        assert row["a"] == sa[key], key
        assert row["b"] == sb[key], key
        if isinstance(sa[key], (int, float)) and isinstance(sb[key], (int, float)):
            assert row["difference"] == pytest.approx(sb[key] - sa[key], rel=1e-12, abs=1e-12), key
    assert rows["mean_airspeed_mps"]["difference"] != 0.0
    assert rows["duration_s"]["difference"] == pytest.approx(0.0, abs=1e-9)
    assert len(list((tmp_path / "plots").glob("*.png"))) >= THESIS_PANELS


def test_overhead_fraction_is_the_median_of_pair_ratios():
    """The bench's logging overhead is the median over run pairs of
    logged / plain - 1 (odd and even counts), so one slow pair moves it by
    at most one rank; unequal or empty lists are refused."""
    from fwuav_mj.studies.bench import overhead_fraction

    assert overhead_fraction([1.0, 2.0, 4.0], [1.1, 2.0, 8.0]) == pytest.approx(0.1, rel=1e-15)
    assert overhead_fraction([1.0, 1.0], [1.1, 1.3]) == pytest.approx(0.2, rel=1e-12)
    assert overhead_fraction([2.0], [2.5]) == pytest.approx(0.25, rel=1e-15)
    # a drift that slows both runs of every pair alike does not bias it
    drift = [1.0, 1.5, 2.0, 3.0, 5.0]
    assert overhead_fraction(drift, [1.05 * t for t in drift]) == pytest.approx(0.05, rel=1e-12)
    for plain, logged in (([1.0, 2.0], [1.0]), ([], [])):
        with pytest.raises(ValueError):
            overhead_fraction(plain, logged)
