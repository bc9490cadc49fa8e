"""Write a free-flight run to MCAP (DESIGN.md section 9).

One file per run: the resolved configuration and versions as metadata at the
start, the compiled MJCF and the vehicle file as attachments, then time
series on named topics, and at the end the status and summary as metadata.

Topics (protobuf): /state, /wings, /wings/strips, /tail with the project's
own messages (fwuav_mj.log_schema); /tf (foxglove.FrameTransforms: world ->
fuselage -> wing_left, wing_right, tail) and /scene (one frame-locked
foxglove.SceneUpdate with the vehicle's geometry) for Foxglove's 3D panel.
Log time = simulated time (ns); message timestamps carry the same time.

Crash safety: rows are encoded in batches and sent to the sink at least
every ``flush_s`` of wall time, and the sink flushes (closes its chunk and
writes it) at least as often, so after a kill every chunk before the last
flush is readable. Ctrl-C and divergence end the file normally with their
status.
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import platform
import subprocess
import time
from pathlib import Path

import mujoco
import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap_protobuf.schema import build_file_descriptor_set

from fwuav_mj import __version__
from fwuav_mj import aero_kernel as K
from fwuav_mj.foxglove import scene_update
from fwuav_mj.frames import axis_angle_quats, quat_mul_batch, world_to_body_batch
from fwuav_mj.log_schema import MessageLayout, schema_data
from fwuav_mj.log_sink import McapSink, ProcessSink
from fwuav_mj.recorder import SLICES
from fwuav_mj.summary import derive

LIBRARY = f"fwuav-mj {__version__}"
TOPICS = {"/state": "State", "/wings": "Wings", "/wings/strips": "WingStrips", "/tail": "Tail",
          "/control": "Control"}
FOXGLOVE_TOPICS = {"/tf": FrameTransforms, "/scene": SceneUpdate}
CHILD_BODIES = ("wing_left", "wing_right", "tail")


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
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return Path(logs_dir) / f"{case or 'flight'}-{stamp}.mcap"


def _ns(t_s) -> np.ndarray:
    return np.round(np.asarray(t_s) * 1e9).astype(np.int64)


class FlightLogger:
    """Logs one Simulation run. Use ``sim.run(on_step=logger.on_step)`` then
    ``logger.finish(result)``; or ``with FlightLogger(...) as log:``.

    rate_hz: numbers (/state, /wings, /tail); strip_rate_hz: /wings/strips;
    rate_3d_hz: /tf. Each is rounded to a whole number of steps. background:
    write the MCAP file in a child process (fwuav_mj.log_sink); False writes
    it in this process.
    """

    def __init__(self, sim, path, rate_hz: float = 500.0, strip_rate_hz: float = 100.0,
                 rate_3d_hz: float = 60.0, flush_s: float = 1.0, extra_config: dict | None = None,
                 background: bool = True):
        self.sim = sim
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        dt = sim.config.dt_s
        self.every = max(1, int(round(1.0 / (rate_hz * dt))))
        self.strip_every = max(1, int(round(1.0 / (strip_rate_hz * dt))))
        self.every_3d = max(1, int(round(1.0 / (rate_3d_hz * dt))))
        self.flush_s = flush_s
        m = sim.model
        n_st = sim.wing.n_stations
        self.layouts = {name: MessageLayout.build(name, nq=m.nq, strips=n_st) for name in TOPICS.values()}
        schemas = [(topic, f"fwuav.{msg}", schema_data()) for topic, msg in TOPICS.items()
                   if topic != "/control" or sim.controller is not None]
        schemas += [(topic, cls.DESCRIPTOR.full_name, build_file_descriptor_set(cls).SerializeToString())
                    for topic, cls in FOXGLOVE_TOPICS.items()]
        sink_cls = ProcessSink if background else McapSink
        self.sink = sink_cls(str(self.path), LIBRARY, schemas, flush_s)
        self._write_start_metadata(extra_config or {})
        self._write_scene()
        self._strips = np.zeros((0, 4, n_st))
        self._strip_rows: list[int] = []
        self._next_row = 0
        # Batches go to the sink every send_s of wall time (the sink closes a
        # chunk at least every flush_s); small batches let a background sink
        # write while the simulation runs.
        self.send_s = min(0.05, flush_s)
        self._rho = sim.vehicle.environment.air_density_kgpm3
        self._last_send = time.perf_counter()
        self.finished = False
        self.write_time_s = 0.0  # wall time spent encoding and writing
        self._child_ids = [m.body(n).id if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) >= 0 else -1
                           for n in CHILD_BODIES]

    # -- start ----------------------------------------------------------------
    def _write_start_metadata(self, extra: dict) -> None:
        sim = self.sim
        v = sim.vehicle
        params = {k: {"value": p.value, "unit": p.unit, "source": p.source, "bounds": p.bounds}
                  for k, p in v.params.items()}
        repo = Path(__file__).resolve().parent.parent
        start = dict(
            start_time_utc=_dt.datetime.now(_dt.timezone.utc).isoformat(),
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
        self.sink.attachment("cleo11_compiled.xml", "application/xml", sim.spec.to_xml().encode(), now)
        # The XML rounds numbers to 6 digits; the binary model is the flown one exactly.
        mjb = np.empty(mujoco.mj_sizeModel(sim.model), dtype=np.uint8)
        mujoco.mj_saveModel(sim.model, None, mjb)
        self.sink.attachment("cleo11_compiled.mjb", "application/octet-stream", mjb.tobytes(), now)
        self.sink.attachment(Path(v.path).name, "application/toml", Path(v.path).read_bytes(), now)

    def _write_scene(self) -> None:
        self.sink.messages("/scene", [0], [scene_update(self.sim.model).SerializeToString()])

    # -- per step -------------------------------------------------------------
    @property
    def step_stride(self) -> int:
        """Simulation.run calls on_step every this many steps."""
        return self.strip_every

    def on_step(self, sim) -> None:
        """Called on every strip sample (step_stride): keep the strips, and
        send the batch every send_s of wall time."""
        st = sim.callback.stations
        if len(self._strip_rows) == self._strips.shape[0]:
            grown = np.zeros((max(64, 2 * self._strips.shape[0]), 4, st.shape[1]))
            grown[: self._strips.shape[0]] = self._strips
            self._strips = grown
        row = self._strips[len(self._strip_rows)]
        np.multiply(st[K.S_V], st[K.S_GAMMA], out=row[0])
        row[0] *= self._rho
        row[1] = st[K.S_AE]
        row[2] = st[K.S_GAMMA]
        row[3] = st[K.S_TWIST]
        self._strip_rows.append(sim.recorder.count - 1)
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
        rec = self.sim.recorder
        end = rec.count
        start = self._next_row
        if end <= start:
            return
        rows = np.arange(start, end)
        self._next_row = end
        num = rows[rows % self.every == 0]
        if num.size:
            self._write_numbers(rec.data[num])
        tf = rows[rows % self.every_3d == 0]
        if tf.size:
            self._write_tf(rec.data[tf])
        if self._strip_rows:
            n = len(self._strip_rows)
            self._write_strips(rec.data[self._strip_rows], self._strips[:n])
            self._strip_rows = []

    def _add(self, topic: str, t_ns: np.ndarray, payload: np.ndarray) -> None:
        self.sink.messages(topic, t_ns, payload)

    def _write_numbers(self, raw: np.ndarray) -> None:
        sim = self.sim
        cols = numbers_from_rows(raw, sim)
        t_ns = _ns(raw[:, 0])
        for topic, name in (("/state", "State"), ("/wings", "Wings"), ("/tail", "Tail"), ("/control", "Control")):
            if (name == "Tail" and not sim.has_tail) or (name == "Control" and sim.controller is None):
                continue
            self._add(topic, t_ns, self.layouts[name].encode(cols[name]))

    def _write_strips(self, raw: np.ndarray, strips: np.ndarray) -> None:
        cols = dict(t_s=raw[:, 0], lift_per_span_Npm=strips[:, 0], alpha_e_rad=strips[:, 1],
                    gamma_m2ps=strips[:, 2], twist_rad=strips[:, 3])
        self._add("/wings/strips", _ns(raw[:, 0]), self.layouts["WingStrips"].encode(cols))

    def _write_tf(self, raw: np.ndarray) -> None:
        m = self.sim.model
        qpos = qpos_from_rows(raw, self.sim)
        frames = [("world", "fuselage", raw[:, SLICES["fus_pos_w_m"]], raw[:, SLICES["quat_wxyz"]])]
        for name, b in zip(CHILD_BODIES, self._child_ids):
            if b < 0:
                continue
            j = m.body_jntadr[b]
            if j < 0:   # welded (the rigid model's tail)
                rot = np.broadcast_to(m.body_quat[b], (raw.shape[0], 4))
            else:
                rot = quat_mul_batch(m.body_quat[b], axis_angle_quats(m.jnt_axis[j], qpos[:, m.jnt_qposadr[j]]))
            frames.append(("fuselage", name, np.broadcast_to(m.body_pos[b], (raw.shape[0], 3)), rot))
        # The sink builds the protobuf messages (in the writer process).
        self.sink.transforms("/tf", _ns(raw[:, 0]), [(p, c, np.ascontiguousarray(x), np.ascontiguousarray(q))
                                                      for p, c, x, q in frames])

    # -- end ------------------------------------------------------------------
    def finish(self, result=None, status: str | None = None, message: str = "") -> None:
        """Write the rest, the end metadata (status, summary) and the index."""
        if self.finished:
            return
        t0 = time.perf_counter()
        self._write_pending()
        summary = result.summary() if result is not None else {}
        status = status or summary.get("status") or "unknown"
        self.sink.metadata("run_end", dict(
            end_time_utc=_dt.datetime.now(_dt.timezone.utc).isoformat(), status=str(status),
            message=str(message or summary.get("message", "")), summary=json.dumps(summary)))
        self.sink.finish()
        self.finished = True
        self.write_time_s += time.perf_counter() - t0

    def abort(self, message: str) -> None:
        """End the file after an error inside the run (status 'error')."""
        if not self.finished:
            self.finish(status="error", message=message)


def _qpos_names(model) -> list[str]:
    names = [""] * model.nq
    for j in range(model.njnt):
        adr = model.jnt_qposadr[j]
        name = model.joint(j).name
        width = {mujoco.mjtJoint.mjJNT_FREE: 7, mujoco.mjtJoint.mjJNT_BALL: 4}.get(model.jnt_type[j], 1)
        for k in range(width):
            names[adr + k] = f"{name}[{k}]" if width > 1 else name
    return names


def qpos_from_rows(raw: np.ndarray, sim) -> np.ndarray:
    """The model's qpos (n, nq) at recorder rows (n, WIDTH): free joint, hinges."""
    qpos = np.zeros((raw.shape[0], sim.model.nq))
    free = sim._free_qpos
    qpos[:, free:free + 3] = raw[:, SLICES["fus_pos_w_m"]]
    qpos[:, free + 3:free + 7] = raw[:, SLICES["quat_wxyz"]]
    qpos[:, sim._flap_qpos] = raw[:, SLICES["flap_angle_rad"]]
    if sim._tail_qpos is not None:
        qpos[:, sim._tail_qpos] = raw[:, SLICES["tail_joint_rad"]][:, 0]
    return qpos


