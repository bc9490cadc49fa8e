"""Free flight in MuJoCo: physics the runs must obey, the callback's life
cycle, and the fly command's handling of divergence and bad input.

References: docs/; the thesis
section 5.1.3 (tail-less flight pitches down and keeps falling, Fig 5.4),
section 5.2.2.1 (eqs 5.13-5.15, tail angle) and section 5.2.3 (the 3 Hz trim,
and at 3.5 Hz: "the pitch angle has increased, which helps the UAV climb",
"average velocity has increased"). Numbers come from physics or the thesis,
never from a run of the code.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest

import fwuav_mj
from fwuav_mj.sim import layout as L
from fwuav_mj.sim import native
from fwuav_mj.sim.callback import CallbackBusyError
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.frames import quat_from_euler, rotation_from_quat
from fwuav_mj.sim.simulation import EveryStep, Simulation

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def _no_callback_left_behind():
    """Hygiene only: whatever a failing test leaves installed must not make
    the next test's Simulation raise CallbackBusyError."""
    yield
    if mujoco.get_mjcb_passive() is not None:
        mujoco.set_mjcb_passive(None)
        mujoco.set_mjcb_act_dyn(None)
        native.clear()


def _fly(vehicle, case, **overrides):
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, case, **overrides))
    return sim.run(progress=False)


# -------------------------------------------------------------- conservation

def _flap_reaction_error_bounds(vehicle, freq_hz, dt_s):
    """A-priori size of the first-order integrator's error on the fuselage's
    reaction to the flapping wings: (CoM position bound, m; pitch bound, rad).

    With no external force the CoM velocity and the angular momentum are
    constant in continuous time. The Euler/implicitfast step applies each
    step's wing reaction one step late, so the CoM velocity is off by about
    dt times the reaction acceleration 2 m_w r phi_ddot_max / m, and the
    pitch rate by dt times 2 m_w r |x_hinge| phi_ddot_max / I_yy; both errors
    oscillate at the flap frequency, so the position and angle errors are
    those over omega. phi_ddot_max <= omega^2 sum_k k^2 |(a_k, b_k)| (eq 3.1).
    Each estimate x 3 is the bound (~2e-3 m and ~0.8 deg at 3 Hz, dt = 1e-3 s).
    """
    w = vehicle.wing
    a, b = vehicle.kinematics.fourier_a_rad, vehicle.kinematics.fourier_b_rad
    omega = 2 * math.pi * freq_hz
    phi_ddot_max = omega ** 2 * sum(k * k * math.hypot(a[k], b[k - 1]) for k in range(1, len(a)))
    mass = vehicle.fuselage.mass_kg + 2 * w.mass_kg
    reaction = 2 * w.mass_kg * w.cg_from_hinge_m * phi_ddot_max          # N, both wings
    dv = dt_s * reaction / mass
    dq = dt_s * reaction * abs(w.hinge_x_m) / vehicle.vehicle.inertia_yy_kgm2
    return 3.0 * dv / omega, 3.0 * dq / omega


@pytest.fixture(scope="module")
def no_force_runs(vehicle):
    """Trim-3hz with aero and gravity off and V0 = 0, 2 s (6 flap cycles), at
    dt = 1e-3 s and 5e-4 s."""
    return {dt: _fly(vehicle, "trim-3hz", duration_s=2.0, dt_s=dt, aero=False, gravity=False, speed_mps=0.0)
            for dt in (1e-3, 5e-4)}


def test_no_external_force_com_moves_uniformly(vehicle, no_force_runs):
    """Momentum conservation: with no aero and no gravity the only forces are
    internal (servo torques), so the whole-vehicle CoM moves on a straight
    line at constant velocity: |c(t) - c(0) - v_c(0) t| must stay below the
    CoM bound of _flap_reaction_error_bounds (3x the estimated O(dt) error,
    ~2e-3 m at dt = 1e-3 s), and be first order in dt: halving dt must
    roughly halve it (ratio 1.5 ... 2.5). A real momentum leak (a force that
    is not internal) would not shrink with dt."""
    devs = {}
    for dt, res in no_force_runs.items():
        assert res.status == "ok", res.message
        assert res.t_s[-1] == pytest.approx(2.0, abs=dt)
        t = res.t_s - res.t_s[0]
        dev = res.com_w_m - res.com_w_m[0] - np.outer(t, res.com_vel_w_mps[0])
        devs[dt] = float(np.abs(dev).max())
        assert devs[dt] < _flap_reaction_error_bounds(vehicle, 3.0, dt)[0], (dt, devs[dt])
    assert 1.5 < devs[1e-3] / devs[5e-4] < 2.5, devs


