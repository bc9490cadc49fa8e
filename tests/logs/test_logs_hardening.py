"""Logs never clash, never overwrite, and damaged files are reported in one line."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from fwuav_mj.errors import InputError
from fwuav_mj.logs import load, read_records, recover
from fwuav_mj.logs.writer import new_log_path
from fwuav_mj.outputs import create_exclusive

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, "-m", "fwuav_mj.cli"]


def test_new_log_paths_are_unique_and_created_exclusively(tmp_path):
    """Default names carry the time to the microsecond and the pid; a name
    that is taken gets a suffix, and every file is created (empty) at once."""
    paths = [new_log_path("trim-3hz", tmp_path) for _ in range(50)]
    assert len(set(paths)) == 50
    assert all(p.is_file() and p.stat().st_size == 0 for p in paths)
    assert all(f"-{os.getpid()}" in p.name for p in paths)


def test_an_existing_log_is_never_overwritten(tmp_path):
    """create_exclusive refuses an existing file (one-line InputError, file
    untouched) unless asked to overwrite."""
    p = tmp_path / "a.mcap"
    p.write_bytes(b"precious")
    with pytest.raises(InputError, match="exists"):
        create_exclusive(p, "log")
    assert p.read_bytes() == b"precious"
    create_exclusive(p, "log", overwrite=True)
    assert p.read_bytes() == b""


@pytest.mark.parametrize("bad", ["/proc/fwuav-x.mcap", "DIR", "FILE/x.mcap"])
def test_impossible_log_paths_are_refused_before_the_run(tmp_path, bad):
    """A log in /proc, a directory, or under a file: one-line InputError."""
    (tmp_path / "DIR").mkdir()
    (tmp_path / "FILE").write_text("x")
    path = bad if bad.startswith("/") else tmp_path / bad
    with pytest.raises(InputError) as exc:
        create_exclusive(path, "log")
    assert "\n" not in str(exc.value) and "log:" in str(exc.value)


def test_two_flights_started_together_write_two_valid_logs(tmp_path):
    """Two `fwuav fly` processes started at the same moment in one folder
    (default log names) each write their own complete log with its own
    /state samples."""
    procs = [subprocess.Popen([*CLI, "fly", "--duration", "0.5", "--quiet", *extra], cwd=tmp_path,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for extra in ([], ["--freq", "3.3"])]
    for p in procs:
        _out, err = p.communicate(timeout=240)
        assert p.returncode == 0, err
    logs = sorted((tmp_path / "logs").glob("trim-3hz-*.mcap"))
    assert len(logs) == 2
    runs = [load(p) for p in logs]
    assert all(r.complete and r.status == "ok" and len(r["/state"]) == 251 for r in runs)
    assert sorted(r.config["freq_hz"] for r in runs) == [3.0, 3.3]


@pytest.fixture(scope="module")
def long_log(tmp_path_factory):
    """A 10 s log: several 4 MB chunks."""
    import fwuav_mj
    path = tmp_path_factory.mktemp("long") / "run.mcap"
    fwuav_mj.fly(duration_s=10.0, log=path)
    return path


def _chunk_ends(path):
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader
    ends = []
    with open(path, "rb") as fh:
        for rec in StreamReader(fh, emit_chunks=True).records:
            if isinstance(rec, Chunk):
                ends.append((fh.tell(), len(rec.data)))
    return ends


def test_a_damaged_chunk_is_one_line_and_recover_keeps_the_rest(long_log, tmp_path):
    """Bytes zeroed inside one chunk's LZ4 data: load() says which chunk is
    damaged in one line (exit 2 on the command line); recover drops that chunk
    alone, keeps every message of the others, and says so."""
    ends = _chunk_ends(long_log)
    assert len(ends) >= 2
    whole = recover(long_log, tmp_path / "whole.mcap")
    end, size = ends[0]
    data = bytearray(long_log.read_bytes())
    data[end - size // 2:end - size // 2 + 256] = bytes(256)
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(InputError, match="damaged") as exc:
        load(bad)
    assert "\n" not in str(exc.value)
    r = subprocess.run([*CLI, "replay", str(bad)], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    kept = recover(bad, tmp_path / "rec.mcap")
    assert kept["damaged_chunks"] == 1 and not kept["was_complete"]
    assert 0 < kept["messages"] < whole["messages"]
    again = load(tmp_path / "rec.mcap")
    assert again.complete and again.metadata["recovered"]["damaged_chunks"] == "1"


def test_truncated_logs_say_truncated(long_log, tmp_path):
    """A log cut to a few bytes, or before its start metadata, says it is
    truncated (not 'not an fwuav-mj log')."""
    for n in (3, 8, 40):
        p = tmp_path / f"cut{n}.mcap"
        p.write_bytes(long_log.read_bytes()[:n])
        with pytest.raises(InputError, match="truncated"):
            load(p)
    assert list(read_records(long_log))[-1] == ("end", None)


def test_a_loaded_run_has_a_short_repr(long_log):
    """repr(load(path)) names the file, status, duration and message counts in one line."""
    text = repr(load(long_log))
    assert len(text) < 400 and "\n" not in text
    assert "run.mcap" in text and "'ok'" in text and "10.000 s" in text and "/state 5001" in text
