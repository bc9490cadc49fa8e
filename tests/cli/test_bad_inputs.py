"""Bad input through the real command line: a table of rows, each one
``fwuav COMMAND ...`` run as a subprocess (``python -m fwuav_mj.cli``) in its
own temporary directory with MPLBACKEND=Agg.

For every row: the exit status is the documented one (2 bad input, 3 an
incomplete but readable log where the command documents 3, 0 for recover of
a damaged log), stderr holds no "Traceback" and at most two lines, the
row's expected substrings (the offending option or path) are in stderr (in
stdout for the few rows whose command documents its report there), and every
file that was in the directory before is byte-identical afterwards; the only
new files allowed are those the row asked the command to create (none for
bad input).

The directory of a row holds small files (vehicle files good and bad, a
regular file ``afile``, a directory ``adir``, empty/3-byte/100-byte/text
"logs") and, when the row names them, copies of real logs made once per
module with fwuav_mj.fly: ``a.mcap``/``b.mcap``/``exist.mcap`` (1 s),
``dam.mcap`` (10 s, two chunks, 256 zeroed bytes in the middle of the first
chunk's data) and ``trunc.mcap`` (the 10 s log cut 100 bytes after its first
chunk: readable, no footer).

Rows that would fly, trim or calibrate if the input were (wrongly) accepted
carry options that keep such a run short; every subprocess has a file-size
limit (RLIMIT_FSIZE, which also bounds the memfd arena of a logged run) so
that a run sized for days cannot fill the machine's memory, and a timeout
after which its process group is killed.

Rows where the program misbehaves are marked xfail (strict) in
MISBEHAVING with what it did (none at present).
"""
from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

FSIZE_LIMIT = 256 * 1024 * 1024   # bytes; no bad-input row writes anything near this
ROW_TIMEOUT_S = 120               # a guard against a run that was wrongly accepted, not a timing assertion
BUDGET_ENV = "FWUAV_MEMORY_BUDGET_GIB"


# ------------------------------------------------------------------ helpers

def _limit_file_size(limit: int = FSIZE_LIMIT) -> None:
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))


def cli_env(extra: dict | None = None) -> dict:
    env = {k: v for k, v in os.environ.items() if k != BUDGET_ENV}
    env["MPLBACKEND"] = "Agg"
    env.update(extra or {})
    return env


def snapshot(root: Path) -> dict[str, object]:
    """Every file under root (relative path -> bytes; a symlink -> its target)."""
    files: dict[str, object] = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in filenames + [d for d in dirnames if os.path.islink(os.path.join(dirpath, d))]:
            p = Path(dirpath, name)
            rel = p.relative_to(root).as_posix()
            files[rel] = ("symlink", os.readlink(p)) if p.is_symlink() else p.read_bytes()
    return files


# ---------------------------------------------------------------- real logs

