"""Headless free flight of the vehicle in MuJoCo.

:class:`Simulation` builds the model from the vehicle file, sets the initial
state of a case (airspeed V0, angle of attack alpha0, pitch theta0 = alpha0
unless given, altitude), drives both flap servos with phi_w(t) and
phi_w_dot(t) of eq 3.1, holds the tail at its setting angle (or the altitude
hold's command), installs the aero passive callback for the run and removes
it afterwards (also on error). MuJoCo facts relied on:
docs/mujoco_conventions.md.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from aero.kinematics import FlapClock, flap_state
from fwuav_mj.errors import InputError
from fwuav_mj.sim import flight_loop, native
from fwuav_mj.sim.autopilot import Autopilot, AutopilotDesign, Targets
from fwuav_mj.sim.callback import AeroCallback
from fwuav_mj.sim.commands import Ramp
from fwuav_mj.sim.config import FlightConfig, Integrator, flight_wind
from fwuav_mj.sim.flight_kernel import FlightBuffers
from fwuav_mj.sim.flight_state import CycleSampler, flight_state
from fwuav_mj.sim.frames import quat_from_euler
from fwuav_mj.sim.index import VehicleIndex
from fwuav_mj.sim.memory import check_run_memory, run_bytes
from fwuav_mj.sim.model import ModelOptions, build_spec
from fwuav_mj.sim.momentum import zero_internal_momentum
from fwuav_mj.sim.observer import EveryStep, StepObserver
from fwuav_mj.sim.recorder import Recorder
from fwuav_mj.sim.result import STATUS_DIVERGED, STATUS_GROUND, STATUS_INTERRUPTED, STATUS_OK, FlightResult
from fwuav_mj.sim.run_guard import RunGuard
from fwuav_mj.vehicle import Vehicle
from fwuav_mj.vehicle.aero_model import aero_state_count, wing_pair

__all__ = ["STATUS_DIVERGED", "STATUS_GROUND", "STATUS_INTERRUPTED", "STATUS_OK", "EveryStep", "Simulation",
           "StepObserver"]

_MJ_INTEGRATORS = {Integrator.IMPLICITFAST: mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                   Integrator.RK4: mujoco.mjtIntegrator.mjINT_RK4}


class Simulation:
    """A free-flight run of one vehicle (see module docstring).

    Use as ``with Simulation(vehicle, config) as sim: result = sim.run()``, or
    call ``run()`` directly (it installs and removes the callback itself).
    ``index`` holds the model's ids (fwuav_mj.sim.index.VehicleIndex).
    """

    def __init__(self, vehicle: Vehicle, config: FlightConfig, autopilot: AutopilotDesign | None = None) -> None:
        vehicle = vehicle.for_model(config.aero_model.value)   # the model's own calibrated values
        self.vehicle, self.config = vehicle, config
        self.wing = wing_pair(vehicle, config.freq_hz, config.strips)
        self.rigid = config.rigid              # the thesis' rigid-body model (wings posed, not driven)
        self.has_tail = config.with_tail
        self.spec = build_spec(vehicle, ModelOptions.for_flight(config, aero_state_count(self.wing)))
        self.spec.option.integrator = _MJ_INTEGRATORS[config.integrator]
        self.model = self.spec.compile()
        if not config.gravity:
            self.model.opt.gravity[:] = 0.0
        self.data = mujoco.MjData(self.model)
        self.index = VehicleIndex.from_model(self.model)
        self.kin = self.wing.kinematics
        self.wind = flight_wind(config)
        self.callback = AeroCallback(
            self.model, self.data, self.index, self.wing, vehicle, self.wind, apply=config.aero, rigid=self.rigid,
            pitch_rate_damping_nms=config.pitch_rate_damping_nms,
            eq517_extra_iyy_kgm2=vehicle.vehicle.inertia_yy_kgm2 if config.pitch_damping_eq517 else 0.0, lateral=config.with_fin)
        setting = config.tail_pitch_deg if config.tail_pitch_deg is not None else vehicle.tail.setting_deg
        self.tail_setting_rad = math.radians(setting)
        self.status: str | None = None
        self.message = ""
        self.recorder: Recorder | None = None
        if config.autopilot and autopilot is None:
            raise InputError("autopilot: the flight needs its design (fwuav_mj.studies.autopilot_design."
                             "design_autopilot, or fwuav_mj.fly, which makes it)")
        self.autopilot_design = autopilot if config.autopilot else None
        self.controller: Autopilot | None = None
        self._tail = Ramp(self.tail_setting_rad, self.tail_setting_rad)   # the tail servo's target
        self.guard = RunGuard()                       # the last run's stop request and MuJoCo warning
        self._servo_ids = tuple(int(i) for i in self.index.actuator_ids())   # ACTUATOR_ORDER, -1 if absent
        self._model_xml: str | None = None
        self.flight = FlightBuffers(self)             # the native flight loop's buffers (fwuav_mj.sim.flight_kernel)
        self.memory_budget_bytes: int | None = None   # None: fwuav_mj.sim.memory's default
        self.reset()

    @property
    def fuselage_id(self) -> int:
        return self.index.fuselage

    # -- state -------------------------------------------------------------
    def reset(self) -> None:
        """Initial state of the config at t = 0 (top of the stroke)."""
        c, m, d, ix = self.config, self.model, self.data, self.index
        mujoco.mj_resetData(m, d)
        alpha, theta = math.radians(c.aoa_deg), math.radians(c.initial_pitch_deg)
        gamma = theta - alpha
        d.qpos[ix.position()] = (0.0, 0.0, c.altitude_m)
        d.qpos[ix.quat()] = quat_from_euler(0.0, theta, 0.0)
        phi, phi_dot, _ = self.kin.state(0.0)
        d.qpos[ix.flap_qpos] = phi
        d.qvel[ix.flap_qvel] = phi_dot
        if ix.tail_qpos is not None:
            d.qpos[ix.tail_qpos] = self.tail_setting_rad
        zero_internal_momentum(m, d, ix.free_dofs())
        # Free joint: linear velocity in world axes, angular in body axes.
        d.qvel[ix.velocity()] += c.speed_mps * np.array([math.cos(gamma), 0.0, math.sin(gamma)])
        d.qvel[ix.velocity()] += self.wind.at(0.0)   # V0 is the airspeed: the ground speed carries the wind
        self.flap_clock = FlapClock(self.kin.omega_radps)
        self.callback.set_flap_clock(self.flap_clock)
        self._tail.hold(self.tail_setting_rad)
        self.rudder_command_rad = 0.0
        self.controller = None
        if self.autopilot_design is not None:
            targets = Targets(c.target_altitude_m if c.target_altitude_m is not None else c.altitude_m,
                              c.target_airspeed_mps if c.target_airspeed_mps is not None
                              else float(self.autopilot_design.trim_state[0]), math.radians(c.target_heading_deg))
            self.controller = Autopilot(self.autopilot_design, targets, c.dt_s)
        self.set_controls(0.0)
        mujoco.mj_forward(m, d)
        self.callback.start_run()   # the unsteady states at rest for this flow; section extremes anew

    def set_state(self, airspeed_mps: float, aoa_rad: float, pitch_rad: float, pitch_rate_radps: float = 0.0,
                  lateral: Sequence[float] | None = None) -> None:
        """The state at t = 0 (top of the stroke, wings on the flap law): the CoM at airspeed V, AoA alpha, the
        fuselage at pitch theta, nose-up pitch rate q, heading 0; lateral: (sideslip beta, roll rate p, yaw rate
        r, roll phi), rad and rad/s, aerospace signs (frames.py), None: level, no sideslip. For the trim."""
        m, d, ix = self.model, self.data, self.index
        self.reset()
        beta, p, r, phi = lateral if lateral is not None else (0.0, 0.0, 0.0, 0.0)
        d.qpos[ix.quat()] = quat_from_euler(phi, pitch_rad, 0.0)
        d.qvel[ix.angular_velocity()] = (p, -pitch_rate_radps, -r if r else 0.0)   # body y left, z up
        mujoco.mj_forward(m, d)        # the subtree velocities too (the model's subtreelinvel sensor)
        gamma, ca, cb = pitch_rad - aoa_rad, math.cos(aoa_rad), math.cos(beta)
        v_b = airspeed_mps * np.array([ca * cb, -math.sin(beta), -math.sin(aoa_rad) * cb])   # body x nose, y left, z up
        target = (airspeed_mps * np.array([math.cos(gamma), 0.0, math.sin(gamma)]) if lateral is None
                  else d.xmat[ix.fuselage].reshape(3, 3) @ v_b)
        d.qvel[ix.velocity()] += target - d.subtree_linvel[ix.fuselage]
        mujoco.mj_forward(m, d)
        self.callback.start_run()

    def pose_held(self, t_s: float, pitch_rad: float, velocity_w_mps: Sequence[float] | np.ndarray) -> None:
        """Pose the vehicle held in steady flight at time t_s: fuselage at
        pitch theta moving with velocity_w (3,) m/s (world) without rotating,
        wings on the flap law at t_s; positions and velocities evaluated (no
        step). The held-fixed loads read the callback's output after this."""
        m, d, ix = self.model, self.data, self.index
        self.reset()
        d.time = t_s
        d.qpos[ix.quat()] = quat_from_euler(0.0, pitch_rad, 0.0)
        d.qvel[ix.velocity()] = velocity_w_mps
        d.qvel[ix.angular_velocity()] = 0.0
        phi, phi_dot, _ = self.kin.state(t_s)
        d.qpos[ix.flap_qpos] = phi
        d.qvel[ix.flap_qvel] = phi_dot
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_fwdVelocity(m, d)

    # -- controls ------------------------------------------------------------
    def set_controls(self, t_s: float) -> None:
        """Flap servo targets phi_w(t), phi_w_dot(t) and the tail command at
        t_s; the rigid model's wings are posed instead (drawing and logs only:
        the aero kernel takes phi_w(t) itself)."""
        ix, d = self.index, self.data
        clock = self.flap_clock
        phi, phi_dot, _ = flap_state(clock.flap_time(t_s), self.kin.a_array, self.kin.b_array, clock.omega_radps,
                                     clock.phase0_rad)
        if self.rigid:
            d.qpos[ix.flap_qpos] = phi
            d.qvel[ix.flap_qvel] = phi_dot
            return
        ctrl = d.ctrl
        left, left_rate, right, right_rate, tail, rudder = self._servo_ids
        ctrl[left] = ctrl[right] = phi
        ctrl[left_rate] = ctrl[right_rate] = phi_dot
        if tail >= 0:
            ctrl[tail] = self._tail.at(t_s)
        if rudder >= 0:
            ctrl[rudder] = self.rudder_command_rad

    def set_commands(self, tail_rad: float, freq_hz: float, rudder_rad: float) -> None:
        """The flight controls from now on: tail setting (rad, trailing edge down +, on a ramp: sim.commands),
        flap frequency (Hz; the phase continues), rudder (rad, the fin's servo target, + nose right)."""
        t = self.data.time
        self._tail.retarget(t, tail_rad)
        omega = 2.0 * math.pi * freq_hz
        if omega != self.flap_clock.omega_radps:
            self.flap_clock.retime(t, omega)
            self.callback.set_flap_clock(self.flap_clock)
        if rudder_rad != 0.0 and self.index.rudder_qpos is None:
            raise InputError("rudder: the model has no rudder (it needs the fin on a tailed multibody vehicle)")
        self.rudder_command_rad = rudder_rad
        self.sync_commands()

    def sync_commands(self) -> None:
        """The tail's ramp and the rudder command into the native flight's buffers."""
        self.flight.set_commands(self._tail.start, self._tail.target, self._tail.t0_s, self.rudder_command_rad)

    def hold_commands(self, tail_rad: float, freq_hz: float, rudder_rad: float) -> None:
        """After set_state: the commands as if held long before, the servos on their targets (the autopilot's
        design starts each cycle from the last cycle's commands)."""
        m, d, ix = self.model, self.data, self.index
        self.set_commands(tail_rad, freq_hz, rudder_rad)
        self._tail.hold(tail_rad)
        self.set_controls(d.time)                     # the wings at the held frequency's rate too
        left, left_rate, right, right_rate, _, _ = self._servo_ids
        if left >= 0:
            d.qpos[ix.flap_qpos], d.qvel[ix.flap_qvel] = d.ctrl[[left, right]], d.ctrl[[left_rate, right_rate]]
        if ix.tail_qpos is not None:
            d.qpos[ix.tail_qpos] = tail_rad
        if ix.rudder_qpos is not None:
            d.qpos[ix.rudder_qpos] = rudder_rad
        mujoco.mj_forward(m, d)

    def model_xml(self) -> str:
        """The compiled model as MJCF text (computed once: the spec is fixed)."""
        if self._model_xml is None:
            self._model_xml = self.spec.to_xml()
        return self._model_xml

    # -- stepping ------------------------------------------------------------
    def advance(self, n_steps: int) -> None:
        """Step n_steps without recording (the callback must be installed),
        exactly as run() steps: in one native mj_step call, the control
        callback setting the servo targets (from Python each step with the
        autopilot or RK4, or without the callback installed)."""
        if self.controller is not None or self.config.integrator is Integrator.RK4 or not self.callback.installed:
            for _ in range(n_steps):
                self._begin_step()
                self._end_step()
            return
        if n_steps <= 0:
            return
        self.sync_commands()
        self.flight.start_driving()
        native.set_flight(self.data, self.flight.ints, self.flight.floats, self.flight.no_rows, *self.flight.no_strips)
        try:
            mujoco.mj_step(self.model, self.data, n_steps)
        finally:
            native.clear_flight(self.data)

    def _begin_step(self) -> None:
        """Positions, velocities and the passive (aero) callback at d.time, and
        the subtree velocities the flight state reads (the model's
        subtreelinvel sensor makes MuJoCo compute them)."""
        m, d = self.model, self.data
        if self.config.integrator is not Integrator.RK4:
            mujoco.mj_step1(m, d)
        else:
            mujoco.mj_forward(m, d)    # RK4 cannot split: evaluate now, step whole below

    def _end_step(self) -> None:
        """Controls at d.time, then actuation, acceleration and integration."""
        m, d = self.model, self.data
        if self.controller is not None:
            self.controller.step(self)
        self.set_controls(d.time)
        if self.config.integrator is not Integrator.RK4:
            mujoco.mj_step2(m, d)
        else:
            mujoco.mj_step(m, d)

    def sample_cycle(self, max_cycles: float = 2.0) -> np.ndarray:
        """Step (the callback must be installed) to the next whole flap
        cycle and return the flight state there (fwuav_mj.sim.flight_state,
        interpolated between the steps around it). The steps between the
        ones around the cycle's instant go natively (advance)."""
        sampler, clock, d = CycleSampler(self.config.dt_s), self.flap_clock, self.data
        limit = int(max_cycles * 2.0 * math.pi / (clock.omega_radps * self.config.dt_s)) + 2
        i = 0
        while i < limit:
            self._begin_step()
            phase = clock.total_phase_rad(d.time)
            x = sampler.update(phase, clock.omega_radps, lambda: flight_state(self))
            if x is not None:
                return x
            quiet = min(sampler.quiet_steps(phase, clock.omega_radps), limit - i - 1)
            self._end_step()
            self.advance(quiet)
            i += quiet + 1
        raise RuntimeError("sample_cycle: no whole flap cycle within max_cycles")

    # -- running -------------------------------------------------------------
    def __enter__(self) -> Simulation:
        self.callback.install()
        return self

    def __exit__(self, *exc: object) -> bool:
        self.callback.remove()
        return False

    def run(self, progress: bool | None = None, observer: StepObserver | None = None,
            duration_s: float | None = None) -> FlightResult:
        """Fly from the current state for duration_s (default: the config's);
        returns the recorded FlightResult.

        progress: show a progress bar (default: when stderr is a terminal).
        observer: called while flying (StepObserver). If it gives recorder
        rows (a logger's shared memory, which the process's next logged run
        reuses), the returned FlightResult holds a copy, ``sim.recorder``
        only until then.
        """
        own_callback = not self.callback.installed
        with RunGuard() as self.guard:        # a Ctrl-C while installing stops the run at its first check
            if own_callback:
                self.callback.install()
            try:
                return flight_loop.fly(self, progress, observer,
                                       self.config.duration_s if duration_s is None else duration_s)
            finally:
                if own_callback:
                    self.callback.remove()

    def steps(self, duration_s: float | None = None) -> int:
        """Steps of a run of duration_s (default: the config's)."""
        return int(round((self.config.duration_s if duration_s is None else duration_s) / self.config.dt_s))

    def window_rows(self) -> int:
        """Rows in the summary's window (its last window_cycles flap cycles)."""
        c = self.config
        return int(c.window_cycles / (c.freq_hz * c.dt_s)) + 2

    def check_memory(self, extra_bytes: int = 0, duration_s: float | None = None) -> None:
        """InputError if a run of duration_s (plus extra_bytes, a logger's)
        would exceed the memory budget (fwuav_mj.sim.memory)."""
        needed = run_bytes(self.steps(duration_s) + 1, window_rows=self.window_rows())
        check_run_memory(needed + extra_bytes, self.memory_budget_bytes)