def numbers_from_rows(raw: np.ndarray, sim) -> dict:
    """Columns of the State, Wings and Tail messages for recorder rows (n, WIDTH)."""
    n = raw.shape[0]
    col = lambda name: raw[:, SLICES[name]]
    dv = derive(raw)
    R = dv["R_b_to_w"]
    to_b = lambda v_w: world_to_body_batch(R, v_w)
    com = col("com_w_m")
    wr = col("wrench_w").reshape(n, 4, 9)
    f = wr[:, :, 0:3]
    moment_about_com = wr[:, :, 3:6] + np.cross(wr[:, :, 6:9] - com[:, None, :], f)
    weight = sim.vehicle.total_mass_kg * sim.model.opt.gravity
    total_f_w = f.sum(axis=1) + weight[None, :]
    deg = np.degrees
    sc = col("aero_scalars")
    qpos = qpos_from_rows(raw, sim)
    act = col("actuator_force")
    state = dict(
        t_s=raw[:, 0], position_w_m=com, quat_wxyz=col("quat_wxyz"),
        euler_deg=deg(np.stack([dv["roll_rad"], dv["pitch_rad"], dv["yaw_rad"]], axis=1)),
        vel_w_mps=col("com_vel_w_mps"), vel_b_mps=dv["vel_b_mps"], omega_b_radps=col("omega_b_radps"),
        airspeed_mps=dv["airspeed_mps"], aoa_deg=deg(dv["aoa_rad"]), sideslip_deg=deg(dv["sideslip_rad"]),
        flight_path_deg=deg(dv["flight_path_rad"]), altitude_m=com[:, 2], climb_rate_mps=col("com_vel_w_mps")[:, 2],
        force_b_N=to_b(total_f_w), moment_b_Nm=to_b(moment_about_com.sum(axis=1)),
        fuselage_position_w_m=col("fus_pos_w_m"), qpos=qpos)
    if sim.rigid:
        # No servos in the thesis model: the drive torque the flap law needs,
        # I_hinge phi_ddot - M_aero (as aero.held_fixed estimates it).
        w = sim.vehicle.wing
        i_hinge = w.mass_kg * w.radius_of_gyration_m ** 2
        torque = i_hinge * sc[:, K.C_PHI_DDOT][:, None] - sc[:, [K.C_HINGE_L, K.C_HINGE_R]]
    else:
        torque = np.stack([act[:, 0] + act[:, 1], act[:, 2] + act[:, 3]], axis=1)
    rate = col("flap_rate_radps") if not sim.rigid else np.repeat(sc[:, K.C_PHI_DOT][:, None], 2, axis=1)
    wings = dict(
        t_s=raw[:, 0], phi_rad=sc[:, K.C_PHI], phi_dot_radps=sc[:, K.C_PHI_DOT],
        phi_ddot_radps2=sc[:, K.C_PHI_DDOT], downstroke_weight=sc[:, K.C_W_DOWN],
        flap_angle_rad=col("flap_angle_rad"), flap_rate_radps=rate,
        force_left_b_N=to_b(f[:, K.W_WING_L]), moment_left_b_Nm=to_b(moment_about_com[:, K.W_WING_L]),
        force_right_b_N=to_b(f[:, K.W_WING_R]), moment_right_b_Nm=to_b(moment_about_com[:, K.W_WING_R]),
        actuator_torque_Nm=torque, actuator_power_W=torque * rate, power_W=(torque * rate).sum(axis=1))
    ctl = col("control")
    tail = dict(
        t_s=raw[:, 0], angle_deg=deg(sc[:, K.C_TAIL_ANGLE]), joint_angle_deg=deg(col("tail_joint_rad")),
        lift_N=sc[:, K.C_TAIL_LIFT], moment_Nm=-to_b(moment_about_com[:, K.W_TAIL])[:, 1],
        speed_mps=sc[:, K.C_TAIL_SPEED], force_b_N=to_b(f[:, K.W_TAIL]),
        command_deg=deg(ctl[:, 3]) if sim.controller is not None else deg(col("tail_joint_rad")),
        actuator_torque_Nm=act[:, 4])
    control = dict(t_s=raw[:, 0], altitude_ref_m=ctl[:, 0], altitude_error_m=ctl[:, 1],
                   pitch_cmd_deg=deg(ctl[:, 2]), tail_cmd_deg=deg(ctl[:, 3]), altitude_integral_m_s=ctl[:, 4])
    return dict(State=state, Wings=wings, Tail=tail, Control=control)
