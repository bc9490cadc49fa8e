"""Headless free flight of the vehicle in MuJoCo.

:class:`Simulation` builds the model from the vehicle file, sets the initial
state of a case (airspeed V0, angle of attack alpha0, pitch theta0 = alpha0
unless given, altitude), drives both flap servos with phi_w(t) and
phi_w_dot(t) of eq 3.1, holds the tail at its setting angle, installs the
aero passive callback for the run and removes it afterwards (also on error).
"""
from __future__ import annotations

import dataclasses
import math
import signal
import sys
import threading
import time as _time
from dataclasses import dataclass

import mujoco
import numpy as np

from fwuav_mj.errors import InputError, check_range
from aero.kinematics import flap_state
from fwuav_mj.vehicle.aero_model import wing_pair
from fwuav_mj.sim.callback import AeroCallback
from fwuav_mj.sim.frames import pitch_from_quat, quat_from_euler
from fwuav_mj.sim.model import ModelOptions, build_spec
from fwuav_mj.sim.recorder import Recorder
from fwuav_mj.sim.result import FlightResult

MAX_DT_S = 0.01
# implicitfast: the servos' damping implicit, one aero evaluation a step (default).
# rk4: fourth order, four aero evaluations a step, for accuracy checks.
# RK4 treats the servos' damping explicitly: the fuselage rolling against
# both flap servos (roll inertia ~3e-4 kg m^2, 2 x 1.2 N m s/rad) decays at
# ~7600 /s, stable for dt < 2.8 / 7600 s.
RK4_MAX_DT_S = 2.5e-4
INTEGRATORS = {"implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST, "rk4": mujoco.mjtIntegrator.mjINT_RK4}
STATUS_OK, STATUS_DIVERGED, STATUS_GROUND, STATUS_INTERRUPTED = "ok", "diverged", "ground", "interrupted"
# A run is declared diverged beyond these (Cleo 1.1 cannot get there in flight).
DIVERGED_RATE_RADPS = 60.0
DIVERGED_SPEED_MPS = 60.0
_BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                 mujoco.mjtWarning.mjWARN_BADQVEL)


