"""Write a free-flight run to MCAP (docs/logs.md).

One file per run: the resolved configuration and versions as metadata at the
start, the compiled MJCF and the vehicle file as attachments, then time
series on named topics, and at the end the status and summary as metadata.

Topics (protobuf): /state, /wings, /wings/strips, /tail with the project's
own messages (fwuav_mj.logs.schema); /tf (foxglove.FrameTransforms: world ->
fuselage -> wing_left, wing_right, tail) and /scene (one frame-locked
foxglove.SceneUpdate with the vehicle's geometry) for Foxglove's 3D panel.
Log time = simulated time (ns); message timestamps carry the same time.

The run records into memory the writer process shares
(fwuav_mj.logs.buffers); the logger tells the sink which rows are new.

Crash safety: new rows are handed to the sink in batches at least every
``flush_s`` of wall time, and the sink flushes (closes its chunk and
writes it) at least as often, so after a kill every chunk before the last
flush is readable. Ctrl-C and divergence end the file normally with their
status.
"""
from __future__ import annotations

import datetime as _dt
import functools
import json
import os
import platform
import subprocess
import time
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap_protobuf.schema import build_file_descriptor_set

from fwuav_mj import __version__
from fwuav_mj.errors import InputError
from fwuav_mj.logs.buffers import RunBuffers
from fwuav_mj.logs.encode import LogContext
from fwuav_mj.logs.foxglove import scene_update
from fwuav_mj.logs.schema import schema_data
from fwuav_mj.logs.sink import McapSink, ProcessSink
from fwuav_mj.outputs import create_exclusive
from fwuav_mj.sim import layout as L
from fwuav_mj.sim import recorder as recording
from fwuav_mj.sim.memory import run_bytes
from fwuav_mj.sim.observer import CHUNK_STEPS
from fwuav_mj.sim.recorder import WIDTH

if TYPE_CHECKING:
    from fwuav_mj.sim.result import FlightResult
    from fwuav_mj.sim.simulation import Simulation

LIBRARY = f"fwuav-mj {__version__}"
TOPICS = {"/state": "State", "/wings": "Wings", "/wings/strips": "WingStrips", "/tail": "Tail",
          "/control": "Control", "/wind": "Wind"}
FOXGLOVE_TOPICS = {"/tf": FrameTransforms, "/scene": SceneUpdate}


