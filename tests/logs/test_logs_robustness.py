"""Logs of runs that end badly, and bad files given to replay, compare, recover.

References: docs/logs.md ("A run that fails or is interrupted still
leaves a readable file that says how it ended"; an MCAP file without its
footer is unreadable to the seeking reader but its complete chunks are read
with the non-seeking reader; flush about every second so that nothing before
the last flush is lost) (replay exits 3 for an
incomplete log, 2 for bad input with one line on stderr; recover makes a
valid indexed MCAP whose status is 'incomplete'; Ctrl-C ends the log with
status 'interrupted'; no writer process outlives its run).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from fwuav_mj.logs import load

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "fwuav_mj.cli"]
WRITER_MODULE = "fwuav_mj.logs.sink"


def _start_fly(log: Path, duration="600", quiet=True):
    """A flight that lasts until stopped: flapping in place (no gravity, no airspeed), so it never lands."""
    return subprocess.Popen([*CLI, "fly", "--duration", duration, "--no-gravity", "--speed", "0", "--log", str(log),
                             *(["--quiet"] if quiet else [])],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _interrupt(proc, timeout_s: float) -> tuple[str, str]:
    """Ctrl-C to a running fly; its (stdout, stderr). A fly still running
    after timeout_s is killed (a failing test must not leave it behind)."""
    try:
        proc.send_signal(signal.SIGINT)
        return proc.communicate(timeout=timeout_s)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def _wait_for_size(proc, path: Path, size: int, timeout_s: float = 60.0) -> None:
    t0 = time.monotonic()
    while not (path.exists() and path.stat().st_size > size):
        assert proc.poll() is None, f"fly ended early: {proc.returncode} {proc.stderr.read()}"
        assert time.monotonic() - t0 < timeout_s, f"log did not reach {size} bytes in {timeout_s} s"
        time.sleep(0.05)


def _proc_state(pid: int) -> tuple[int, str] | None:
    """(ppid, state) of a live process, None if gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    rest = stat[stat.rindex(")") + 2:].split()
    return int(rest[1]), rest[0]


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def _writer_children(parent_pid: int) -> list[int]:
    """pids of the fwuav_mj.logs.sink writer processes whose parent is parent_pid."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        st = _proc_state(int(d.name))
        if st and st[0] == parent_pid and WRITER_MODULE in _cmdline(int(d.name)):
            out.append(int(d.name))
    return out


def _alive(pid: int) -> bool:
    st = _proc_state(pid)
    return st is not None and st[1] != "Z" and WRITER_MODULE in _cmdline(pid)


def _wait_gone(pids, timeout_s: float) -> list[int]:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        left = [p for p in pids if _alive(p)]
        if not left:
            return []
        time.sleep(0.05)
    return [p for p in pids if _alive(p)]


def _kill_leftovers(pids):
    for p in pids:
        if _alive(p):
            os.kill(p, signal.SIGKILL)


# ------------------------------------------------------------ 5. SIGKILL

@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    """A 600 s fly killed with SIGKILL some 1.5 s after its log passed 300 kB."""
    log = tmp_path_factory.mktemp("killed") / "killed.mcap"
    proc = _start_fly(log)
    writers = []
    try:
        _wait_for_size(proc, log, 300_000)
        writers = _writer_children(proc.pid)
        time.sleep(1.5)
        assert proc.poll() is None
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        left = _wait_gone(writers, 10.0)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()
        _kill_leftovers(writers)
    return dict(path=log, writers=writers, left=left, run=load(log))


def test_killed_run_leaves_no_writer_process(killed):
    """(log_sink: the child sees the pipe close, writes what it
    has and exits): the writer process of a SIGKILLed fly is gone soon after."""
    assert len(killed["writers"]) == 1, "expected one fwuav_mj.logs.sink child of fly"
    assert killed["left"] == [], f"writer process(es) {killed['left']} still running 10 s after the kill"


def test_killed_run_log_is_readable_and_incomplete(killed):
    """docs/logs.md: load() reads a killed run's log:
    complete False, status 'incomplete', no summary; /state covers several
    simulated seconds from t = 0 without a gap (nothing before the last flush
    is lost)."""
    run = killed["run"]
    assert run.complete is False
    assert run.status == "incomplete"
    assert run.summary is None
    t = run["/state"].t_s
    assert t[0] == 0.0
    assert t[-1] >= 2.0, f"only {t[-1]:.3f} s simulated were readable"
    np.testing.assert_allclose(np.diff(t), 0.002, rtol=0, atol=1e-9)
    assert len(run["/wings"]) > 0 and len(run["/tf"]) > 0
    assert "cleo11_compiled.xml" in run.attachments


def test_replay_of_killed_run_exits_3_and_says_incomplete(killed):
    """(replay: exit 0 complete, 3 incomplete): replay of the
    killed run's log exits 3 and prints a line containing 'INCOMPLETE'."""
    r = subprocess.run([*CLI, "replay", str(killed["path"])], capture_output=True, text=True, timeout=120,
                       cwd=ROOT)
    assert r.returncode == 3, r.stderr
    assert any("INCOMPLETE" in line for line in r.stdout.splitlines()), r.stdout
    assert "Traceback" not in r.stderr


