"""Simulation.run's loop: a flight stepped by MuJoCo in chunks, with no Python between steps.

The native control callback (fwuav_mj.sim.flight_kernel, installed by
fwuav_mj.sim.native) records each step's row, checks it and sets the servo
targets, so the loop steps ``mj_step(m, d, n)`` for up to CHUNK_STEPS steps
at a time. Between chunks ("boundary" rows) it does the work that is Python:
a long run's recorder segment handed on, an observer's call every
``observer.stride`` steps, which is then the chunk (a logger's rows and
strip samples are taken natively, so it asks for a call only every
CHUNK_STEPS to hand its batch to the writer), the progress bar, a stop
request (Ctrl-C, a signal) and the status.

A boundary row is stepped in two halves (mj_step1, then mj_step2) so that
the loop sees the state the callback recorded. A flight with the autopilot
(it samples the state at each flap cycle's instant and re-commands there)
has boundaries on the steps around each cycle's instant too
(Autopilot.quiet_steps), and RK4 flights every step. MuJoCo calls the control
callback at every RK4 stage too, so there the loop leaves it disarmed and
calls it itself after the step's forward pass (as the Python loop recorded).

Rows, summaries and logs equal the Python loop's of earlier versions bit
for bit (tests/sim/test_native_flight.py): the same operations at the same
point of each step. A flight that stops (ground, divergence) stops recording
at the same row; MuJoCo's data may have stepped on to the end of its chunk.
"""
from __future__ import annotations

import time

import mujoco

from fwuav_mj.sim import flight_kernel as F
from fwuav_mj.sim import native
from fwuav_mj.sim import recorder as recording
from fwuav_mj.sim.config import Integrator
from fwuav_mj.sim.observer import CHUNK_STEPS, StepObserver
from fwuav_mj.sim.progress import FlightProgress
from fwuav_mj.sim.recorder import History, Recorder
from fwuav_mj.sim.result import STATUS_DIVERGED, STATUS_GROUND, STATUS_INTERRUPTED, STATUS_OFF_TARGET, STATUS_OK, FlightResult

# A run is declared diverged beyond these (Cleo 1.1 cannot get there in flight).
DIVERGED_RATE_RADPS = 60.0
DIVERGED_SPEED_MPS = 60.0
_PROGRESS_EVERY = 200    # steps between progress-bar updates


def bad_warnings(d: mujoco.MjData) -> int:
    """MuJoCo's bad-state warnings counted so far in d (native.BAD_WARNINGS)."""
    return sum(d.warning[w].number for w in native.BAD_WARNINGS)


def _stopped(sim: object, flight: F.FlightBuffers, rec: Recorder) -> bool:
    """Set the status if the run stops here (a tripped check, a stop request); True to stop."""
    kind = flight.trip_kind
    if kind != F.TRIP_NONE:
        t = float(rec.data[rec.count - 1, 0])      # the tripped row is the last one recorded
        if kind == F.TRIP_GROUND:
            sim.status, sim.message = STATUS_GROUND, f"reached the ground at t = {t:.3f} s"
        elif kind == F.TRIP_LIMITS:
            rate, speed = flight.trip_rate_speed
            sim.status = STATUS_DIVERGED
            sim.message = (f"diverged at t = {t:.3f} s: body rate {rate:.1f} rad/s, speed {speed:.1f} m/s "
                           f"(limits {DIVERGED_RATE_RADPS:g} rad/s, {DIVERGED_SPEED_MPS:g} m/s)")
        else:
            sim.status = STATUS_DIVERGED
            sim.message = f"diverged at t = {t:.3f} s: MuJoCo state became non-finite (bad qacc/qpos/qvel)"
            if sim.guard.last_warning:
                sim.message += f"; MuJoCo: {sim.guard.last_warning}"
        return True
    if sim.guard.stop_request is not None:
        sim.status = STATUS_INTERRUPTED
        sim.message = f"interrupted ({sim.guard.stop_request}) at t = {sim.data.time:.3f} s"
        return True
    return False


def _evaluate_row(m: mujoco.MjModel, d: mujoco.MjData, flight: F.FlightBuffers, rk4: bool) -> None:
    """The step's first half: its state evaluated, its row recorded and its
    servo targets set by the control callback."""
    if rk4:   # RK4 cannot split: evaluate now (the callback disarmed), record the row after it
        mujoco.mj_forward(m, d)
        flight.arm()
        native.call_control(d)
    else:
        mujoco.mj_step1(m, d)


