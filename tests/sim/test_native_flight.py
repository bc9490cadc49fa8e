"""The native flight loop (fwuav_mj.sim.flight_loop, .flight_kernel): MuJoCo
steps whole chunks of a flight, its control callback recording the rows,
checking them and setting the servo targets.

Reference: the same flight stepped from Python one step at a time, each row
written by Python from the data after mj_step1 and the servo targets set by
Simulation.set_controls (what the flight loop did before it was native).
The native flight must equal it bit for bit: the same operations on the
same numbers at the same point of each step.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from fwuav_mj.sim import flight_kernel as F
from fwuav_mj.sim import flight_loop, native
from fwuav_mj.sim.autopilot import TERMS
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.recorder import SLICES, Recorder
from fwuav_mj.sim.result import STATUS_DIVERGED, STATUS_GROUND, STATUS_OK
from fwuav_mj.sim.simulation import Simulation


def python_rows(sim: Simulation, n_steps: int) -> np.ndarray:
    """The rows of an n_steps flight stepped from Python (module docstring)."""
    m, d, ix, cb = sim.model, sim.data, sim.index, sim.callback
    fid = ix.fuselage
    rec = Recorder(n_steps + 1)
    act_ids, terms = ix.actuator_ids(), np.zeros(len(TERMS))
    tail_fixed = sim.tail_setting_rad if sim.has_tail else 0.0
    with sim:
        for i in range(n_steps + 1):
            mujoco.mj_step1(m, d)
            rec.write(d.time, d.subtree_com[fid], d.subtree_linvel[fid], d.xpos[fid], d.xquat[fid],
                      d.qvel[ix.angular_velocity()], d.qpos[ix.flap_qpos], d.qvel[ix.flap_qvel],
                      d.qpos[ix.tail_qpos] if ix.tail_qpos is not None else tail_fixed, cb.scalars, cb.wrench,
                      d.actuator_force, act_ids, terms)
            if i == n_steps:
                break
            sim.set_controls(d.time)
            mujoco.mj_step2(m, d)
    return rec.data


@pytest.mark.parametrize("overrides", [dict(), dict(inertia="rigid"), dict(aero_model="unsteady"),
                                       dict(with_tail=False), dict(turbulence="light", seed=3)],
                         ids=["multibody", "rigid", "unsteady", "tailless", "turbulence"])
def test_native_flight_equals_python_stepping(vehicle, overrides):
    """Every row of a 0.6 s flight (600 steps, one native chunk after the
    first step) equals the Python-stepped flight's, bit for bit, and so does
    the final state (qpos, qvel and the unsteady states in act)."""
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.6, **overrides)
    native_sim, python_sim = Simulation(vehicle, cfg), Simulation(vehicle, cfg)
    result = native_sim.run(progress=False)
    reference = python_rows(python_sim, native_sim.steps())
    assert result.status == STATUS_OK
    np.testing.assert_array_equal(result.raw, reference)
    for name in ("qpos", "qvel", "act"):
        np.testing.assert_array_equal(getattr(native_sim.data, name), getattr(python_sim.data, name))


def test_chunk_length_changes_nothing(vehicle, monkeypatch):
    """Chunks of 7 steps (boundaries every 7th row, a last chunk short)
    and of 1000 give the same rows bit for bit."""
    cfg = FlightConfig.from_case(vehicle, "climb-3.5hz", duration_s=0.5)
    long_chunks = Simulation(vehicle, cfg).run(progress=False).raw
    monkeypatch.setattr(flight_loop, "CHUNK_STEPS", 7)
    short_chunks = Simulation(vehicle, cfg).run(progress=False).raw
    np.testing.assert_array_equal(short_chunks, long_chunks)


def test_ground_stops_at_the_check_cadence(vehicle):
    """A flight that sinks to the ground stops at the first checked row
    (every CHECK_EVERY-th) whose centre of mass is at or below z = 0, inside
    a native chunk: the last row is that one, the checked row before it was
    above ground."""
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=5.0, altitude_m=0.3, speed_mps=3.0, aoa_deg=30.0)
    r = Simulation(vehicle, cfg).run(progress=False)
    z = r.com_w_m[:, 2]
    last = z.size - 1
    assert r.status == STATUS_GROUND and last % F.CHECK_EVERY == 0
    assert z[last] <= 0.0 < z[last - F.CHECK_EVERY]
    assert r.message == f"reached the ground at t = {r.t_s[-1]:.3f} s"


def test_non_finite_state_stops_at_the_first_row(vehicle):
    """A state that is not finite trips the first check (row 0): status
    diverged, one row."""
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=1.0))
    sim.data.qvel[sim.index.angular_velocity().start] = math.nan
    r = sim.run(progress=False)
    assert r.status == STATUS_DIVERGED and "non-finite" in r.message
    assert sim.recorder.count == 1


def test_body_rate_limit_trips(vehicle):
    """A body rate beyond DIVERGED_RATE_RADPS at the start stops the run at
    row 0, and the message gives the rate the check measured."""
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=1.0))
    rate = 2.0 * flight_loop.DIVERGED_RATE_RADPS
    sim.data.qvel[sim.index.angular_velocity().start] = rate
    r = sim.run(progress=False)
    assert r.status == STATUS_DIVERGED and f"body rate {rate:.1f} rad/s" in r.message


def test_bad_state_warning_is_read_natively():
    """The control callback reads MuJoCo's warning counters through the
    offset native.warning_offset found: a count set through the bindings is
    the count at that address."""
    import ctypes
    d = mujoco.MjData(mujoco.MjModel.from_xml_string("<mujoco/>"))
    for w in native.BAD_WARNINGS:
        d.warning[w].number = 17 + w
        value = ctypes.c_int32.from_address(native.address(d) + native.warning_offset() + 8 * w).value
        assert value == 17 + w


def test_recorded_subtree_velocity_is_current(vehicle):
    """The model's subtreelinvel sensor makes MuJoCo compute d.subtree_linvel
    in mj_step1's sensor stage, before the control callback records it:
    after mj_step1 it equals a fresh mj_subtreeVel."""
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz"))
    m, d = sim.model, sim.data
    with sim:
        for _ in range(50):
            mujoco.mj_step1(m, d)
            before = d.subtree_linvel.copy()
            mujoco.mj_subtreeVel(m, d)
            np.testing.assert_array_equal(before, d.subtree_linvel)
            sim.set_controls(d.time)
            mujoco.mj_step2(m, d)
    assert np.linalg.norm(d.subtree_linvel[sim.index.fuselage]) > 5.0   # it flies: the check compares real numbers


def test_control_terms_column_is_zero_without_autopilot(vehicle):
    """Without the autopilot the rows' control terms stay zero."""
    r = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.05)).run(progress=False)
    assert not r.raw[:, SLICES["control"]].any()


