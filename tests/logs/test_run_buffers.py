"""The shared memory a logged run records into (fwuav_mj.logs.buffers), and
how the log ends when the writer process fails.

What must hold: another process mapping a buffer from its descriptor sees
exactly what this one wrote (the writer encodes from it); an arena is reused
by the next run only after the writer has finished with it, and a run logged
into a reused arena carries its own rows and no stale ones; no file is ever
left behind; the writer gets the memory even when this process dies before
the writer has mapped it; a writer that dies mid-run leaves the run going
and ends with a one-line LogWriteError naming the file.
"""
from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from fwuav_mj.logs import buffers as run_buffers
from fwuav_mj.logs import load
from fwuav_mj.logs import sink as log_sink
from fwuav_mj.logs.buffers import RunBuffers
from fwuav_mj.logs.sink import LogWriteError
from fwuav_mj.logs.writer import FlightLogger
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.simulation import Simulation

ROOT = Path(__file__).resolve().parents[2]

_CHILD = """
import os, pickle, sys
from fwuav_mj.logs.buffers import RunBuffers
spec, fd = pickle.loads(sys.stdin.buffer.read())
b = RunBuffers.attach(spec, fd)
sys.stdout.write(repr((float(b.rows.sum()), float(b.strip_t_s.sum()), float(b.strips[:, 2].sum()),
                       b.rows.shape, b.strips.shape)))
"""


def _read_in_child(b: RunBuffers) -> tuple:
    fd = os.dup(b.fd)
    os.set_inheritable(fd, True)
    try:
        out = subprocess.run([sys.executable, "-c", _CHILD], input=pickle.dumps((b.spec, fd)), capture_output=True,
                             timeout=60, check=True, pass_fds=(fd,))
    finally:
        os.close(fd)
    return eval(out.stdout.decode())


def _fill(b: RunBuffers, seed: int) -> None:
    rng = np.random.default_rng(seed)
    b.rows[:] = rng.random(b.rows.shape)
    b.strip_t_s[:] = rng.random(b.strip_t_s.shape)
    b.strips[:] = rng.random(b.strips.shape)


def test_another_process_sees_what_was_written():
    b = RunBuffers.create(301, 77, 31, 100, 4)
    _fill(b, 1)
    try:
        got = _read_in_child(b)
    finally:
        b.release()
    assert got[0] == float(b.rows.sum())
    assert got[1] == float(b.strip_t_s.sum())
    assert got[2] == float(b.strips[:, 2].sum())
    assert got[3] == (301, 77) and got[4] == (31, 4, 100)


def test_arena_is_reused_only_after_a_finished_release():
    a = RunBuffers.create(1001, 77, 101, 100, 4)
    b = RunBuffers.create(1001, 77, 101, 100, 4)     # a is still in use: a new arena
    assert a.spec[0] != b.spec[0]
    a.release(reuse=False)                        # e.g. the writer did not finish: never reused
    c = RunBuffers.create(501, 77, 51, 100, 4)
    assert c.spec[0] not in (a.spec[0], b.spec[0])
    b.release()
    c.release()
    d = RunBuffers.create(501, 77, 51, 100, 4)       # smaller: fits in the kept arena
    try:
        assert d.spec[0] in (b.spec[0], c.spec[0])
        _fill(d, 2)
        assert _read_in_child(d)[0] == float(d.rows.sum())
    finally:
        d.release()


def test_without_memfd_the_arena_is_a_file_with_no_name(monkeypatch):
    """The POSIX fallback: an unlinked temporary file, so nothing is left in
    the temporary directory even while it is in use."""
    monkeypatch.delattr(os, "memfd_create")
    monkeypatch.setattr(run_buffers, "_idle", None)
    before = set(Path(tempfile.gettempdir()).glob("fwuav-log-*"))
    b = RunBuffers.create(11, 77, 2, 100, 4)
    try:
        assert set(Path(tempfile.gettempdir()).glob("fwuav-log-*")) == before
        _fill(b, 3)
        assert _read_in_child(b)[0] == float(b.rows.sum())
    finally:
        b.release(reuse=False)


def _fly(vehicle, path, duration_s, logger_cls=FlightLogger, **config):
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=duration_s, **config))
    lg = logger_cls(sim, path)
    lg.send_s = 0.0      # a batch at every strip sample: rows go out while the run records
    res = sim.run(progress=False, observer=lg)
    return lg, res


def test_short_run_after_long_one_logs_only_its_own_rows(vehicle, tmp_path):
    """The second run records into the first one's arena (asserted): its log
    must hold exactly its own samples, equal to its in-memory result."""
    lg1, res1 = _fly(vehicle, tmp_path / "long.mcap", 1.0)
    lg1.finish(res1)
    lg2, res2 = _fly(vehicle, tmp_path / "short.mcap", 0.4, speed_mps=6.0)
    lg2.finish(res2)
    assert lg2.buffers.spec[0] == lg1.buffers.spec[0], "the arena was not reused"
    run = load(tmp_path / "short.mcap")
    state = run.topics["/state"]
    assert len(state) == res2.t_s[::lg2.every].size == 201
    np.testing.assert_allclose(state.t_s, res2.t_s[::lg2.every], rtol=0, atol=1e-9)   # log times: integer ns
    np.testing.assert_array_equal(state["airspeed_mps"], res2.airspeed_mps[::lg2.every])
    strips = run.topics["/wings/strips"]
    assert len(strips.t_s) == 400 // lg2.strip_every + 1
    assert strips.t_s[-1] == pytest.approx(0.4, abs=1e-9)