def _integrate(m: mujoco.MjModel, d: mujoco.MjData, rk4: bool) -> None:
    """The step's second half: actuation, acceleration and integration."""
    if rk4:
        mujoco.mj_step(m, d)
    else:
        mujoco.mj_step2(m, d)


def _start(sim: object, observer: StepObserver | None, n_steps: int, capacity: int, rows: object) -> Recorder:
    """The recorder of the run and the native flight's buffers, registered with the callback."""
    flight, d, rk4 = sim.flight, sim.data, sim.config.integrator is Integrator.RK4
    rec = sim.recorder = Recorder(capacity, data=rows, counter=flight.count)
    strips = observer.strip_buffers() if observer is not None else None
    flight.start(sim, n_steps, capacity, bad_warnings(d), not rk4, DIVERGED_RATE_RADPS, DIVERGED_SPEED_MPS)
    sim.sync_commands()
    if not rk4:
        flight.arm()
    if strips is not None:
        flight.sample_strips(observer.strip_every)
    native.set_flight(d, flight.ints, flight.floats, rec.data, *(strips if strips is not None else flight.no_strips))
    return rec


def fly(sim: object, progress: bool | None, observer: StepObserver | None, duration_s: float) -> FlightResult:
    """Fly ``sim`` (a Simulation whose callback is installed) from its
    state for duration_s; the FlightResult of its rows (module docstring)."""
    m, d, c = sim.model, sim.data, sim.config
    n_steps = sim.steps(duration_s)
    sim.check_memory(observer.memory_bytes(n_steps + 1) if observer is not None else 0, duration_s)
    n_rows = n_steps + 1
    rows = observer.recorder_rows(n_rows) if observer is not None else None
    capacity = rows.shape[0] if rows is not None else recording.segment_rows(n_rows)
    history = History(n_rows, sim.window_rows()) if capacity < n_rows else None
    bar = FlightProgress(duration_s, c.dt_s, c.case or "flight", progress, every=_PROGRESS_EVERY)
    rk4 = c.integrator is Integrator.RK4
    flight, controller = sim.flight, sim.controller
    stride = observer.stride if observer is not None else 1
    chunk = 1 if rk4 else (stride if observer is not None else CHUNK_STEPS)
    rec = _start(sim, observer, n_steps, capacity, rows)
    next_call = 0
    sim.status, sim.message = STATUS_OK, "completed"
    wall0 = time.perf_counter()
    i = 0
    try:
        while True:
            if rec.full:   # a long run: hand the segment on, start over
                if observer is not None:
                    observer.segment_end(sim)
                history.take(rec)
                rec.next_segment()
                flight.restart_strips()
            _evaluate_row(m, d, flight, rk4)      # row i recorded, its servo targets set
            if observer is not None and i >= next_call:   # the first boundary at or after each multiple of stride
                observer.on_step(sim)
                next_call = (i // stride + 1) * stride
            if i == 0:   # the clock starts after the first step, which compiles what numba has not cached
                wall0 = time.perf_counter()
            if _stopped(sim, flight, rec) or i == n_steps:
                break
            quiet = n_steps
            if controller is not None:
                if controller.step(sim):
                    sim.set_controls(d.time)   # this cycle's new commands, from this step on
                    flight.set_terms(controller.terms)
                quiet = controller.quiet_steps(sim)
            _integrate(m, d, rk4)
            native_steps = 0 if chunk == 1 else min(chunk - 1, n_steps - i - 1, rec.capacity - rec.count, quiet)
            if native_steps > 0:
                mujoco.mj_step(m, d, native_steps)   # rows i+1 .. i+native_steps, recorded natively
                if _stopped(sim, flight, rec):
                    break
            i += native_steps + 1
            bar.step(i)
    except KeyboardInterrupt:
        sim.status, sim.message = STATUS_INTERRUPTED, f"interrupted by the user at t = {d.time:.3f} s"
    finally:
        native.clear_flight(d)
        bar.close()
    verdict = controller.verdict() if controller is not None else None
    if verdict is not None and sim.status == STATUS_OK:
        sim.status, sim.message = STATUS_OFF_TARGET, verdict
    return FlightResult.from_recorder(rec, sim, wall_time_s=time.perf_counter() - wall0, history=history)