@pytest.mark.parametrize("overrides", [dict(), dict(inertia="rigid"), dict(aero_model="unsteady")],
                         ids=["multibody", "rigid", "unsteady"])
def test_advance_equals_python_stepping(vehicle, overrides):
    """Simulation.advance (one native mj_step call, the control callback
    driving the servos; the trim's cycle map) ends bit for bit where the
    same steps stepped from Python end."""
    cfg = FlightConfig.from_case(vehicle, "climb-3.5hz", **overrides)
    native_sim, python_sim = Simulation(vehicle, cfg), Simulation(vehicle, cfg)
    with native_sim:
        native_sim.advance(400)
    python_rows(python_sim, 400)     # 400 steps and a last mj_step1 (which leaves these unchanged; it
    for name in ("qpos", "qvel", "act", "time"):   # re-evaluates the lifting line's warm start in userdata)
        np.testing.assert_array_equal(getattr(native_sim.data, name), getattr(python_sim.data, name))


def test_autopilot_flight_chunks_between_its_samples(vehicle, monkeypatch):
    """With the autopilot the loop steps natively between the steps around
    each cycle's instant (Autopilot.quiet_steps): a 6 s flight turning to a
    new heading (commands changing every cycle, the flap frequency as the
    throttle) gives the rows of the same flight with a boundary at every
    step, bit for bit."""
    from fwuav_mj.studies.autopilot_design import design_autopilot
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=6.0, autopilot=True, target_heading_deg=10.0)
    design = design_autopilot(vehicle, cfg)
    chunked = Simulation(vehicle, cfg, autopilot=design).run(progress=False)
    monkeypatch.setattr(flight_loop, "CHUNK_STEPS", 1)
    every_step = Simulation(vehicle, cfg, autopilot=design).run(progress=False)
    assert chunked.status == every_step.status
    np.testing.assert_array_equal(chunked.raw, every_step.raw)
    control = chunked.raw[:, SLICES["control"]]
    assert np.ptp(control[:, TERMS.index("freq_cmd_hz")]) > 0.0     # the throttle moved: the clock was retimed
    assert np.ptp(control[:, TERMS.index("rudder_cmd_rad")]) > 0.0


def test_sample_cycle_steps_natively_between_the_samples(vehicle, monkeypatch):
    """Simulation.sample_cycle (the autopilot design's flown cycles) steps
    natively between the steps around the cycle's instant: the state it
    returns equals, bit for bit, the one found stepping every step from Python."""
    from fwuav_mj.sim.flight_state import CycleSampler
    cfg = FlightConfig.from_case(vehicle, "trim-3hz")
    chunked, every_step = Simulation(vehicle, cfg), Simulation(vehicle, cfg)
    with chunked:
        x_chunked = chunked.sample_cycle()
    monkeypatch.setattr(CycleSampler, "quiet_steps", lambda self, phase, omega, margin=2: 0)
    with every_step:
        x_every = every_step.sample_cycle()
    np.testing.assert_array_equal(x_chunked, x_every)
    np.testing.assert_array_equal(chunked.data.qpos, every_step.data.qpos)
    assert chunked.data.time > 0.3      # a whole 3 Hz cycle was flown