def test_speed_zero_com_stays_put(vehicle, no_force_runs):
    """With V0 = 0, no aero and no gravity the vehicle starts at rest, so by
    momentum conservation its CoM must not move: the CoM velocity at t = 0 is
    zero (|v_c(0)| < 1e-9 m/s: "speed 0" is the vehicle's speed, and the
    summary's airspeed is the CoM's), and |c(2 s) - c(0)| (summary cg_end_m -
    cg_start_m) and max_t |c(t) - c(0)| stay below the CoM bound of
    _flap_reaction_error_bounds at dt = 1e-3 s (~2e-3 m). The brief's 1e-6 m
    is below what a first-order integrator reaches at this dt: the estimated
    error of the wings' reaction alone is ~7e-4 m (it needs dt ~ 1e-6 s)."""
    res = no_force_runs[1e-3]
    s = res.summary.to_dict()
    bound = _flap_reaction_error_bounds(vehicle, 3.0, 1e-3)[0]
    moved = np.asarray(s["cg_end_m"]) - np.asarray(s["cg_start_m"])
    assert np.linalg.norm(res.com_vel_w_mps[0]) < 1e-9, f"CoM velocity at t = 0: {res.com_vel_w_mps[0]} m/s"
    assert np.linalg.norm(moved) < bound, f"CoM moved {moved} m in 2 s (bound {bound:.2g} m)"
    assert np.abs(res.com_w_m - res.com_w_m[0]).max() < bound


def test_speed_zero_com_stays_put_to_1e6_with_rk4():
    """With no aero, no gravity and speed 0 (fwuav fly --no-aero --no-gravity
    --speed 0 --integrator rk4 --dt 1e-4) the flapping vehicle's
    centre of mass moves less than 1e-6 m in 2 s. Momentum conservation is
    exact in continuous time; the fourth-order integrator's error at
    dt = 1e-4 s is ~6e-8 m (1e-6 m at 2e-4 s: fourth order), where the
    default first-order implicitfast leaves ~6e-4 m (tests above)."""
    res = fwuav_mj.fly(case="trim-3hz", aero=False, gravity=False, speed_mps=0.0, duration_s=2.0,
                       integrator="rk4", dt_s=1e-4)
    s = res.summary.to_dict()
    assert s["status"] == "ok", s["message"]
    moved = np.linalg.norm(np.subtract(s["cg_end_m"], s["cg_start_m"]))
    assert s["duration_s"] == pytest.approx(2.0, abs=1e-9)
    assert moved < 1e-6, f"CoM moved {moved:.3g} m in 2 s"


def test_initial_com_velocity_is_the_case_speed(vehicle):
    """docs/calibration.md initial conditions (V0 = 6 m/s, alpha0 = theta0 =
    4 deg, so flight path gamma0 = 0): the vehicle's velocity, i.e. its CoM
    velocity (what the summary's airspeed and AoA are computed from), at t = 0
    is V0 (cos gamma0, 0, sin gamma0) = (6, 0, 0) m/s, to 1e-9 m/s."""
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.1))
    mujoco.mj_subtreeVel(sim.model, sim.data)
    np.testing.assert_allclose(sim.data.subtree_linvel[sim.fuselage_id], [6.0, 0.0, 0.0], rtol=0, atol=1e-9)


def test_speed_zero_vehicle_does_not_start_rotating(vehicle, no_force_runs):
    """The cases give V0, alpha0 and theta0 and no initial rates (thesis
    sections 5.1.3, 5.2.3; docs/calibration.md), so the vehicle starts without
    rotating: zero angular momentum about its CoM. With no external moment
    that is conserved, and a one-parameter (phi_w only) periodic shape change
    gives no net rotation per cycle (no geometric phase). So after a whole
    number of flap cycles (2 s = 6 cycles at 3 Hz) the fuselage must be back
    at its initial pitch, within the pitch bound of
    _flap_reaction_error_bounds (~0.8 deg at dt = 1e-3 s)."""
    res = no_force_runs[1e-3]
    bound = math.degrees(_flap_reaction_error_bounds(vehicle, 3.0, 1e-3)[1])
    dtheta = math.degrees(res.pitch_rad[-1] - res.pitch_rad[0])
    assert abs(dtheta) < bound, f"pitch drifted {dtheta:.2f} deg in 6 flap cycles with no external moment"


# ---------------------------------------------------------- flight cases

@pytest.fixture(scope="module")
def trim_runs(vehicle):
    """trim-3hz over its full 20 s at dt = 1e-3 s and 5e-4 s (summaries)."""
    return {dt: _fly(vehicle, "trim-3hz", dt_s=dt).summary.to_dict() for dt in (1e-3, 5e-4)}