@pytest.fixture(scope="module")
def real_logs(tmp_path_factory) -> dict[str, bytes]:
    """Bytes of the logs the rows copy: a 1 s run, a 10 s run (2+ chunks)
    with 256 zeroed bytes in the middle of its first chunk, and the 10 s run
    cut 100 bytes after its first chunk."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    import fwuav_mj

    d = tmp_path_factory.mktemp("real-logs")
    fwuav_mj.fly(duration_s=1.0, log=d / "short.mcap")
    fwuav_mj.fly(duration_s=10.0, log=d / "long.mcap")
    short, long_ = (d / "short.mcap").read_bytes(), (d / "long.mcap").read_bytes()
    chunks = []   # (start of the chunk's data, end of the chunk record)
    with (d / "long.mcap").open("rb") as fh:
        for rec in StreamReader(fh, emit_chunks=True).records:
            if isinstance(rec, Chunk):
                end = fh.tell()
                assert long_[end - len(rec.data):end] == rec.data   # the data ends the chunk record
                chunks.append((end - len(rec.data), end))
    assert len(chunks) >= 2, chunks
    start, end = chunks[0]
    mid = (start + end) // 2
    damaged = long_[:mid] + bytes(256) + long_[mid + 256:]
    assert len(damaged) == len(long_)
    return {"a.mcap": short, "b.mcap": short, "exist.mcap": short, "dam.mcap": damaged,
            "trunc.mcap": long_[:end + 100]}


def small_files() -> dict[str, bytes]:
    from fwuav_mj.vehicle import default_vehicle_path

    text = default_vehicle_path().read_text()
    lines = text.splitlines(keepends=True)
    wing = next(i for i, line in enumerate(lines) if line.strip() == "[wing]")
    unknown = lines[:wing + 1] + ['bogus_key = { value = 1.0, unit = "1", source = "estimate: x" }\n'] + lines[wing + 1:]
    return {
        "v.toml": text.encode(),
        "unknown.toml": "".join(unknown).encode(),
        "garbage.toml": bytes(range(256)) * 8,
        "utf16.toml": text.encode("utf-16"),
        "invalid.toml": b"[wing\nspan = = 3\n",
        "blank.toml": b"",
        "afile": b"a regular file, not a directory\n",
        "adir/keep.txt": b"kept\n",
        "empty.mcap": b"",
        "text.mcap": b"this is a text file, not an MCAP log\n",
    }


@pytest.fixture(scope="module")
def workspace_files(real_logs) -> dict[str, bytes]:
    files = small_files()
    files["three.mcap"] = real_logs["a.mcap"][:3]
    files["hundred.mcap"] = real_logs["a.mcap"][:100]
    return files


def populate(tmp: Path, args: list[str], files: dict[str, bytes], real_logs: dict[str, bytes]) -> None:
    for rel, data in files.items():
        p = tmp / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    for name, data in real_logs.items():     # the large logs only where the row names them
        if any(name in a for a in args):
            (tmp / name).write_bytes(data)
    if any("link.mcap" in a for a in args):
        (tmp / "a.mcap").write_bytes(real_logs["a.mcap"])
        (tmp / "link.mcap").symlink_to("a.mcap")


# -------------------------------------------------------------------- table

@dataclass(frozen=True)
class Row:
    args: tuple[str, ...]
    status: int = 2
    expect: tuple[str, ...] = ()
    stream: str = "stderr"             # where the expected substrings are
    creates: tuple[str, ...] = ()      # new files the command was asked to write (allowed)
    env: dict = field(default_factory=dict)


# Rows where the program misbehaves today: id -> what it does (xfail, strict).
MISBEHAVING: dict[str, str] = {}

ROWS: list = []

# Bad places for an output file or folder: kind -> (path, what the error must name besides the option).
BAD_FILE = {"proc": ("/proc/x.out", "/proc/x.out"), "dir": ("adir", "adir"),
            "under-file": ("afile/x.out", "afile"), "empty": ("", None)}
BAD_DIR = {"proc": ("/proc/x", "/proc/x"), "file": ("afile", "afile"), "under-file": ("afile/sub", "afile"),
           "empty": ("", None)}


def output_rows(name: str, cmd: tuple, option: str | None, kinds: tuple, bad: dict, label: str | None = None) -> None:
    """One row per kind of bad path for an output ``option`` of ``cmd`` (a
    positional output when option is None, named ``label`` in the error)."""
    for kind in kinds:
        path, named = bad[kind]
        args = (*cmd, path) if option is None else (*cmd, option, path)
        row(f"{name}-{kind}", *args, expect=(label or option,) + ((named,) if named else ()))


def row(rid: str, *args: str, status: int = 2, expect: str | tuple[str, ...] = (), stream: str = "stderr",
        creates: tuple[str, ...] = (), env: dict | None = None) -> None:
    expect = (expect,) if isinstance(expect, str) else tuple(expect)
    assert expect, rid
    assert rid not in {p.id for p in ROWS}, rid
    marks = [pytest.mark.xfail(strict=True, reason=MISBEHAVING[rid])] if rid in MISBEHAVING else []
    ROWS.append(pytest.param(Row(tuple(args), status, expect, stream, creates, env or {}), id=rid, marks=marks))


def build_rows() -> None:
    # --- numbers of fly: out of range and malformed
    for value in ("0", "21", "nan", "inf", "abc", "", "1e400"):
        row(f"fly-freq-{value or 'empty'}", "fly", "--freq", value, expect=("--freq", repr(value)))
    for value in ("-1", "41"):
        row(f"fly-speed-{value}", "fly", "--speed", value, expect=("--speed", value))
    for value in ("91", "-91"):
        row(f"fly-aoa-{value}", "fly", "--aoa", value, expect=("--aoa", value))
        row(f"fly-pitch-{value}", "fly", "--pitch", value, expect=("--pitch", value))
    row("fly-tail-pitch-46", "fly", "--tail-pitch", "46", expect="--tail-pitch")
    for value in ("0", "3601", "-1"):
        row(f"fly-duration-{value}", "fly", "--duration", value, expect=("--duration", value))
    for value in ("0", "0.006", "-0.001"):
        row(f"fly-dt-{value}", "fly", "--dt", value, expect=("--dt", value))
    row("fly-dt-1e-9", "fly", "--dt", "1e-9", expect=("--dt", "1e-05"))
    row("fly-dt-0.004-freq-10", "fly", "--dt", "0.004", "--freq", "10", expect=("dt", "40 steps"))
    for value in ("3", "4.5", "2001"):
        row(f"fly-strips-{value}", "fly", "--strips", value, expect=("--strips", value))
    row("fly-altitude-0", "fly", "--altitude", "0", expect="--altitude")
    for value in ("-1e6", "11"):
        row(f"fly-pitch-rate-damping-{value}", "fly", "--pitch-rate-damping", value,
            expect=("--pitch-rate-damping", value))
    row("fly-hold-altitude-no-tail", "fly", "--hold-altitude", "--no-tail", expect=("hold-altitude", "tail"))
    row("fly-hold-altitude-0", "fly", "--hold-altitude", "0", expect="--hold-altitude")
    row("fly-pitch-damping-multibody", "fly", "--pitch-damping", expect=("pitch-damping", "rigid"))
    row("fly-rk4-dt-0.001", "fly", "--integrator", "rk4", "--dt", "0.001", expect=("dt", "rk4"))
    row("fly-integrator-euler", "fly", "--integrator", "euler", expect="--integrator")
    row("fly-inertia-soft", "fly", "--inertia", "soft", expect="--inertia")
    # the unsteady model, the wind and the trim's new options
    row("fly-aero-foo", "fly", "--aero", "foo", expect="--aero")
    row("forces-aero-foo", "forces", "--aero", "foo", expect="--aero")
    row("fly-turbulence-strong", "fly", "--turbulence", "strong", expect="--turbulence")
    for value in ("-1", "1.5"):
        row(f"fly-seed-{value}", "fly", "--seed", value, expect=("--seed", value))
    row("fly-gust-11", "fly", "--gust", "11", expect=("--gust", "11"))
    row("fly-gust-length-0", "fly", "--gust-length", "0", expect=("--gust-length", "0"))
    row("fly-wind-21", "fly", "--wind", "0", "21", "0", expect=("--wind", "21"))
    row("fly-wind-abc", "fly", "--wind", "a", "b", "c", expect="--wind")
    row("fly-wind-two", "fly", "--wind", "1", "2", expect="--wind")
    row("validate-aero-foo", "validate", "--aero", "foo", expect="--aero")
    row("validate-lifting-line-foo", "validate", "--lifting-line", "foo", expect="--lifting-line")
    row("fly-log-rate-0", "fly", "--log-rate", "0", expect="--log-rate")
    row("fly-strip-rate-0", "fly", "--strip-rate", "0", expect="--strip-rate")
    row("fly-tf-rate--1", "fly", "--tf-rate", "-1", expect="--tf-rate")
    row("fly-memory-budget-0", "fly", "--memory-budget", "0", expect="--memory-budget")
    row("fly-memory-budget-1e-6", "fly", "--memory-budget", "1e-6", expect=("memory", "--memory-budget"))
    row("fly-memory-budget-env-abc", "fly", "--duration", "0.1", expect=BUDGET_ENV, env={BUDGET_ENV: "abc"})
    row("fly-case-nosuch", "fly", "--case", "nosuch", expect=("case", "nosuch"))

    # --- numbers of the other commands
    for value in ("0", "-5", "100000", "2.5"):
        row(f"replay-fps-{value}", "replay", "a.mcap", "--fps", value, expect=("--fps", value))
    row("forces-aoa-31", "forces", "--aoa", "31", expect=("--aoa", "31"))
    row("forces-speed-0", "forces", "--speed", "0", expect="--speed")
    row("forces-freq-21", "forces", "--freq", "21", expect="--freq")
    row("forces-cycles-2.5", "forces", "--cycles", "2.5", expect="--cycles")
    row("forces-samples-5", "forces", "--samples", "5", expect="--samples")
    row("forces-strips-3", "forces", "--strips", "3", expect="--strips")
    row("sweep-freqs-0", "sweep", "--freqs", "0", expect="--freqs")
    row("sweep-freqs-none", "sweep", "--freqs", expect="--freqs")
    row("sweep-workers-0", "sweep", "--workers", "0", expect="--workers")
    row("sweep-scheduler-notanaddress", "sweep", "--freqs", "3", "--scheduler", "notanaddress",
        expect=("--scheduler", "notanaddress"))
    row("sweep-tail-pitch-46", "sweep", "--tail-pitch", "46", expect="--tail-pitch")
    row("sweep-speed-41", "sweep", "--speed", "41", expect="--speed")
    row("ensemble-n-0", "ensemble", "--n", "0", "--vary-estimates", expect="--n")
    row("ensemble-vary-unknown", "ensemble", "--vary", "tail.nope", expect=("vary", "tail.nope"))
    row("ensemble-vary-unbounded", "ensemble", "--vary", "actuators.flap_kp_nm_per_rad",
        expect=("vary", "bounds"))
    row("ensemble-vary-both", "ensemble", "--vary", "tail.area_m2", "--vary-estimates", expect="vary")
    row("ensemble-vary-none", "ensemble", expect="vary")
    row("ensemble-threads-0", "ensemble", "--threads", "0", "--vary-estimates", expect="--threads")
    row("ensemble-scheduler-notanaddress", "ensemble", "--n", "1", "--vary", "tail.arm_m", "--scheduler",
        "notanaddress", expect=("--scheduler", "notanaddress"))
    row("trim-threads-0", "trim", "--freq", "3", "--threads", "0", expect="--threads")
    row("sweep-threads-257", "sweep", "--threads", "257", expect="--threads")
    row("ensemble-case-unknown", "ensemble", "--case", "nope", "--vary-estimates", expect=("case", "nope"))
    row("autopilot-no-fin", "fly", "--autopilot", "--no-fin", expect=("autopilot", "fin"))
    row("turbulence-scale-2", "fly", "--turbulence-scale", "2", expect="--turbulence-scale")
    row("airspeed-without-autopilot", "fly", "--airspeed", "8", expect=("airspeed", "--autopilot"))
    row("autopilot-freq-outside", "fly", "--autopilot", "--freq", "2.5", expect=("freq", "2.8"))
    row("bench-steps-1", "bench", "--steps", "1", expect="--steps")
    row("bench-dt-0", "bench", "--dt", "0", expect="--dt")
    row("trim-freq-missing", "trim", expect="--freq")
    row("trim-freq-0", "trim", "--freq", "0", expect="--freq")
    row("trim-tail-pitch-46", "trim", "--freq", "3", "--tail-pitch", "46", expect="--tail-pitch")
    row("trim-speed-41", "trim", "--freq", "3", "--speed", "41", expect="--speed")
    row("trim-inertia-soft", "trim", "--freq", "3", "--inertia", "soft", expect="--inertia")
    row("inertia-duration-0", "inertia", "--duration", "0", expect="--duration")
    row("inertia-case-nosuch", "inertia", "--case", "nosuch", expect="nosuch")
    row("verify-rigid-duration-0", "verify-rigid", "--duration", "0", expect="--duration")
    row("verify-rigid-dt-0.006", "verify-rigid", "--dt", "0.006", expect="--dt")
    row("verify-rigid-case-nosuch", "verify-rigid", "--case", "nosuch", expect="nosuch")
    row("calibrate-max-flights-0", "calibrate", "--max-flights", "0", expect="--max-flights")

    # --- vehicle files, for every command that takes --vehicle. The extra
    # options only keep a run short should the file be (wrongly) accepted.
    commands = {"fly": ("fly", "--duration", "0.1", "--no-log"), "forces": ("forces", "--no-plots", "--out", "fo"),
                "calibrate": ("calibrate", "--max-flights", "1", "--quiet"), "trim": ("trim", "--freq", "3"),
                "sweep": ("sweep", "--freqs", "3", "--workers", "1", "--csv", "s.csv"),
                "inertia": ("inertia", "--duration", "0.1", "--out", "io"),
                "verify-rigid": ("verify-rigid", "--duration", "0.1"), "bench": ("bench", "--steps", "100")}
    vehicles = {"missing": ("missing.toml", "missing.toml"), "directory": ("adir", "adir"),
                "dev-null": ("/dev/null", "/dev/null"), "empty-path": ("", "vehicle"),
                "empty-file": ("blank.toml", "blank.toml"), "binary": ("garbage.toml", "garbage.toml"),
                "utf16": ("utf16.toml", "utf16.toml"), "invalid-toml": ("invalid.toml", "invalid.toml"),
                "unknown-key": ("unknown.toml", ("unknown.toml", "bogus_key"))}
    for cname, cargs in commands.items():
        for vname, (path, expect) in vehicles.items():
            row(f"{cname}-vehicle-{vname}", *cargs, "--vehicle", path, expect=expect)

    # --- output paths: unwritable (/proc, /dev/full), a directory for a file,
    # a file for a directory, a path under a regular file, an empty path
    files = ("proc", "dir", "under-file", "empty")
    folders = ("proc", "file", "under-file", "empty")
    fly = ("fly", "--duration", "0.1")
    output_rows("fly-summary-json", fly, "--summary-json", files, BAD_FILE)
    output_rows("fly-log", fly, "--log", files, BAD_FILE)
    row("fly-summary-json-proc-self", *fly, "--no-log", "--summary-json", "/proc/self/status",
        expect="--summary-json")
    row("fly-summary-json-dev-full", *fly, "--no-log", "--summary-json", "/dev/full", expect="--summary-json")
    row("fly-log-proc-self-force", *fly, "--log", "/proc/self/status", "--force", expect="--log")
    row("fly-log-dev-full-force", *fly, "--log", "/dev/full", "--force", expect="--log")
    replay = ("replay", "a.mcap")
    output_rows("replay-plots", replay, "--plots", folders, BAD_DIR)
    output_rows("replay-csv", replay, "--csv", folders[:3], BAD_DIR)
    output_rows("replay-npz", replay, "--npz", files[:3], BAD_FILE)
    output_rows("replay-video", replay, "--video", files[:3], BAD_FILE)
    row("replay-npz-proc-self", *replay, "--npz", "/proc/self/status", expect="--npz")
    row("replay-video-dev-full", *replay, "--video", "/dev/full", expect="--video")
    output_rows("recover-out", ("recover", "a.mcap"), None, files, BAD_FILE, label="OUT")
    row("recover-out-dev-full-force", "recover", "a.mcap", "/dev/full", "--force", expect=("OUT", "/dev/full"))
    row("recover-out-exists", "recover", "a.mcap", "afile", expect=("OUT", "afile", "exists"))
    compare = ("compare", "a.mcap", "b.mcap")
    output_rows("compare-json", compare, "--json", files[:3], BAD_FILE)
    output_rows("compare-plots", compare, "--plots", folders[:3], BAD_DIR)
    row("compare-json-dev-full", *compare, "--json", "/dev/full", expect="--json")
    forces = ("forces", "--no-plots")
    output_rows("forces-out", forces, "--out", folders, BAD_DIR)
    output_rows("forces-json", (*forces, "--out", "fo"), "--json", files, BAD_FILE)
    row("forces-json-dev-full", *forces, "--out", "fo", "--json", "/dev/full", expect="--json")
    output_rows("trim-json", ("trim", "--freq", "3"), "--json", files, BAD_FILE)
    sweep = ("sweep", "--freqs", "3", "--workers", "1")
    output_rows("sweep-csv", sweep, "--csv", files, BAD_FILE)
    output_rows("sweep-plot", (*sweep, "--csv", "s.csv"), "--plot", ("dir", "under-file", "empty"), BAD_FILE)
    inertia = ("inertia", "--duration", "0.1")
    output_rows("inertia-out", inertia, "--out", folders[:3], BAD_DIR)
    output_rows("inertia-json", (*inertia, "--out", "io"), "--json", ("proc", "dir"), BAD_FILE)
    output_rows("bench-json", ("bench", "--steps", "100"), "--json", files, BAD_FILE)
    output_rows("verify-rigid-json", ("verify-rigid", "--duration", "0.1"), "--json", files, BAD_FILE)
    output_rows("calibrate-json", ("calibrate", "--max-flights", "1", "--quiet"), "--json", ("dir", "empty"),
                BAD_FILE)

    # --- outputs equal to inputs (the input must be unchanged)
    row("fly-log-is-vehicle", *fly, "--vehicle", "v.toml", "--log", "v.toml", expect=("--log", "v.toml"))
    row("fly-log-is-vehicle-force", *fly, "--vehicle", "v.toml", "--log", "v.toml", "--force",
        expect=("--log", "v.toml"))
    row("fly-summary-json-is-vehicle", *fly, "--vehicle", "v.toml", "--summary-json", "v.toml",
        expect=("--summary-json", "v.toml"))
    row("compare-json-is-a", *compare, "--json", "a.mcap", expect=("--json", "a.mcap"))
    row("compare-json-is-b", *compare, "--json", "./b.mcap", expect=("--json", "b.mcap"))
    row("compare-plots-is-a", *compare, "--plots", "a.mcap", expect=("--plots", "a.mcap"))
    row("replay-npz-is-log", *replay, "--npz", "a.mcap", expect=("--npz", "a.mcap"))
    row("replay-video-is-log", *replay, "--video", "a.mcap", expect=("--video", "a.mcap"))
    row("recover-out-is-in", "recover", "a.mcap", "a.mcap", expect=("OUT", "a.mcap"))
    row("recover-out-is-in-force", "recover", "a.mcap", "./a.mcap", "--force", expect=("OUT", "a.mcap"))
    row("recover-out-symlink-to-in-force", "recover", "a.mcap", "link.mcap", "--force", expect=("OUT", "link.mcap"))
    for cname in ("forces", "trim", "bench", "verify-rigid", "calibrate", "inertia"):
        row(f"{cname}-json-is-vehicle", *commands[cname], "--vehicle", "v.toml", "--json", "v.toml",
            expect=("--json", "v.toml"))
    row("sweep-csv-is-vehicle", *sweep, "--vehicle", "v.toml", "--csv", "v.toml", expect=("--csv", "v.toml"))
    row("sweep-plot-is-csv", *sweep, "--csv", "s.csv", "--plot", "s.csv", expect=("--plot", "s.csv"))

    # --- logs that are not (whole) logs
    bad_logs = {"empty": ("empty.mcap", "empty"), "3-bytes": ("three.mcap", "three.mcap"),
                "100-bytes": ("hundred.mcap", "hundred.mcap"), "text": ("text.mcap", "text.mcap"),
                "missing": ("missing.mcap", "missing.mcap"), "directory": ("adir", "adir")}
    for lname, (path, expect) in bad_logs.items():
        row(f"replay-log-{lname}", "replay", path, expect=expect)
        row(f"compare-b-{lname}", "compare", "a.mcap", path, expect=expect)
        row(f"recover-in-{lname}", "recover", path, "out.mcap", expect=expect)
    row("compare-a-3-bytes", "compare", "three.mcap", "a.mcap", expect="three.mcap")
    row("replay-log-empty-path", "replay", "", expect="LOG")
    row("replay-log-damaged-chunk", "replay", "dam.mcap", expect=("dam.mcap", "damaged"))
    row("compare-b-damaged-chunk", "compare", "a.mcap", "dam.mcap", expect=("dam.mcap", "damaged"))
    row("recover-damaged-chunk", "recover", "dam.mcap", "rec.mcap", status=0, expect="damaged chunk",
        stream="stdout", creates=("rec.mcap",))
    # replay documents exit 3 with INCOMPLETE in its report (stdout); compare names the log on stderr
    row("replay-log-truncated", "replay", "trunc.mcap", status=3, expect="INCOMPLETE", stream="stdout")
    row("compare-b-truncated", "compare", "a.mcap", "trunc.mcap", status=3, expect=("trunc.mcap", "incomplete"))
    row("fly-log-exists-no-force", *fly, "--log", "exist.mcap", expect=("--log", "exist.mcap", "exists"))
    row("fly-log-with-no-log", *fly, "--log", "x.mcap", "--no-log", expect=("--log", "--no-log"))


build_rows()


@dataclass
class Outcome:
    returncode: int | None
    stdout: str
    stderr: str
    before: dict
    after: dict
    timed_out: bool


def run_rows(rows: dict[str, Row], root: Path, files: dict[str, bytes], real_logs: dict[str, bytes],
             parallel: int) -> dict[str, Outcome]:
    """Run every row's command, ``parallel`` at a time, each in its own
    directory and session (RLIMIT_FSIZE set before exec; started from this one
    thread, so preexec_fn is safe). A command still running after
    ROW_TIMEOUT_S has its process group (the processes it started) killed."""
    pending, running, done = list(rows.items()), {}, {}
    while pending or running:
        while pending and len(running) < parallel:
            rid, case = pending.pop(0)
            cwd, logs = root / rid / "cwd", root / rid / "std"
            cwd.mkdir(parents=True)
            logs.mkdir()
            populate(cwd, list(case.args), files, real_logs)
            before = snapshot(cwd)
            out, err = (logs / "stdout").open("w+"), (logs / "stderr").open("w+")
            proc = subprocess.Popen([sys.executable, "-m", "fwuav_mj.cli", *case.args], cwd=cwd, env=cli_env(case.env),
                                    stdin=subprocess.DEVNULL, stdout=out, stderr=err, text=True,
                                    start_new_session=True, preexec_fn=_limit_file_size)
            running[rid] = (proc, out, err, cwd, before, time.monotonic())
        time.sleep(0.01)
        for rid, (proc, out, err, cwd, before, t0) in list(running.items()):
            timed_out = proc.poll() is None and time.monotonic() - t0 > ROW_TIMEOUT_S
            if timed_out:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
            if proc.poll() is None:
                continue
            out.seek(0)
            err.seek(0)
            done[rid] = Outcome(proc.returncode, out.read(), err.read(), before, snapshot(cwd), timed_out)
            out.close()
            err.close()
            del running[rid]
    return done


@pytest.fixture(scope="module")
def outcomes(request, tmp_path_factory, workspace_files, real_logs) -> dict[str, Outcome]:
    """The outcomes of the selected rows, run concurrently (one subprocess
    each, twice as many at a time as there are cores)."""
    rows = {item.callspec.id: item.callspec.params["case"] for item in request.session.items
            if getattr(item, "function", None) is test_bad_input}
    return run_rows(rows, tmp_path_factory.mktemp("rows"), workspace_files, real_logs,
                    parallel=2 * (os.cpu_count() or 1))


@pytest.mark.parametrize("case", ROWS)
def test_bad_input(case: Row, request, outcomes):
    r = outcomes[request.node.callspec.id]
    rc, stdout, stderr, expected = r.returncode, r.stdout, r.stderr, case.status
    shown = f"fwuav {' '.join(map(repr, case.args))}: exit {rc}\nstderr: {stderr[-2000:]}"
    assert not r.timed_out, f"still running after {ROW_TIMEOUT_S} s (killed)\n{shown}"
    assert rc == expected, shown
    assert "Traceback" not in stderr, shown
    assert len(stderr.splitlines()) <= 2, shown
    text = stderr if case.stream == "stderr" else stdout
    for word in case.expect:
        assert word in text, f"{word!r} not in {case.stream}\n{shown}\nstdout: {stdout[-1000:]}"
    changed = sorted(k for k, v in r.before.items() if r.after.get(k) != v)
    assert not changed, f"pre-existing files changed or removed: {changed}\n{shown}"
    new = sorted(set(r.after) - set(r.before) - set(case.creates))
    assert not new, f"new files: {new}\n{shown}"
    missing = [name for name in case.creates if name not in r.after]
    assert not missing, f"not written: {missing}\n{shown}"


def test_table_is_large():
    assert len(ROWS) >= 70


# -------------------------------------------------------- memory of dt 1e-9

MEMORY_LIMIT = 500 * 10 ** 6   # bytes

HELPER = f"""
import json, resource, subprocess, sys
resource.setrlimit(resource.RLIMIT_FSIZE, ({MEMORY_LIMIT}, {MEMORY_LIMIT}))
r = subprocess.run([sys.executable, '-m', 'fwuav_mj.cli', 'fly', '--dt', '1e-9'], stdout=subprocess.DEVNULL)
print(json.dumps(dict(rc=r.returncode, maxrss_kib=resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)))
"""


def test_fly_dt_1e9_refused_within_memory(tmp_path):
    """`fwuav fly --dt 1e-9` (20 s of trim-3hz: 2e10 steps) is refused before
    it allocates: exit 2, one line on stderr naming --dt and its range, and
    its process (with its log writer) peaks under 500 MB of resident
    memory. A fresh helper process runs it, so that RUSAGE_CHILDREN's
    ru_maxrss (KiB, the largest of the helper's waited-for descendants) is
    this run's alone. ru_maxrss does not count the pages of a memfd that are
    reserved but not mapped, so the helper also limits file sizes to the same
    500 MB (RLIMIT_FSIZE, which bounds a memfd too): a larger log arena is
    then an error, not the machine's memory filled."""
    r = subprocess.Popen([sys.executable, "-c", HELPER], cwd=tmp_path, env=cli_env(), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = r.communicate(timeout=ROW_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(r.pid, signal.SIGKILL)
        out, err = r.communicate()
        pytest.fail(f"fwuav fly --dt 1e-9 still running after {ROW_TIMEOUT_S} s (killed); stderr: {err[-500:]!r}")
    assert r.returncode == 0, err
    res = json.loads(out.strip().splitlines()[-1])
    shown = f"exit {res['rc']}, peak RSS {res['maxrss_kib'] / 1024:.0f} MiB, stderr: {err[-1500:]}"
    assert res["maxrss_kib"] * 1024 < MEMORY_LIMIT, shown
    assert res["rc"] == 2, shown
    assert "Traceback" not in err, shown
    assert len(err.splitlines()) == 1, shown
    assert "--dt" in err and "1e-05" in err, shown
    assert not any(tmp_path.rglob("*")), sorted(map(str, tmp_path.rglob("*")))


def test_replay_npz_writes_the_path_it_checked(tmp_path, real_logs):
    """`fwuav replay log.npz --npz log`: the output that was checked ('log',
    not the input 'log.npz') is the one written, or the command refuses
    with one line naming --npz; either way the input log is unchanged and no
    other file appears."""
    (tmp_path / "log.npz").write_bytes(real_logs["a.mcap"])
    before = snapshot(tmp_path)
    r = subprocess.run([sys.executable, "-m", "fwuav_mj.cli", "replay", "log.npz", "--npz", "log"], cwd=tmp_path,
                       env=cli_env(), capture_output=True, text=True, timeout=ROW_TIMEOUT_S)
    after = snapshot(tmp_path)
    assert "Traceback" not in r.stderr, r.stderr
    assert after["log.npz"] == before["log.npz"], "the input log was overwritten"
    if r.returncode == 2:
        assert "--npz" in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr
        assert set(after) == set(before)
    else:
        assert r.returncode == 0, r.stderr
        assert set(after) - set(before) == {"log"}, sorted(after)


def test_workspace_files_are_what_the_rows_need(workspace_files):
    """The unknown-key vehicle file is the shipped one plus the bogus line under [wing]."""
    unknown = workspace_files["unknown.toml"].decode()
    assert unknown.replace('bogus_key = { value = 1.0, unit = "1", source = "estimate: x" }\n', "") \
        == workspace_files["v.toml"].decode()
    assert "[wing]\nbogus_key" in unknown


SHIPPED_VEHICLE = Path(__file__).resolve().parents[2] / "models" / "cleo11" / "cleo11.toml"


@pytest.mark.parametrize("args", [
    ("fly", "--duration", "0.1", "--no-log", "--summary-json", "{v}"),
    ("fly", "--duration", "0.1", "--log", "{v}", "--force"),
    ("trim", "--freq", "3", "--json", "{v}"),
    ("bench", "--steps", "100", "--json", "{v}"),
    ("verify-rigid", "--duration", "0.1", "--json", "{v}"),
    ("sweep", "--freqs", "3", "--csv", "{v}"),
    ("forces", "--no-plots", "--json", "{v}"),
    ("inertia", "--json", "{v}"),
], ids=lambda a: "-".join(a[:1] + tuple(x for x in a if x.startswith("--") and x != "--force")))
def test_the_shipped_vehicle_file_is_never_an_output(args, tmp_path):
    """Without --vehicle, a command still reads the shipped vehicle file, so
    it may not write over it: exit 2, one line naming the option, and
    models/cleo11/cleo11.toml byte-identical."""
    before = SHIPPED_VEHICLE.read_bytes()
    cmd = [sys.executable, "-m", "fwuav_mj.cli", *(a.format(v=SHIPPED_VEHICLE) for a in args)]
    r = subprocess.run(cmd, cwd=tmp_path, env=cli_env(), capture_output=True, text=True, timeout=ROW_TIMEOUT_S)
    assert SHIPPED_VEHICLE.read_bytes() == before
    assert r.returncode == 2, r.stderr
    assert "also an input" in r.stderr and "Traceback" not in r.stderr and len(r.stderr.splitlines()) == 1
