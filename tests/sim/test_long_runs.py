"""Long runs record in bounded segments and give the same flight."""
from __future__ import annotations

import numpy as np
import pytest

import fwuav_mj
from fwuav_mj.logs import load
from fwuav_mj.sim import recorder
from fwuav_mj.sim.memory import run_bytes

DURATION_S = 3.0     # 3001 rows at dt 1 ms


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    """The reference: one buffer for the whole 3 s run, logged."""
    path = tmp_path_factory.mktemp("whole") / "whole.mcap"
    return fwuav_mj.fly(duration_s=DURATION_S, log=path), path


@pytest.fixture()
def small_segments(monkeypatch):
    """Segments of 1000 rows (not a multiple of the logs' 2-, 10- and
    17-step sampling periods) and a history of at most 500 rows."""
    monkeypatch.setattr(recorder, "SEGMENT_ROWS", 1000)
    monkeypatch.setattr(recorder, "HISTORY_ROWS", 500)


def _summary(res):
    d = res.summary.to_dict()
    return {k: v for k, v in d.items() if k not in ("wall_time_s", "realtime_factor")}


def test_segmented_run_flies_the_same_flight(whole, small_segments):
    """Recorded in 1000-row segments, the 3 s flight has the same summary to
    the last bit: its result keeps in full the rows that cover the summary's
    window (the last 1668 rows of the earlier segments, steps 1332-2999, and
    the current segment, step 3000) and every k-th row before them
    (k = ceil(3001 / 500) = 7), each row equal to the unsegmented run's at
    the same step."""
    ref, _ = whole
    res = fwuav_mj.fly(duration_s=DURATION_S)
    assert _summary(res) == _summary(ref)
    steps = np.rint(res.t_s / 1e-3).astype(int)
    np.testing.assert_array_equal(steps[steps >= 1332], np.arange(1332, 3001))
    np.testing.assert_array_equal(steps[steps < 1332], np.arange(0, 1332, 7))
    np.testing.assert_array_equal(res.raw, ref.raw[steps])


def test_segmented_log_has_every_message_of_the_whole_one(whole, small_segments, tmp_path):
    """Logged in 1000-row segments (the writer syncs before a segment's rows
    are reused), the log holds exactly the unsegmented log's samples: the same
    times and values on /state, /wings, /tail, /wings/strips and /tf."""
    _, ref_path = whole
    res = fwuav_mj.fly(duration_s=DURATION_S, log=tmp_path / "seg.mcap")
    assert res.log_error is None
    a, b = load(ref_path), load(tmp_path / "seg.mcap")
    assert b.complete and b.status == "ok"
    for topic in ("/state", "/wings", "/tail", "/wings/strips"):
        np.testing.assert_array_equal(a[topic].t_s, b[topic].t_s)
        for name, values in a[topic].fields.items():
            np.testing.assert_array_equal(values, b[topic][name], err_msg=f"{topic} {name}")
    np.testing.assert_array_equal(a["/tf"].t_s, b["/tf"].t_s)
    assert [m.SerializeToString() for m in a["/tf"]["messages"]] == \
        [m.SerializeToString() for m in b["/tf"]["messages"]]


def test_memory_estimate_stops_growing_with_the_run():
    """The estimate of a long run is that of its segment and history, so a
    1 h run at dt 1 ms needs what a 98 s one does, and well under 1 GiB."""
    n_1h = 3_600_001
    assert run_bytes(n_1h) == run_bytes(2 * recorder.SEGMENT_ROWS + recorder.HISTORY_ROWS)
    assert run_bytes(n_1h) < 1024 ** 3
    assert run_bytes(20_001) < run_bytes(n_1h)


@pytest.mark.parametrize("n_rows,segment,tail,history", [(3001, 1000, 1668, 500), (10_000, 300, 1000, 700),
                                                         (10_000, 2500, 400, 900), (5000, 1000, 1000, 5000)])
def test_history_keeps_the_window_and_every_kth_row_before(n_rows, segment, tail, history, monkeypatch):
    """Rows numbered by their run index, recorded in segments: the kept rows
    are the last `tail` rows before the current segment in full and, before
    them, exactly the rows whose index is a multiple of k = ceil(n / history),
    whether the window is shorter or longer than a segment (the ring wraps)."""
    monkeypatch.setattr(recorder, "HISTORY_ROWS", history)
    hist = recorder.History(n_rows, tail)
    rec = recorder.Recorder(segment)
    for i in range(n_rows):
        if rec.full:
            hist.take(rec)
            rec.next_segment()
        rec.data[rec.count, 0] = i
        rec.count += 1
    kept = np.concatenate([hist.rows()[:, 0], rec.data[:rec.count, 0]]).astype(int)
    spilled = rec.first_row
    k = -(-n_rows // history)
    window_start = max(0, spilled - tail)
    expected = np.concatenate([np.arange(0, window_start, k), np.arange(window_start, n_rows)])
    np.testing.assert_array_equal(kept, expected)