def test_trim_means_converge_in_dt(trim_runs):
    """Halving dt changes the window means of trim-3hz (20 s, last 5 cycles)
    by less than: airspeed 1 % relative; pitch, AoA, tail angle 1 % of their
    magnitude or 0.05 deg, whichever is larger (the brief's rule; a run whose
    means depend on dt at this level is not resolved in time)."""
    a, b = trim_runs[1e-3], trim_runs[5e-4]
    for s in (a, b):
        assert s["status"] == "ok", s["message"]
        assert s["duration_s"] == pytest.approx(20.0, abs=1e-6)
        assert s["window_s"] == pytest.approx(5 / 3.0, abs=2e-3)
    assert b["mean_airspeed_mps"] == pytest.approx(a["mean_airspeed_mps"], rel=0.01)
    for key in ("mean_pitch_deg", "mean_aoa_deg", "mean_tail_angle_deg"):
        tol = max(0.01 * abs(b[key]), 0.05)
        assert abs(a[key] - b[key]) <= tol, (key, a[key], b[key], tol)


def test_tailless_pitches_down_and_falls(vehicle):
    """Thesis section 5.1.3 / Fig 5.4: without a tail the wings' moment
    pitches the vehicle down and it keeps falling. From theta0 = 4 deg: mean
    pitch over the last 5 cycles below 4 deg, final pitch negative, altitude
    lost, and still sinking in the window (mean climb rate < 0)."""
    res = _fly(vehicle, "tailless")
    s = res.summary.to_dict()
    assert s["status"] in ("ok", "ground"), s["message"]
    assert math.degrees(res.pitch_rad[0]) == pytest.approx(4.0, abs=1e-9)
    assert s["mean_pitch_deg"] < 4.0
    assert s["final_pitch_deg"] < 0.0
    assert s["altitude_change_m"] < 0.0
    assert s["mean_climb_rate_mps"] < 0.0


@pytest.fixture(scope="module")
def climb_summary(vehicle):
    return _fly(vehicle, "climb-3.5hz").summary.to_dict()


def test_faster_flapping_climbs_with_more_pitch(trim_runs, climb_summary):
    """Thesis section 5.2.3 (Fig 5.13, 5.14): at 3.5 Hz, same initial
    conditions as the 3 Hz trim, 'the pitch angle has increased, which helps
    the UAV climb': altitude_change > 0 over the 20 s and mean pitch above
    trim-3hz's (thesis 9.7 deg against 5 deg)."""
    c, t = climb_summary, trim_runs[1e-3]
    assert c["status"] == "ok", c["message"]
    assert c["altitude_change_m"] > 0.0
    assert c["mean_pitch_deg"] > t["mean_pitch_deg"]


def test_faster_flapping_flies_faster(trim_runs, climb_summary):
    """Thesis section 5.2.3: 'average velocity has increased' from 3 Hz to
    3.5 Hz (7.36 -> 7.5 m/s): mean airspeed of climb-3.5hz above trim-3hz's."""
    assert climb_summary["mean_airspeed_mps"] > trim_runs[1e-3]["mean_airspeed_mps"]


# ------------------------------------------------------------- tail angle

@pytest.fixture(scope="module")
def tail_sim(vehicle):
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.1, speed_mps=7.36, aoa_deg=0.0, pitch_deg=0.0)
    return Simulation(vehicle, cfg)


@pytest.mark.parametrize("q,w_b,pitch_deg", [(0.3, 0.0, 0.0), (-0.3, 0.0, 0.0), (0.0, 0.15, 0.0),
                                             (0.0, -0.15, 0.0), (0.3, 0.15, 0.0), (-0.2, 0.1, 6.0)])