@dataclass(frozen=True)
class FlightConfig:
    """Everything that defines a free-flight run. Units: SI, angles in deg.

    pitch_deg None: theta0 = alpha0 (thesis). tail_pitch_deg None: the
    vehicle file's tail setting. strips None: the vehicle file's count.
    """
    case: str | None
    freq_hz: float
    speed_mps: float
    aoa_deg: float
    duration_s: float
    with_tail: bool = True
    pitch_deg: float | None = None
    tail_pitch_deg: float | None = None
    dt_s: float = 1e-3
    strips: int | None = None
    aero: bool = True
    gravity: bool = True
    altitude_m: float = 100.0
    window_cycles: int = 5
    integrator: str = "implicitfast"
    inertia: str = "multibody"          # or "rigid": the thesis' one-body model
    pitch_damping_eq517: bool = False   # rigid only: eq 5.17's -q_dot I_yy
    pitch_rate_damping_nms: float = 0.0  # section 5.1.3's damping, as -c q (N m s/rad)
    hold_altitude_m: float | None = None  # altitude hold through the tail (fwuav_mj.sim.control)

    def __post_init__(self):
        check_range("freq", self.freq_hz, 0.0, 50.0, "Hz", low_open=True)
        check_range("speed", self.speed_mps, 0.0, 100.0, "m/s")
        check_range("aoa", self.aoa_deg, -90.0, 90.0, "deg")
        check_range("duration", self.duration_s, 0.0, 3600.0, "s", low_open=True)
        check_range("dt", self.dt_s, 0.0, MAX_DT_S, "s", low_open=True)
        check_range("altitude", self.altitude_m, 0.0, 1e5, "m", low_open=True)
        if self.pitch_deg is not None:
            check_range("pitch", self.pitch_deg, -90.0, 90.0, "deg")
        if self.tail_pitch_deg is not None:
            check_range("tail-pitch", self.tail_pitch_deg, -45.0, 45.0, "deg")
        if self.strips is not None:
            check_range("strips", self.strips, 4, 2000)
        if self.integrator not in INTEGRATORS:
            raise InputError(f"integrator: must be one of {', '.join(INTEGRATORS)}, got {self.integrator!r}")
        if self.inertia not in ("multibody", "rigid"):
            raise InputError(f"inertia: must be multibody or rigid, got {self.inertia!r}")
        if self.hold_altitude_m is not None:
            check_range("hold-altitude", self.hold_altitude_m, 0.0, 1e5, "m", low_open=True)
            if not self.with_tail or self.inertia == "rigid":
                raise InputError("hold-altitude: needs the tail servo (a tailed multibody case)")
        if self.pitch_damping_eq517 and self.inertia != "rigid":
            raise InputError("pitch-damping: eq 5.17 belongs to the rigid model (--inertia rigid)")
        check_range("pitch-rate-damping", self.pitch_rate_damping_nms, 0.0, 10.0, "N m s/rad")
        if self.integrator == "rk4" and self.inertia == "multibody" and self.dt_s > RK4_MAX_DT_S:
            raise InputError(f"dt: must be <= {RK4_MAX_DT_S:g} s with --integrator rk4 (the fuselage's small "
                             f"roll inertia against the flap servos' damping is a stiff mode), got {self.dt_s:g}")

    @property
    def initial_pitch_deg(self) -> float:
        return self.aoa_deg if self.pitch_deg is None else self.pitch_deg

    @classmethod
    def from_case(cls, vehicle, case: str, **overrides) -> "FlightConfig":
        """The vehicle file's case with overrides (None values are ignored)."""
        flight_cases = {k: c for k, c in vehicle.cases.items() if k != "forces"}
        if case not in flight_cases:
            raise InputError(f"case: unknown case {case!r} (choose from {', '.join(flight_cases)})")
        c = flight_cases[case]
        base = dict(case=case, freq_hz=c.freq_hz, speed_mps=c.speed_mps, aoa_deg=c.aoa_deg,
                    duration_s=c.duration_s, with_tail=c.tail, pitch_deg=c.pitch_deg)
        base.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**base)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


