"""The shared memory a logged run records into (fwuav_mj.run_buffers).

What must hold: another process that attaches a buffer's spec sees exactly
what this one wrote (the writer encodes from it); an arena is reused by the
next run only after release, and a run logged into a reused arena carries its
own rows and no stale ones; the temporary-file fallback leaves no file.
"""
from __future__ import annotations

import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

from fwuav_mj import run_buffers
from fwuav_mj.logger import FlightLogger
from fwuav_mj.logs import load
from fwuav_mj.run_buffers import RunBuffers
from fwuav_mj.simulation import FlightConfig, Simulation

_CHILD = """
import pickle, sys
import numpy as np
from fwuav_mj.run_buffers import RunBuffers
spec = pickle.loads(sys.stdin.buffer.read())
b = RunBuffers.attach(spec)
sys.stdout.write(repr((float(b.rows.sum()), float(b.strip_t_s.sum()), float(b.strips[:, 2].sum()),
                       b.rows.shape, b.strips.shape)))
"""


def _read_in_child(spec) -> tuple:
    out = subprocess.run([sys.executable, "-c", _CHILD], input=pickle.dumps(spec), capture_output=True,
                         timeout=60, check=True)
    return eval(out.stdout.decode())


def _fill(b: RunBuffers, seed: int) -> None:
    rng = np.random.default_rng(seed)
    b.rows[:] = rng.random(b.rows.shape)
    b.strip_t_s[:] = rng.random(b.strip_t_s.shape)
    b.strips[:] = rng.random(b.strips.shape)


def test_another_process_sees_what_was_written():
    b = RunBuffers.create(301, 77, 31, 100)
    _fill(b, 1)
    try:
        got = _read_in_child(b.spec)
    finally:
        b.release()
    assert got[0] == float(b.rows.sum())
    assert got[1] == float(b.strip_t_s.sum())
    assert got[2] == float(b.strips[:, 2].sum())
    assert got[3] == (301, 77) and got[4] == (31, 4, 100)


def test_arena_is_reused_only_after_release():
    a = RunBuffers.create(1001, 77, 101, 100)
    b = RunBuffers.create(1001, 77, 101, 100)     # a is still in use: a new arena
    assert a.spec[0] != b.spec[0]
    a.release()
    b.release()
    c = RunBuffers.create(501, 77, 51, 100)       # smaller: fits in the kept arena
    try:
        assert c.spec[0] in (a.spec[0], b.spec[0])
        _fill(c, 2)
        assert _read_in_child(c.spec)[0] == float(c.rows.sum())
    finally:
        c.release()


def test_temporary_file_fallback_leaves_no_file(monkeypatch):
    monkeypatch.delattr(os, "memfd_create")
    monkeypatch.setattr(run_buffers, "_idle", None)
    b = RunBuffers.create(11, 77, 2, 100)
    path = b.spec[1]
    assert os.path.exists(path)
    _fill(b, 3)
    assert _read_in_child(b.spec)[0] == float(b.rows.sum())
    assert not os.path.exists(path), "the writer unlinks the file once it has mapped it"
    b.release()
    monkeypatch.setattr(run_buffers, "_idle", None)


def test_short_run_after_long_one_logs_only_its_own_rows(vehicle, tmp_path):
    """The second run records into the first one's (reused) arena: its log
    must hold exactly its own samples, equal to its in-memory result."""
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=1.0))
    lg = FlightLogger(sim, tmp_path / "long.mcap")
    lg.finish(sim.run(progress=False, on_step=lg.on_step))
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.4, speed_mps=6.0))
    lg = FlightLogger(sim, tmp_path / "short.mcap")
    res = sim.run(progress=False, on_step=lg.on_step)
    lg.finish(res)
    run = load(tmp_path / "short.mcap")
    state = run.topics["/state"]
    every = lg.every
    assert len(state) == res.t_s[::every].size == 201
    np.testing.assert_allclose(state.t_s, res.t_s[::every], rtol=0, atol=1e-9)   # log times are integer ns
    np.testing.assert_array_equal(state["airspeed_mps"], res.airspeed_mps[::every])
    strips = run.topics["/wings/strips"]
    assert strips.t_s[-1] <= 0.4 + 1e-12
    assert len(strips.t_s) == int(round(0.4 / 1e-3)) // lg.strip_every + 1


def test_a_logger_logs_one_run(vehicle, tmp_path):
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.05))
    lg = FlightLogger(sim, tmp_path / "one.mcap")
    lg.finish(sim.run(progress=False, on_step=lg.on_step))
    with pytest.raises(RuntimeError, match="one run"):
        sim.run(progress=False, on_step=lg.on_step)