@functools.cache
def git_commit(path: Path) -> str | None:
    """The repository's HEAD commit (with '-dirty' if modified), or None."""
    try:
        out = subprocess.run(["git", "-C", str(path), "rev-parse", "HEAD"], capture_output=True, text=True,
                             timeout=5)
        if out.returncode != 0:
            return None
        dirty = subprocess.run(["git", "-C", str(path), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return out.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None


def versions() -> dict:
    import mcap
    import numba
    return {"fwuav-mj": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__,
            "mcap": getattr(mcap, "__version__", "unknown"), "numba": numba.__version__,
            "python": platform.python_version()}


def default_log_path(case: str | None, logs_dir: str | Path = "logs") -> Path:
    """A log name no other run uses: ``<logs_dir>/<case>-<UTC time to the
    microsecond>Z-<pid>.mcap`` (not created; FlightLogger creates its file
    exclusively)."""
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%S.%fZ")
    return Path(logs_dir) / f"{case or 'flight'}-{stamp}-{os.getpid()}.mcap"


def new_log_path(case: str | None, logs_dir: str | Path = "logs") -> Path:
    """A new, empty log file at default_log_path, created exclusively (a
    suffix is added in the unlikely case that the name is taken), so that two
    runs started at once never share a file."""
    base = default_log_path(case, logs_dir).with_suffix("")
    for k in range(1000):
        path = base.with_name(base.name + (f"-{k}" if k else "") + ".mcap")
        if path.exists():
            continue
        try:
            return create_exclusive(path, "log")
        except InputError:
            if not path.exists():
                raise
    raise InputError(f"log: no free file name beside {str(base)!r}")


def _next_multiple(n: int, k: int) -> int:
    return -(-n // k) * k


def steps_per_sample(rate_hz: float, dt_s: float) -> int:
    """Steps between two samples at rate_hz (a whole number, at least one)."""
    return max(1, int(round(1.0 / (rate_hz * dt_s))))


class FlightLogger:
    """Logs one Simulation run; a StepObserver. Use ``sim.run(observer=logger)``
    then ``logger.finish(result)``; or ``with FlightLogger(...) as log:`` (an
    exception in the block ends the file with status 'error').

    rate_hz: numbers (/state, /wings, /tail); strip_rate_hz: /wings/strips;
    rate_3d_hz: /tf. Each is rounded to a whole number of steps. background:
    write the MCAP file in a child process (fwuav_mj.logs.sink, POSIX only);
    False, or a system without descriptor passing, writes it in this process.
    """

    def __init__(self, sim: Simulation, path: str | Path | None, rate_hz: float = 500.0, strip_rate_hz: float = 100.0,
                 rate_3d_hz: float = 60.0, flush_s: float = 1.0, extra_config: dict | None = None,
                 background: bool = True, overwrite: bool = False):
        self.sim = sim
        # The file is created here, exclusively unless overwrite: a path that
        # cannot be written, or a log that exists, is refused before the run.
        self.path = (new_log_path(sim.config.case) if path is None
                     else create_exclusive(path, "log", overwrite=overwrite, inputs=[sim.vehicle.path]))
        dt = sim.config.dt_s
        self.every = steps_per_sample(rate_hz, dt)
        self.strip_every = steps_per_sample(strip_rate_hz, dt)
        self.every_3d = steps_per_sample(rate_3d_hz, dt)
        self.flush_s = flush_s
        schemas = [(topic, f"fwuav.{msg}", schema_data()) for topic, msg in TOPICS.items()
                   if topic != "/control" or sim.controller is not None]
        schemas += [(topic, cls.DESCRIPTOR.full_name, build_file_descriptor_set(cls).SerializeToString())
                    for topic, cls in FOXGLOVE_TOPICS.items()]
        sink_cls = ProcessSink if background and ProcessSink.supported() else McapSink
        self.context = LogContext.from_sim(sim)
        self.sink = None
        try:
            self.sink = sink_cls(str(self.path), LIBRARY, schemas, flush_s, self.context)
            self._write_start_metadata(extra_config or {})
            self._write_scene()
        except BaseException:
            # Nothing was logged: end the writer's file and remove the one made here.
            if self.sink is not None:
                try:
                    self.sink.finish()
                except Exception:
                    pass
            self.path.unlink(missing_ok=True)
            raise
        self.buffers: RunBuffers | None = None   # made when the run starts (recorder_rows)
        self._sent_strips = 0   # samples handed to the sink (the native callback counts those taken)
        self._next_row = 0
        # Batches go to the sink every send_s of wall time (the sink closes a
        # chunk at least every flush_s); small batches let a background sink
        # write while the simulation runs.
        self.send_s = min(0.02, flush_s)
        self._last_send = time.perf_counter()
        self.finished = False
        self.write_time_s = 0.0  # wall time spent encoding and writing

    def __enter__(self) -> FlightLogger:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> bool:
        if exc is not None:
            self.abort(f"run failed: {exc_type.__name__}: {exc}")
        else:
            self.finish()
        return False

    # -- start ----------------------------------------------------------------
    def _write_start_metadata(self, extra: dict) -> None:
        sim = self.sim
        v = sim.vehicle
        params = {k: {"value": p.value, "unit": p.unit, "source": p.source, "bounds": p.bounds}
                  for k, p in v.params.items()}
        repo = Path(__file__).resolve().parent.parent
        start = dict(
            start_time_utc=_dt.datetime.now(_dt.UTC).isoformat(),
            case=str(sim.config.case),
            config=json.dumps(sim.config.to_dict()),
            overrides=json.dumps(extra.get("overrides", {})),
            vehicle_file=str(v.path),
            vehicle_parameters=json.dumps(params),
            integrator=mujoco.mjtIntegrator(sim.model.opt.integrator).name,
            timestep_s=repr(sim.model.opt.timestep),
            git_commit=str(git_commit(repo)),
            log_rates_hz=json.dumps(dict(numbers=1.0 / (self.every * sim.config.dt_s),
                                         strips=1.0 / (self.strip_every * sim.config.dt_s),
                                         tf=1.0 / (self.every_3d * sim.config.dt_s))),
            strips_y_m=json.dumps(sim.wing.line.y_m.tolist()),
            qpos_names=json.dumps(_qpos_names(sim.model)),
            **{f"version_{k}": val for k, val in versions().items()},
        )
        self.sink.metadata("run_start", start)
        now = time.time_ns()
        self.sink.attachment("cleo11_compiled.xml", "application/xml", sim.model_xml().encode(), now)
        # The XML rounds numbers to 6 digits; the binary model is the flown one exactly.
        mjb = np.empty(mujoco.mj_sizeModel(sim.model), dtype=np.uint8)
        mujoco.mj_saveModel(sim.model, None, mjb)
        self.sink.attachment("cleo11_compiled.mjb", "application/octet-stream", mjb.tobytes(), now)
        self.sink.attachment(Path(v.path).name, "application/toml", Path(v.path).read_bytes(), now)

    def _write_scene(self) -> None:
        self.sink.messages("/scene", [0], [scene_update(self.sim.model).SerializeToString()])

    # -- per step -------------------------------------------------------------
    @property
    def stride(self) -> int:
        """Steps between on_step calls: the flight records rows and strip
        samples natively, so the logger only hands its batch on (as often as
        a flight without an observer returns to Python)."""
        return CHUNK_STEPS

    @staticmethod
    def strip_samples(n_rows: int, strip_every: int) -> int:
        """Strip samples in a run of n_rows rows."""
        return (n_rows - 1) // strip_every + 1

    def memory_bytes(self, n_rows: int) -> int:
        """The strip samples' memory of a run of n_rows rows, bytes (the rows
        themselves are the run's recorder, counted by the Simulation)."""
        return run_bytes(0, self.strip_samples(n_rows, self.strip_every), self.sim.wing.n_stations)

    @classmethod
    def memory_for(cls, sim: Simulation, strip_rate_hz: float) -> int:
        """What logging a run of ``sim`` at strip_rate_hz adds, bytes (before a logger exists)."""
        every = steps_per_sample(strip_rate_hz, sim.config.dt_s)
        return run_bytes(0, cls.strip_samples(sim.steps() + 1, every), sim.wing.n_stations)

    def recorder_rows(self, n_rows: int) -> np.ndarray:
        """Simulation.run records its n_rows rows here: shared memory the
        writer process encodes from (one run per logger)."""
        if self.buffers is not None:
            raise RuntimeError("a FlightLogger logs one run; make a new one for the next")
        n_rows = self.segment_rows(n_rows)
        n_samples = self.strip_samples(n_rows, self.strip_every)
        self.buffers = RunBuffers.create(n_rows, WIDTH, n_samples, self.sim.wing.n_stations, L.N_STRIP_LOG)
        self.sink.attach_buffers(self.buffers)
        return self.buffers.rows

    def segment_rows(self, n_rows: int) -> int:
        """Rows of the shared buffer: the whole run, or for a long run a
        segment of fwuav_mj.sim.recorder.SEGMENT_ROWS (samples are taken at
        the run's row indices, so a segment may end anywhere)."""
        return recording.segment_rows(n_rows)

    def segment_end(self, sim: Simulation) -> None:
        """The recorder is full: write its rows, wait until the writer has
        encoded them, and start the next segment at row 0."""
        self._write_pending()
        self.sink.sync()
        self._next_row = self._sent_strips = 0

    def strip_buffers(self) -> tuple[np.ndarray, np.ndarray]:
        """The /wings/strips samples' shared memory, which the flight's native
        callback fills every ``strip_every`` rows (StepObserver)."""
        if self.buffers is None:
            raise RuntimeError("FlightLogger.strip_buffers before recorder_rows (Simulation.run calls them)")
        return self.buffers.strips, self.buffers.strip_t_s

    def on_step(self, sim: Simulation) -> None:
        """Called every ``stride`` steps: send the rows and strip samples the
        native callback took since the last batch, every send_s of wall time."""
        if self.buffers is None:
            raise RuntimeError("FlightLogger.on_step outside Simulation.run(observer=logger)")
        if time.perf_counter() - self._last_send >= self.send_s:
            t0 = time.perf_counter()
            self._write_pending()
            self._last_send = time.perf_counter()
            self.write_time_s += self._last_send - t0

    def flush(self) -> None:
        """Write every recorded row not yet written, then close the chunk."""
        t0 = time.perf_counter()
        self._write_pending()
        self.sink.flush()
        self._last_send = time.perf_counter()
        self.write_time_s += self._last_send - t0

    def _write_pending(self) -> None:
        """Tell the sink of every recorded row and strip sample not yet sent;
        it encodes them from the shared buffers."""
        if self.buffers is None:
            return
        rec = self.sim.recorder
        taken = self.sim.flight.strip_samples      # by the native callback, in this segment
        end, start = rec.count, self._next_row
        if end <= start:
            return
        # The first row at or after start whose run index (first_row + row) is a sample.
        first_num = _next_multiple(rec.first_row + start, self.every) - rec.first_row
        first_tf = _next_multiple(rec.first_row + start, self.every_3d) - rec.first_row
        strips = (self._sent_strips, taken)
        # Marked sent first: an interrupt in the send must not send them twice.
        self._next_row, self._sent_strips = end, taken
        self.sink.batch((first_num, end, self.every), (first_tf, end, self.every_3d), strips)

    # -- end ------------------------------------------------------------------
    def finish(self, result: FlightResult | None = None, status: str | None = None, message: str = "") -> None:
        """Write the rest, the end metadata (status, summary) and the index.

        Raises fwuav_mj.logs.sink.LogWriteError if the writer process died or
        stopped answering (the file is then incomplete), and RuntimeError if
        ``result`` has rows but the run was not given ``observer=logger`` (after
        ending the file with status 'error')."""
        if self.finished:
            return
        t0 = time.perf_counter()
        finished_ok = False
        not_logged = self.buffers is None and result is not None and len(result.t_s) > 0
        try:
            self._write_pending()
            summary = result.summary.to_dict() if result is not None else {}
            status = status or summary.get("status") or "unknown"
            if not_logged:
                status, message = "error", "the run was not given observer=logger: no samples were logged"
            self.sink.metadata("run_end", dict(
                end_time_utc=_dt.datetime.now(_dt.UTC).isoformat(), status=str(status),
                message=str(message or summary.get("message", "")), summary=json.dumps(summary)))
            self.sink.finish()
            finished_ok = True
        finally:
            self.finished = True
            if self.buffers is not None:
                # Reused only once the writer has finished with it.
                self.buffers.release(reuse=finished_ok)
            self.write_time_s += time.perf_counter() - t0
        if not_logged:
            raise RuntimeError(f"log {self.path}: {message}")

    def abort(self, message: str) -> None:
        """End the file after an error inside the run (status 'error')."""
        if not self.finished:
            self.finish(status="error", message=message)


def _qpos_names(model: mujoco.MjModel) -> list[str]:
    names = [""] * model.nq
    for j in range(model.njnt):
        adr = model.jnt_qposadr[j]
        name = model.joint(j).name
        width = {mujoco.mjtJoint.mjJNT_FREE: 7, mujoco.mjtJoint.mjJNT_BALL: 4}.get(model.jnt_type[j], 1)
        for k in range(width):
            names[adr + k] = f"{name}[{k}]" if width > 1 else name
    return names