class Simulation:
    """A free-flight run of one vehicle (see module docstring).

    Use as ``with Simulation(vehicle, config) as sim: result = sim.run()``, or
    call ``run()`` directly (it installs and removes the callback itself).
    """

    def __init__(self, vehicle, config: FlightConfig):
        self.vehicle, self.config = vehicle, config
        # The scene (floor, light, sky; no contacts) so the logged MJCF renders as it is.
        self.rigid = config.inertia == "rigid"
        self.spec = build_spec(vehicle, ModelOptions(timestep_s=config.dt_s, with_tail=config.with_tail,
                                                     scene=True, inertia=config.inertia,
                                                     pitch_damping_eq517=config.pitch_damping_eq517))
        self.spec.option.integrator = INTEGRATORS[config.integrator]
        self.model = self.spec.compile()
        if not config.gravity:
            self.model.opt.gravity[:] = 0.0
        self.data = mujoco.MjData(self.model)
        self.wing = wing_pair(vehicle, config.freq_hz, config.strips)
        self.kin = self.wing.kinematics
        self.callback = AeroCallback(
            self.model, self.data, self.wing, vehicle, apply=config.aero, rigid=self.rigid,
            pitch_rate_damping_nms=config.pitch_rate_damping_nms,
            eq517_extra_iyy_kgm2=vehicle.vehicle.inertia_yy_kgm2 if config.pitch_damping_eq517 else 0.0)
        m = self.model
        self.fuselage_id = m.body("fuselage").id
        self._free_qpos = m.joint("root").qposadr[0]
        self._free_qvel = m.joint("root").dofadr[0]
        self._flap_qpos = np.array([m.joint("flap_left").qposadr[0], m.joint("flap_right").qposadr[0]])
        self._flap_qvel = np.array([m.joint("flap_left").dofadr[0], m.joint("flap_right").dofadr[0]])
        self._act = {} if self.rigid else {
            n: m.actuator(n).id for n in ("flap_left", "flap_left_rate", "flap_right", "flap_right_rate")}
        self.has_tail = config.with_tail
        self._tail_qpos = self._tail_qvel = None   # no tail hinge: no tail, or welded (rigid)
        if self.has_tail and not self.rigid:
            self._tail_qpos = m.joint("tail_pitch").qposadr[0]
            self._tail_qvel = m.joint("tail_pitch").dofadr[0]
            self._act["tail_pitch"] = m.actuator("tail_pitch").id
        setting = config.tail_pitch_deg if config.tail_pitch_deg is not None else vehicle.tail.setting_deg
        self.tail_setting_rad = math.radians(setting)
        self.status = None
        self.message = ""
        self.recorder = None
        self._stop_request = None
        self.controller = None
        self.reset()

    # -- state -------------------------------------------------------------
    def reset(self) -> None:
        """Initial state of the config at t = 0 (top of the stroke)."""
        c, m, d = self.config, self.model, self.data
        mujoco.mj_resetData(m, d)
        alpha, theta = math.radians(c.aoa_deg), math.radians(c.initial_pitch_deg)
        gamma = theta - alpha
        d.qpos[self._free_qpos:self._free_qpos + 3] = (0.0, 0.0, c.altitude_m)
        d.qpos[self._free_qpos + 3:self._free_qpos + 7] = quat_from_euler(0.0, theta, 0.0)
        # Free joint: linear velocity in world axes, angular in body axes.
        d.qvel[self._free_qvel:self._free_qvel + 3] = c.speed_mps * np.array([math.cos(gamma), 0.0, math.sin(gamma)])
        phi, phi_dot, _ = self.kin.state(0.0)
        d.qpos[self._flap_qpos] = phi
        d.qvel[self._flap_qvel] = phi_dot
        if self._tail_qpos is not None:
            d.qpos[self._tail_qpos] = self.tail_setting_rad
        self._zero_internal_momentum()
        d.qvel[self._free_qvel:self._free_qvel + 3] += c.speed_mps * np.array([math.cos(gamma), 0.0,
                                                                              math.sin(gamma)])
        if c.hold_altitude_m is not None:
            from fwuav_mj.sim.control import AltitudeHold
            self.controller = AltitudeHold(c.hold_altitude_m, theta, self.tail_setting_rad, 1.0 / c.freq_hz)
        self._set_controls(0.0)
        mujoco.mj_forward(m, d)

    def control_terms(self):
        """(altitude_ref_m, altitude_error_m, pitch_cmd_rad, tail_cmd_rad, integral_m_s), or zeros."""
        return self.controller.terms if self.controller is not None else (0.0, 0.0, 0.0, 0.0, 0.0)

    def _control_row(self) -> np.ndarray:
        """control_terms() in a reused array (the recorder's row per step)."""
        if not hasattr(self, "_control_buf"):
            self._control_buf = np.zeros(5)
        if self.controller is not None:
            self._control_buf[:] = self.controller.terms
        return self._control_buf

    def _tail_command(self) -> float:
        """The tail setting now: fixed, or the altitude hold's command."""
        if self.controller is None:
            return self.tail_setting_rad
        d = self.data
        fid = self.fuselage_id
        return self.controller.update(self.config.dt_s, d.subtree_com[fid][2], d.subtree_linvel[fid][2],
                                      pitch_from_quat(d.xquat[fid]),
                                      -d.qvel[self._free_qvel + 4])

    def _zero_internal_momentum(self) -> None:
        """Free-joint velocity that cancels the flapping wings' momentum.

        With the wings at phi_w_dot(0), the fuselage gets the velocity for
        which the free dofs' generalized momentum M_ff v_f + M_fw v_w is zero:
        the whole vehicle then starts neither moving nor rotating, and the
        case's airspeed is added on top as a uniform translation.
        """
        m, d = self.model, self.data
        f = slice(self._free_qvel, self._free_qvel + 6)
        d.qvel[f] = 0.0
        mujoco.mj_forward(m, d)
        # MuJoCo's own products and Cholesky (deterministic C, not BLAS):
        # M_fw v_w = (M [0; v_w])_f, then M_ff v_f = -M_fw v_w.
        mv = np.zeros(m.nv)
        mujoco.mj_mulM(m, d, mv, d.qvel)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        chol = np.ascontiguousarray(M[f, f])
        mujoco.mju_cholFactor(chol, 0.0)
        v_f = np.zeros(6)
        mujoco.mju_cholSolve(v_f, chol, -mv[f])
        d.qvel[f] = v_f

    def _set_controls(self, t_s: float) -> None:
        phi, phi_dot, _ = flap_state(t_s, self.kin.a_array, self.kin.b_array, self.kin.omega_radps)
        if self.rigid:
            # The rigid model's wings are posed, not driven (drawing and logs
            # only: the aero kernel takes phi_w(t) itself).
            self.data.qpos[self._flap_qpos] = phi
            self.data.qvel[self._flap_qvel] = phi_dot
            return
        ctrl, a = self.data.ctrl, self._act
        ctrl[a["flap_left"]] = ctrl[a["flap_right"]] = phi
        ctrl[a["flap_left_rate"]] = ctrl[a["flap_right_rate"]] = phi_dot
        if self._tail_qpos is not None:
            ctrl[a["tail_pitch"]] = self._tail_command()

    def com_position_w(self) -> np.ndarray:
        """Whole-vehicle centre of mass, world, m (current forward pass)."""
        return self.data.subtree_com[self.fuselage_id].copy()

    def model_xml(self) -> str:
        """The compiled model as MJCF text (computed once: the spec is fixed)."""
        if getattr(self, "_model_xml", None) is None:
            self._model_xml = self.spec.to_xml()
        return self._model_xml

    def advance(self, n_steps: int) -> None:
        """Step n_steps without recording (the callback must be installed).

        Same stepping as run(): controls at each step's time, mj_step1/2
        (or mj_forward + mj_step for RK4). Used by the trim solver.
        """
        for _ in range(n_steps):
            self._begin_step()
            self._end_step()

    def _begin_step(self) -> None:
        """Positions, velocities and the passive (aero) callback at d.time, and
        the subtree velocities the records and the altitude hold read."""
        m, d = self.model, self.data
        if self.config.integrator != "rk4":
            mujoco.mj_step1(m, d)
        else:
            mujoco.mj_forward(m, d)    # RK4 cannot split: evaluate now, step whole below
        mujoco.mj_subtreeVel(m, d)

    def _end_step(self) -> None:
        """Controls at d.time, then actuation, acceleration and integration."""
        m, d = self.model, self.data
        self._set_controls(d.time)
        if self.config.integrator != "rk4":
            mujoco.mj_step2(m, d)
        else:
            mujoco.mj_step(m, d)

    # -- running -------------------------------------------------------------
    def __enter__(self):
        self.callback.install()
        return self

    def __exit__(self, *exc):
        self.callback.remove()
        return False

    def run(self, progress: bool | None = None, on_step=None) -> FlightResult:
        """Fly the configured duration; returns the recorded FlightResult.

        progress: show a progress bar (default: when stderr is a terminal).
        on_step(sim): called after a step's forward pass and its row in
        ``sim.recorder``, every ``on_step.__self__.step_stride`` steps when
        it is a bound method of an object with that attribute (a logger),
        else every step. If that object has ``recorder_rows(n_rows)``, the
        run records into the array it returns (a logger's shared memory,
        which the process's next logged run reuses: the returned
        FlightResult holds a copy, ``sim.recorder`` only until then).
        """
        own_callback = not self.callback.installed
        if own_callback:
            self.callback.install()
        self._stop_request = None
        handlers = self._catch_signals()
        try:
            return self._run(progress, on_step)
        finally:
            for sig, old in handlers.items():
                signal.signal(sig, old)
            if own_callback:
                self.callback.remove()

    def _catch_signals(self) -> dict:
        """Ctrl-C and SIGTERM end the run cleanly at the next step check
        (status 'interrupted'), never in the middle of a log write."""
        if threading.current_thread() is not threading.main_thread():
            return {}
        old = {}

        def request_stop(signum, frame):
            if self._stop_request is not None and signum == signal.SIGINT:
                raise KeyboardInterrupt  # a second Ctrl-C: stop now
            self._stop_request = signal.Signals(signum).name

        for sig in (signal.SIGINT, signal.SIGTERM):
            old[sig] = signal.signal(sig, request_stop)
        return old

    def _run(self, progress, on_step, duration_s: float | None = None) -> FlightResult:
        """The run loop; duration_s overrides the config's (the trim's one cycle)."""
        d, c = self.data, self.config
        n_steps = int(round((c.duration_s if duration_s is None else duration_s) / c.dt_s))
        owner = getattr(on_step, "__self__", None)
        rows = owner.recorder_rows(n_steps + 1) if hasattr(owner, "recorder_rows") else None
        rec = self.recorder = Recorder(n_steps + 1, data=rows)
        bar = _progress_bar(n_steps, c.case or "flight", progress)
        fid = self.fuselage_id
        com, com_vel = d.subtree_com[fid], d.subtree_linvel[fid]
        fus_pos, quat = d.xpos[fid], d.xquat[fid]
        omega = d.qvel[self._free_qvel + 3:self._free_qvel + 6]
        flap_q, flap_v = self._flap_qpos, self._flap_qvel
        tail_q = self._tail_qpos if self._tail_qpos is not None else -1
        tail_fixed = self.tail_setting_rad if self.has_tail else 0.0
        cb = self.callback
        stride = getattr(owner, "step_stride", 1)
        warn0 = sum(d.warning[w].number for w in _BAD_WARNINGS)
        self.status, self.message = STATUS_OK, "completed"
        wall0 = _time.perf_counter()
        i = 0
        try:
            for i in range(n_steps + 1):
                self._begin_step()
                t = d.time
                rec.write(t, com, com_vel, fus_pos, quat, omega, d.qpos[flap_q], d.qvel[flap_v],
                          d.qpos[tail_q] if tail_q >= 0 else tail_fixed, cb.scalars, cb.wrench, d.actuator_force,
                          self._control_row())
                if on_step is not None and i % stride == 0:
                    on_step(self)
                if i % 10 == 0:
                    bad = self._check(warn0)
                    if bad:
                        break
                if i == n_steps:
                    break
                self._end_step()
                if bar is not None and i % 200 == 0:
                    bar.update(min(200, n_steps - bar.n))
        except KeyboardInterrupt:
            self.status, self.message = STATUS_INTERRUPTED, f"interrupted by the user at t = {d.time:.3f} s"
        finally:
            if bar is not None:
                bar.close()
        wall = _time.perf_counter() - wall0
        return FlightResult.from_recorder(rec, self, wall_time_s=wall)

    def _check(self, warn0: int) -> bool:
        """Set status on divergence or ground contact; True to stop."""
        d = self.data
        t = d.time
        if self._stop_request is not None:
            self.status = STATUS_INTERRUPTED
            self.message = f"interrupted ({self._stop_request}) at t = {t:.3f} s"
            return True
        warn = sum(d.warning[w].number for w in _BAD_WARNINGS)
        if warn > warn0 or not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            self.status = STATUS_DIVERGED
            self.message = f"diverged at t = {t:.3f} s: MuJoCo state became non-finite (bad qacc/qpos/qvel)"
            return True
        omega = d.qvel[self._free_qvel + 3:self._free_qvel + 6]
        rate = float(np.sqrt(omega @ omega))
        vel = d.subtree_linvel[self.fuselage_id]
        speed = float(np.sqrt(vel @ vel))
        if rate > DIVERGED_RATE_RADPS or speed > DIVERGED_SPEED_MPS:
            self.status = STATUS_DIVERGED
            self.message = (f"diverged at t = {t:.3f} s: body rate {rate:.1f} rad/s, speed {speed:.1f} m/s "
                            f"(limits {DIVERGED_RATE_RADPS:g} rad/s, {DIVERGED_SPEED_MPS:g} m/s)")
            return True
        if d.subtree_com[self.fuselage_id][2] <= 0.0:
            self.status = STATUS_GROUND
            self.message = f"reached the ground at t = {t:.3f} s"
            return True
        return False


def _progress_bar(total: int, label: str, enabled: bool | None):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc=label, unit="step", unit_scale=True, leave=False, file=sys.stderr)