def test_recover_killed_run_gives_indexed_mcap(killed, tmp_path):
    """and docs/logs.md: recover IN OUT writes a valid
    indexed MCAP (the seeking reader's summary reads it) with as many
    messages per topic as load() found in IN, and status 'incomplete'."""
    out = tmp_path / "recovered.mcap"
    r = subprocess.run([*CLI, "recover", str(killed["path"]), str(out)], capture_output=True, text=True,
                       timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    with out.open("rb") as fh:
        summary = make_reader(fh).get_summary()
    assert summary is not None and summary.statistics is not None
    assert len(summary.chunk_indexes) > 0
    counts = {c.topic: summary.statistics.channel_message_counts.get(c.id, 0)
              for c in summary.channels.values()}
    run = killed["run"]
    assert counts["/state"] == len(run["/state"])
    assert counts == {k: len(v) for k, v in run.topics.items()}
    rec = load(out, topics=("/state",))
    assert rec.complete is True
    assert rec.status == "incomplete"
    assert len(rec["/state"]) == len(run["/state"])


# ------------------------------------------------------------ 6. Ctrl-C

def test_ctrl_c_ends_the_log_as_interrupted(tmp_path):
    """docs/logs.md ("a run that ... is interrupted still leaves a
    readable file that says how it ended"): SIGINT to a
    long fly ends it within 20 s with a complete log, status 'interrupted',
    and a summary of the flown part; its writer process ends too."""
    log = tmp_path / "int.mcap"
    proc = _start_fly(log)
    writers = []
    try:
        # past the start's attachments (~0.45 MB): the first chunk of samples is on disk
        _wait_for_size(proc, log, 1_000_000)
        writers = _writer_children(proc.pid)
    finally:
        _out, err = _interrupt(proc, timeout_s=20)
    assert "Traceback" not in err, err
    run = load(log)
    assert run.complete is True
    assert run.status == "interrupted"
    s = run.summary
    assert s is not None and s["status"] == "interrupted"
    t = run["/state"].t_s
    assert t[-1] > 0.5
    assert abs(s["duration_s"] - t[-1]) <= 0.002 + 1e-9
    assert _wait_gone(writers, 10.0) == []
    _kill_leftovers(writers)


def test_fly_whose_writer_dies_prints_its_summary_and_exits_4(tmp_path):
    """fwuav fly --help (exit status 4): when the log writer process dies
    mid-run, the flight goes on; at its end (here Ctrl-C) fly prints the
    summary, then one line on stderr naming the incomplete log, and exits 4."""
    log = tmp_path / "dead-writer.mcap"
    proc = _start_fly(log, quiet=False)
    try:
        _wait_for_size(proc, log, 300_000)
        writers = _writer_children(proc.pid)
        assert len(writers) == 1
        os.kill(writers[0], signal.SIGKILL)
        time.sleep(0.5)
        assert proc.poll() is None, "the flight must go on without its writer"
    finally:
        out, err = _interrupt(proc, timeout_s=30)
    assert proc.returncode == 4, (out, err)
    assert "status      interrupted" in out and "INCOMPLETE" in out
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and str(log) in lines[0] and "writer process ended" in lines[0], err


# ------------------------------------------------------------ 8. bad files

def _write_foreign_mcap(path: Path) -> None:
    with path.open("wb") as fh:
        w = Writer(fh)
        w.start(profile="", library="someone else")
        sid = w.register_schema("foo.Bar", "jsonschema", b'{"type": "object"}')
        cid = w.register_channel("/foo", "json", sid)
        for i in range(3):
            w.add_message(cid, i * 1000, b"{}", i * 1000)
        w.finish()


BAD_FILES = ["empty", "truncated-4-bytes", "text", "foreign-mcap", "missing"]
# Truncations of a real log inside its first records (the header record,
# then the run_start metadata record).
TRUNCATED_RECORDS = ["truncated-in-header-record", "truncated-in-metadata-record"]


@pytest.fixture(scope="module")
def bad_inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    good = d / "good.mcap"
    r = subprocess.run([*CLI, "fly", "--duration", "0.2", "--log", str(good), "--quiet"], capture_output=True,
                       text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    data = good.read_bytes()
    files = {}
    files["empty"] = d / "empty.mcap"
    files["empty"].write_bytes(b"")
    files["truncated-4-bytes"] = d / "four.mcap"
    files["truncated-4-bytes"].write_bytes(data[:4])
    files["text"] = d / "text.mcap"
    files["text"].write_text("this is not an MCAP file\n")
    files["foreign-mcap"] = d / "foreign.mcap"
    _write_foreign_mcap(files["foreign-mcap"])
    files["missing"] = d / "does-not-exist.mcap"
    # header record: magic (8), opcode (1), length (8), then its strings
    files["truncated-in-header-record"] = d / "in-header.mcap"
    files["truncated-in-header-record"].write_bytes(data[:20])
    # the second record (run_start metadata) starts after the header record
    header_len = int.from_bytes(data[9:17], "little")
    meta_at = 8 + 9 + header_len
    files["truncated-in-metadata-record"] = d / "in-metadata.mcap"
    files["truncated-in-metadata-record"].write_bytes(data[:meta_at + 9 + 2])
    commands = {}
    for name, f in files.items():
        commands[("replay", name)] = ["replay", str(f)]
        commands[("compare-a", name)] = ["compare", str(f), str(good)]
        commands[("compare-b", name)] = ["compare", str(good), str(f)]
        commands[("recover", name)] = ["recover", str(f), str(d / f"out-{name}.mcap")]
    # run them two at a time (2 cores)
    results, items = {}, list(commands.items())
    for k in range(0, len(items), 2):
        batch = [(key, subprocess.Popen([*CLI, *args], cwd=ROOT, stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True)) for key, args in items[k:k + 2]]
        for key, p in batch:
            out, err = p.communicate(timeout=120)
            results[key] = (p.returncode, out, err)
    return results


@pytest.mark.parametrize("bad", BAD_FILES + TRUNCATED_RECORDS)
@pytest.mark.parametrize("command", ["replay", "compare-a", "compare-b", "recover"])
def test_bad_file_is_one_line_error_exit_2(bad_inputs, command, bad):
    """(replay/compare/recover: exit 2 for bad input): an empty
    file, a file cut to 4 bytes, a text file, a valid MCAP that is not an
    fwuav-mj log, a missing path, and a log cut inside its header or its
    first metadata record each give exit code 2 with exactly one line on
    stderr and no Traceback."""
    code, _out, err = bad_inputs[(command, bad)]
    assert "Traceback" not in err, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert code == 2, err


# ------------------------------------------------------ error inside a run

def test_error_inside_run_ends_log_with_status_error(vehicle, tmp_path):
    """docs/logs.md ("a run that fails ... still leaves a readable file
    that says how it ended") and FlightLogger.abort (what fly calls when the
    run raises): the log is complete, its status is 'error' with the message,
    and /state holds the samples up to the failure."""
    import mujoco

    from fwuav_mj.logs.writer import FlightLogger
    from fwuav_mj.sim.config import FlightConfig
    from fwuav_mj.sim.simulation import Simulation

    class FailingLogger(FlightLogger):
        stride = 10      # called every 10 steps (a logger asks for every CHUNK_STEPS), so that it fails at 0.5 s

        def on_step(self, sim):
            super().on_step(sim)
            if sim.data.time >= 0.5:
                raise RuntimeError("boom in the middle of the run")

    log = tmp_path / "error.mcap"
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=2.0))
    lg = FailingLogger(sim, log, background=True)
    try:
        with pytest.raises(RuntimeError):
            sim.run(progress=False, observer=lg)
        lg.abort("run failed: RuntimeError: boom in the middle of the run")
    finally:
        if mujoco.get_mjcb_passive() is not None:
            mujoco.set_mjcb_passive(None)
    run = load(log)
    assert run.complete is True
    assert run.status == "error"
    assert "boom" in run.end["message"]
    t = run["/state"].t_s
    assert t[0] == 0.0 and 0.49 <= t[-1] <= 0.5 + 1e-9