def test_tail_angle_matches_eqs_5_13_to_5_15(vehicle, tail_sim, q, w_b, pitch_deg):
    """Thesis eqs 5.13-5.15 (docs/model.md): theta_t = theta_ti +
    atan(q (l_T + f_c cos theta_ti) / V) + atan(w_b / V), with thesis q nose
    up + (ours: omega_y = -q, body y is left) and w_b the body-frame heave
    velocity, down + (ours: body-z velocity = -w_b), V = 7.36 m/s.

    The kernel takes the angle of the local flow at the tail's aerodynamic
    centre. That differs from eq 5.15 only by (i) atan(a) + atan(b) against
    atan(a + b), |diff| <= |a b (a + b)| with a, b the two tangents, and (ii)
    the AC sits f_c |sin theta_ti| off the body x axis, so q changes the
    chordwise speed by q f_c |sin theta_ti|: |diff| <= |a + b| q f_c
    |sin theta_ti| / V. Tolerance: 2 (i + ii) + 1e-12 (round-off), i.e.
    ~6e-5 rad at the largest case, against a 2e-3 rad f_c term and
    1-4e-2 rad increments; a pure heave is exact to round-off.
    """
    sim, t = tail_sim, vehicle.tail
    m, d = sim.model, sim.data
    V = 7.36
    sim.reset()
    theta = math.radians(pitch_deg)
    fq, fv = sim.index.free_qpos, sim.index.free_qvel
    d.qpos[fq + 3:fq + 7] = quat_from_euler(0.0, theta, 0.0)
    R = rotation_from_quat(d.qpos[fq + 3:fq + 7])
    d.qvel[fv:fv + 3] = R @ np.array([V, 0.0, -w_b])      # body (V, 0, -w_b) in world axes
    d.qvel[fv + 3:fv + 6] = (0.0, -q, 0.0)                # body rates: nose-up q is -omega_y
    mujoco.mj_forward(m, d)
    sim.callback.compute()
    got = sim.callback.scalars[L.C_TAIL_ANGLE]
    ti = math.radians(t.setting_deg)
    arm = t.arm_m + t.ac_from_hinge_m * math.cos(ti)
    a, b = q * arm / V, w_b / V
    expect = ti + math.atan(a) + math.atan(b)
    tol = 2 * (abs(a * b * (a + b)) + abs(a + b) * abs(q) * t.ac_from_hinge_m * abs(math.sin(ti)) / V) + 1e-12
    assert got == pytest.approx(expect, abs=tol), (math.degrees(got), math.degrees(expect))


def test_tail_angle_at_rest_attitude_is_setting(vehicle, tail_sim):
    """No pitch rate, no heave: theta_t = theta_ti (eq 5.15, thesis -16 deg,
    section 5.2.3) to 1e-12 rad, whatever the pitch attitude (the angle is
    relative to the body, not the horizon)."""
    sim = tail_sim
    for pitch_deg in (0.0, 8.0):
        sim.reset()
        fq, fv = sim.index.free_qpos, sim.index.free_qvel
        d = sim.data
        d.qpos[fq + 3:fq + 7] = quat_from_euler(0.0, math.radians(pitch_deg), 0.0)
        d.qvel[fv:fv + 3] = rotation_from_quat(d.qpos[fq + 3:fq + 7]) @ np.array([7.36, 0.0, 0.0])
        d.qvel[fv + 3:fv + 6] = 0.0
        mujoco.mj_forward(sim.model, d)
        sim.callback.compute()
        assert sim.callback.scalars[L.C_TAIL_ANGLE] == pytest.approx(math.radians(vehicle.tail.setting_deg),
                                                                     abs=1e-12)


# --------------------------------------------------------- callback life cycle

def test_callback_removed_after_a_run(vehicle):
    """docs/mujoco_conventions.md: the passive callback is process-global; a run
    installs it and removes it when it ends. Before: None; during (seen from
    on_step): the native cfunc, serving this data; after: None."""
    assert mujoco.get_mjcb_passive() is None
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.02))
    seen = []
    sim.run(progress=False, observer=EveryStep(
        lambda s: seen.append(native.is_ours(mujoco.get_mjcb_passive(), "passive") and native.registered(s.data))))
    assert seen and all(seen)
    assert mujoco.get_mjcb_passive() is None


def test_callback_removed_after_a_failed_run(vehicle):
    """docs/mujoco_conventions.md: the callback is removed also when the run fails.
    An exception raised from on_step propagates out of run() unchanged and
    leaves no callback installed."""
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.05))

    class Boom(Exception):
        pass

    def on_step(s):
        if s.data.time > 0.01:
            raise Boom("stop here")

    with pytest.raises(Boom, match="stop here"):
        sim.run(progress=False, observer=EveryStep(on_step))
    assert mujoco.get_mjcb_passive() is None