def test_a_logger_logs_one_run(vehicle, tmp_path):
    lg, res = _fly(vehicle, tmp_path / "one.mcap", 0.05)
    lg.finish(res)
    with pytest.raises(RuntimeError, match="one run"):
        lg.sim.run(progress=False, observer=lg)


def test_run_without_on_step_is_an_error_in_the_log(vehicle, tmp_path):
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.05))
    lg = FlightLogger(sim, tmp_path / "none.mcap")
    res = sim.run(progress=False)
    with pytest.raises(RuntimeError, match="on_step"):
        lg.finish(res)
    run = load(tmp_path / "none.mcap")
    assert run.complete and run.status == "error"


class _KillsWriterAt(FlightLogger):
    kill_at = 20
    stride = 10      # called every 10 steps (a logger asks for every CHUNK_STEPS), so that it acts mid-run

    def on_step(self, sim):
        if sim.flight.strip_samples == self.kill_at:
            proc = log_sink.shared()._proc
            proc.kill()
            proc.wait()
        super().on_step(sim)


def test_writer_dying_mid_run_leaves_the_run_and_ends_with_one_clear_error(vehicle, tmp_path):
    path = tmp_path / "dead-writer.mcap"
    lg, res = _fly(vehicle, path, 0.5, logger_cls=_KillsWriterAt)
    assert res.status == "ok" and res.t_s[-1] == pytest.approx(0.5)
    with pytest.raises(LogWriteError) as err:
        lg.finish(res)
    msg = str(err.value)
    assert str(path) in msg and "incomplete" in msg and "\n" not in msg
    # the arena the dead writer had mapped is not reused, and the next log works
    lg2, res2 = _fly(vehicle, tmp_path / "after.mcap", 0.2)
    lg2.finish(res2)
    assert lg2.buffers.spec[0] != lg.buffers.spec[0]
    assert load(tmp_path / "after.mcap").complete


def test_failed_finish_does_not_hand_the_arena_to_the_next_run(vehicle, tmp_path, monkeypatch):
    """A writer that does not answer at the end (here: wait_finished times
    out) is stopped; its arena is never reused; the next run gets a new writer."""
    lg, res = _fly(vehicle, tmp_path / "slow.mcap", 0.2)
    writer = log_sink.shared()

    def no_answer(timeout_s):
        raise TimeoutError("no answer in 300 s")

    monkeypatch.setattr(writer, "wait_finished", no_answer)
    with pytest.raises(LogWriteError, match="TimeoutError"):
        lg.finish(res)
    assert run_buffers._idle is None or run_buffers._idle.id != lg.buffers.spec[0]
    assert log_sink.shared() is not writer
    lg2, res2 = _fly(vehicle, tmp_path / "next.mcap", 0.2)
    lg2.finish(res2)
    assert lg2.buffers.spec[0] != lg.buffers.spec[0]
    assert load(tmp_path / "next.mcap").complete


_DIES_EARLY = textwrap.dedent("""
    import os, signal, sys
    from fwuav_mj.vehicle import load_vehicle
    from fwuav_mj.logs.writer import FlightLogger
    from fwuav_mj.sim.config import FlightConfig
    from fwuav_mj.sim.simulation import Simulation

    class DiesAt30(FlightLogger):
        stride = 10      # called every 10 steps (a logger asks for every CHUNK_STEPS)

        def on_step(self, sim):
            if sim.flight.strip_samples == 31:   # at step 300, after the batch of rows 0..290
                os.kill(os.getpid(), signal.SIGKILL)
            super().on_step(sim)

    v = load_vehicle()
    sim = Simulation(v, FlightConfig.from_case(v, "trim-3hz", duration_s=2.0))
    lg = DiesAt30(sim, sys.argv[1])   # no prestart: the writer is still starting when this dies
    lg.send_s = 0.0
    sim.run(progress=False, observer=lg)
""")


def test_killed_before_the_writer_has_mapped_the_memory(tmp_path):
    """The run dies (SIGKILL) ~30 strip samples in, long before its freshly
    started writer has even opened the file. The writer still gets the
    memory (its descriptor was sent ahead) and writes every batch it was
    told of: rows 0..290, i.e. 146 /state samples at 500 Hz, without a footer."""
    path = tmp_path / "early.mcap"
    proc = subprocess.run([sys.executable, "-c", _DIES_EARLY, str(path)], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    t0 = time.monotonic()
    run = None
    while time.monotonic() - t0 < 60:
        try:
            run = load(path)
            if "/state" in run.topics and len(run.topics["/state"]) == 146:
                break
        except Exception:
            pass
        time.sleep(0.2)
    assert run is not None and "/state" in run.topics, "the writer wrote no /state"
    assert len(run.topics["/state"]) == 146
    assert run.complete is False