# ------------------------------------------------ where a cut file stops

def _top_level_record_ends(data: bytes) -> list[int]:
    """Byte offsets where each top-level MCAP record ends (MCAP spec: after
    the 8-byte magic, records are opcode u8, length u64 LE, body), walked
    here without the mcap package."""
    ends, pos = [], 8
    while pos + 9 <= len(data):
        pos += 9 + int.from_bytes(data[pos + 1:pos + 9], "little")
        if pos > len(data):
            break
        ends.append(pos)
    return ends


def test_cut_at_a_record_boundary_is_a_missing_footer_not_a_broken_record(vehicle, tmp_path):
    """fwuav_mj.logs.read_records names how a file stops: cut right after a
    whole record, it 'ends before its footer'; cut inside one, it 'stops
    inside a record'. Both read every record before the cut."""
    from fwuav_mj.logs import read_records
    from fwuav_mj.logs.writer import FlightLogger
    from fwuav_mj.sim.config import FlightConfig
    from fwuav_mj.sim.simulation import Simulation

    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.3))
    lg = FlightLogger(sim, tmp_path / "whole.mcap")
    lg.finish(sim.run(progress=False, observer=lg))
    data = (tmp_path / "whole.mcap").read_bytes()
    ends = _top_level_record_ends(data)
    cut_at = ends[len(ends) // 2]
    for name, size, says in (("boundary", cut_at, "ends before its footer"),
                             ("inside", cut_at + 5, "stops inside a record")):
        f = tmp_path / f"{name}.mcap"
        f.write_bytes(data[:size])
        records = list(read_records(f))
        assert records[-1][0] == "end" and says in records[-1][1], (name, records[-1])
        assert len(records) > 3