def test_concurrent_simulations_fly_as_if_alone(vehicle):
    """The native passive callback finds each data's buffers by its address
    (fwuav_mj.sim.native), so two simulations of different cases stepping in
    turn, both installed, give bit for bit the trajectories each gives
    alone; the callbacks stay installed until the last one is removed."""
    cfgs = [FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.2),
            FlightConfig.from_case(vehicle, "climb-3.5hz", duration_s=0.2, aero_model="unsteady")]
    alone = []
    for cfg in cfgs:
        sim = Simulation(vehicle, cfg)
        with sim:
            sim.advance(200)
        alone.append(np.concatenate([sim.data.qpos, sim.data.qvel, sim.data.act]))
    sims = [Simulation(vehicle, cfg) for cfg in cfgs]
    with sims[0], sims[1]:
        for _ in range(200):
            for sim in sims:
                sim.advance(1)
        assert mujoco.get_mjcb_passive() is not None
    assert mujoco.get_mjcb_passive() is None and mujoco.get_mjcb_act_dyn() is None
    for sim, ref in zip(sims, alone):
        np.testing.assert_array_equal(np.concatenate([sim.data.qpos, sim.data.qvel, sim.data.act]), ref)


def test_simulations_in_threads_fly_as_if_alone(vehicle):
    """Two simulations run in two threads at once (MuJoCo steps them
    natively; each thread installs and removes its data's registration)
    end bit for bit where each ends flown alone, and leave no callback."""
    import threading
    cfgs = [FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.5),
            FlightConfig.from_case(vehicle, "climb-3.5hz", duration_s=0.5)]
    alone = []
    for cfg in cfgs:
        sim = Simulation(vehicle, cfg)
        sim.run(progress=False)
        alone.append(np.concatenate([sim.data.qpos, sim.data.qvel]))
    sims = [Simulation(vehicle, cfg) for cfg in cfgs]
    threads = [threading.Thread(target=sim.run, kwargs=dict(progress=False)) for sim in sims]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert mujoco.get_mjcb_passive() is None and not native.any_registered()
    for sim, ref in zip(sims, alone):
        np.testing.assert_array_equal(np.concatenate([sim.data.qpos, sim.data.qvel]), ref)


def test_foreign_callback_is_refused(vehicle):
    """A passive callback that is not ours (a Python function) makes install
    raise CallbackBusyError with a one-line message naming the
    process-global callback; ours is not installed over it."""
    sim = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.01))

    def foreign(m, d):
        pass

    mujoco.set_mjcb_passive(foreign)
    try:
        with pytest.raises(CallbackBusyError) as err:
            sim.callback.install()
        msg = str(err.value)
        assert "process-global" in msg and "\n" not in msg
        assert mujoco.get_mjcb_passive() is foreign
    finally:
        mujoco.set_mjcb_passive(None)


# ------------------------------------------------------------------ the CLI

def _cli(*args, timeout=120):
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "fwuav_mj.cli", "fly", *args], cwd=ROOT,
                       capture_output=True, text=True, timeout=timeout)
    return p, time.perf_counter() - t0


def _all_numbers_finite_or_null(x):
    if isinstance(x, dict):
        return all(_all_numbers_finite_or_null(v) for v in x.values())
    if isinstance(x, list):
        return all(_all_numbers_finite_or_null(v) for v in x)
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return True
    return isinstance(x, (int, float)) and math.isfinite(x)


def test_diverging_run_reports_diverged(tmp_path):
    """A run that blows up (launched broadside, AoA 90 deg at 40 m/s: the
    fuselage spins past the 60 rad/s divergence limit within centiseconds)
    ends with status 'diverged' and a message saying so, a non-zero exit, a
    summary JSON that is strict JSON (no NaN/Infinity tokens) with every
    number finite or null, and it stops early: simulated time below the case's
    20 s."""
    out = tmp_path / "summary.json"
    p, _wall = _cli("--speed", "40", "--aoa", "90", "--quiet", "--no-log", "--summary-json", str(out))
    assert p.returncode != 0
    assert "Traceback" not in p.stderr
    text = out.read_text()

    def reject(token):
        raise AssertionError(f"non-finite JSON token {token}")

    s = json.loads(text, parse_constant=reject)
    assert s["status"] == "diverged"
    assert "diverged" in s["message"]
    assert _all_numbers_finite_or_null(s)
    assert s["duration_s"] < 20.0


@pytest.mark.parametrize("args,names", [
    (("--duration", "-1"), "duration"),
    (("--dt", "0"), "dt"),
    (("--dt", "0.02"), "dt"),
    (("--case", "nope"), "case"),
    (("--freq", "nan"), "freq"),
])
def test_bad_cli_values_give_one_line_errors(args, names):
    """Bad input (out of range, zero or too large timestep, unknown case,
    NaN) must give a non-zero exit status, exactly one line on stderr that
    names the offending option, and no Python traceback (README/CLI
    contract: bad input is a one-line error)."""
    p, _ = _cli(*args, "--quiet", timeout=60)
    assert p.returncode != 0
    assert "Traceback" not in p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, p.stderr
    assert names in lines[0]
