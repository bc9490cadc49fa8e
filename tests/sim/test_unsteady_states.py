"""The unsteady model's aerodynamic states inside MuJoCo (--aero unsteady).

The lag and stall states of every strip (aero.unsteady: two lag angles and
the attached fraction f, 3 x 2N) are the activations of one zero-gain
actuator, "aero_states" (fwuav_mj.sim.model.add_aero_states), whose rates the
act_dyn callback supplies (fwuav_mj.sim.callback). MuJoCo facts relied on
(MuJoCo documentation, Computation / Simulation pages): activations are part
of the integration state that mj_getState / mj_setState carry; with
implicitfast they advance by explicit Euler, act += dt act_dot; with RK4 by
the classic Butcher tableau, stages at t, t + h/2, t + h/2, t + h with weights
1/6, 1/3, 1/3, 1/6; a user-dynamics actuator with zero gain and bias exerts
no force. The references are these facts, Goman-Khrabrov's bound 0 <= f <= 1
and, with the aerodynamics off, the thesis model's own flight.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from aero.lag import LAG_A2, LAG_B1, LAG_WAKE
from aero.polar import PL_SEP, PL_WIDTH
from aero.unsteady import N_STATES, U_TOL, X_ATTACHED, X_LAG1, X_LAG2
from fwuav_mj.sim import layout as L
from fwuav_mj.sim import native
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.model import AERO_STATES_ACTUATOR
from fwuav_mj.sim.simulation import Simulation

INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION


@pytest.fixture(autouse=True)
def _no_callback_left_behind():
    """Hygiene only: a failing test must not leave MuJoCo's process-global
    passive or act_dyn callback installed for the next one."""
    yield
    mujoco.set_mjcb_passive(None)
    mujoco.set_mjcb_act_dyn(None)


def _sim(vehicle, **overrides):
    cfg = dict(aero_model="unsteady", duration_s=0.5)
    cfg.update(overrides)
    return Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", **cfg))


def _states(sim):
    """d.act's unsteady states as (N_STATES, 2N), a view."""
    a = sim.index.aero_states
    adr, num = int(sim.model.actuator_actadr[a]), int(sim.model.actuator_actnum[a])
    return sim.data.act[adr:adr + num].reshape(N_STATES, -1)


def _record(sim, steps):
    """Step as Simulation.run does (sim.advance) and keep d.act and d.qpos after each step."""
    d = sim.data
    act, qpos = np.empty((steps, sim.model.na)), np.empty((steps, sim.model.nq))
    for i in range(steps):
        sim.advance(1)
        act[i], qpos[i] = d.act, d.qpos
    return act, qpos


# ---------------------------------------------------------------- (a) model

@pytest.mark.parametrize("strips", [None, 8])
def test_states_are_activations_of_a_zero_gain_actuator(vehicle, strips):
    """--aero unsteady: the model has na = 3 x 2N activations, N the strips per
    wing (the vehicle file's 50, or --strips 8), all on the actuator named
    "aero_states" (user dynamics, gain and bias 0); its actuator_force is
    exactly 0 at every step of a 0.2 s flight. The thesis model has no such
    actuator and na = 0."""
    n = 2 * (strips if strips is not None else vehicle.wing.strips_per_wing)
    sim = _sim(vehicle, strips=strips)
    m, d = sim.model, sim.data
    a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, AERO_STATES_ACTUATOR)
    assert AERO_STATES_ACTUATOR == "aero_states" and a >= 0
    assert m.na == 3 * n
    assert m.actuator_actnum[a] == 3 * n and m.actuator_actadr[a] == 0
    assert m.actuator_dyntype[a] == mujoco.mjtDyn.mjDYN_USER
    assert np.all(m.actuator_gainprm[a] == 0.0) and np.all(m.actuator_biasprm[a] == 0.0)
    force = []
    with sim.callback:
        for _ in range(200):
            sim.advance(1)
            force.append(d.actuator_force[a])
    assert np.all(np.array(force) == 0.0)
    thesis = _sim(vehicle, aero_model="thesis", strips=strips)
    assert thesis.model.na == 0
    assert mujoco.mj_name2id(thesis.model, mujoco.mjtObj.mjOBJ_ACTUATOR, AERO_STATES_ACTUATOR) == -1


def test_start_is_settled_lag_states_at_rest(vehicle):
    """After reset the states are at rest for the starting flow
    (AeroCallback.settle_states), and f in [0, 1]. The vortex wake's filters
    (the shipped lag) hold the circulation, z_m = Gamma, so dz_m/dt =
    (U / l_m) (Gamma - z_m) = 0; Gamma depends on the states, and the
    settling's 40 fixed-point passes (each shrinks the error about 0.4 times)
    leave Gamma - z_m below 1e-8 of the largest circulation (measured
    1e-15), evaluated at the settled states. A
    per-strip angle lag (finite-span) holds x_i = A_i alpha_qs, so that
    dx_i/dt = b_i (2V/c) (A_i alpha_qs - x_i) = 0 exactly (alpha_qs depends
    on the motion only)."""
    sim = _sim(vehicle)
    assert sim.wing.lag[LAG_WAKE] == 1.0
    sim.callback.compute()                       # stations and rates at the settled states
    x = _states(sim)
    gamma = sim.callback.stations[L.S_GAMMA]
    scale = np.abs(gamma).max()
    rate_scale = scale * 7.0 * sim.wing.lag[LAG_B1]           # U / l_1 Gamma at about 7 m/s
    for row in (X_LAG1, X_LAG2):
        np.testing.assert_allclose(x[row], gamma, rtol=0, atol=1e-8 * scale)
        np.testing.assert_allclose(sim.callback.rates[row], 0.0, rtol=0, atol=1e-8 * rate_scale)
    assert np.all((x[X_ATTACHED] >= 0.0) & (x[X_ATTACHED] <= 1.0))
    sim = _sim(vehicle.replace(**{"unsteady.wake_lag": "finite-span"}))
    x = _states(sim)
    lag = sim.wing.lag
    aqs = sim.callback.stations[L.S_AQS]
    np.testing.assert_array_equal(x[X_LAG1], lag[0] * aqs)
    np.testing.assert_array_equal(x[X_LAG2], lag[1] * aqs)
    assert np.all(sim.callback.rates[X_LAG1] == 0.0) and np.all(sim.callback.rates[X_LAG2] == 0.0)


# ------------------------------------------------------ (b) get / set state

# The unsteady lifting line warm-starts from its last angle corrections (2N),
# kept in d.userdata (layout.H_WARM), which mjSTATE_INTEGRATION and
# mj_resetData cover.


def _warm_start(sim):
    """A view of the lifting line's warm start (the 2N angle corrections)."""
    cb, n = sim.callback, sim.wing.n_stations
    a = int(cb.ints[L.H_WARM])
    return sim.data.userdata[a:a + n]


def _replay(sim, warm):
    """Fly 150 steps, save the MuJoCo integration state (and the lifting
    line's warm start), fly 200 steps recording act and qpos, restore with
    mj_setState, fly the 200 steps again; returns both records. warm: after
    mj_setState, the warm start is "as-left" (whatever mj_setState leaves),
    "restored" (the saved one put back) or "cold" (zeros)."""
    m, d, cb = sim.model, sim.data, sim.callback
    with cb:
        sim.advance(150)
        state = np.empty(mujoco.mj_stateSize(m, INTEGRATION))
        mujoco.mj_getState(m, d, state, INTEGRATION)
        saved = _warm_start(sim).copy()
        first = _record(sim, 200)
        mujoco.mj_setState(m, d, state, INTEGRATION)
        if warm == "restored":
            _warm_start(sim)[:] = saved
        elif warm == "cold":
            _warm_start(sim)[:] = 0.0
        second = _record(sim, 200)
    return first, second


def test_states_survive_get_and_set_state_bit_for_bit(vehicle):
    """mj_getState(mjSTATE_INTEGRATION) after 150 steps, 200 steps recorded,
    mj_setState and the same 200 steps again: the act and qpos trajectories
    are equal bit for bit (a state restored is the same flight)."""
    (act1, q1), (act2, q2) = _replay(_sim(vehicle), warm="as-left")
    np.testing.assert_array_equal(act2, act1)
    np.testing.assert_array_equal(q2, q1)


def test_states_and_warm_start_restored_repeat_the_flight_bit_for_bit(vehicle):
    """As above, with the lifting line's warm start (the angle corrections,
    the one thing the aero callback carries from one evaluation to the next)
    put back together with the MuJoCo state: act and qpos repeat bit for bit.
    Where the warm start is outside MuJoCo's state this pins the difference of
    the test above on it alone: the activations themselves survive
    mj_getState / mj_setState exactly."""
    (act1, q1), (act2, q2) = _replay(_sim(vehicle), warm="restored")
    np.testing.assert_array_equal(act2, act1)
    np.testing.assert_array_equal(q2, q1)


def _tolerance_bounds(sim, tol):
    """A-priori size of the effect of the lifting line's tolerance on the
    200-step (T = 0.2 s) replay: each evaluation leaves a section c_l residual
    <= tol, so the two flights' c_l differ by up to 2 tol and their effective
    angles by 2 tol / a0. The attached fraction follows f_static, whose
    steepest slope is (1 + e^(-a1/S)) / (4 S) (at |a'| = a1): df <= that x
    2 tol / a0, x 10 for margin. The force difference is at most
    dF = 2 tol q S_wings (q at V0 plus the tip's flap speed); over T it moves
    the vehicle by dF T^2 / (2 m) and turns it by dF (b/2) T^2 / (2 I_xx)
    (the roll arm, the largest): the qpos bound is the larger, in m or rad."""
    v, w = sim.vehicle, sim.wing
    p = w.polar_vec
    a1, S = p[PL_SEP], p[PL_WIDTH]
    steepest = (1.0 + math.exp(-a1 / S)) / (4.0 * S)
    d_act = 10.0 * steepest * 2.0 * tol / w.polar.lift_slope_per_rad
    kin = v.kinematics
    omega = 2.0 * math.pi * sim.config.freq_hz
    phi_dot = omega * sum(k * math.hypot(kin.fourier_a_rad[k], kin.fourier_b_rad[k - 1])
                          for k in range(1, len(kin.fourier_a_rad)))
    speed = sim.config.speed_mps + phi_dot * w.line.semi_span_m
    q = 0.5 * v.environment.air_density_kgpm3 * speed ** 2
    dF = 2.0 * tol * q * float(np.sum(w.chord_m * w.width_m))
    T = 0.2
    d_qpos = max(dF * T ** 2 / (2.0 * v.total_mass_kg),
                 dF * w.line.semi_span_m * T ** 2 / (2.0 * v.vehicle.inertia_xx_kgm2))
    return d_act, d_qpos


def test_a_cold_warm_start_changes_the_flight_only_to_the_lifting_line_tolerance(vehicle):
    """What holds whatever the warm start: the replay after mj_setState with
    the lifting line cold-started (corrections zero) differs from the first
    flight only by lifting-line-tolerance effects. With the vehicle file's
    tolerance (1e-3) and with 1e-9 (100 iterations), |d act| and |d qpos|
    stay below the a-priori bounds of _tolerance_bounds (which scale with the
    tolerance), and the differences shrink with the tolerance: those at 1e-9
    are at most 30 x 1e-6 of those at 1e-3 (the iterations stop anywhere
    below the tolerance, so the factor is not exactly 1e-6). (This is
    also the size of the difference a warm start outside MuJoCo's state
    would leave after mj_setState.)"""
    diffs = {}
    for tol, iterations in ((1e-3, None), (1e-9, 100)):
        v = vehicle
        if iterations is not None:
            v = vehicle.replace(**{"unsteady.lifting_line_tolerance": tol,
                                   "unsteady.lifting_line_max_iterations": iterations})
        sim = _sim(v)
        assert sim.wing.solver[U_TOL] == tol
        (act1, q1), (act2, q2) = _replay(sim, warm="cold")
        d_act, d_q = float(np.abs(act2 - act1).max()), float(np.abs(q2 - q1).max())
        bound_act, bound_q = _tolerance_bounds(sim, tol)
        assert d_act <= bound_act and d_q <= bound_q
        diffs[tol] = (d_act, d_q)
    assert diffs[1e-9][0] <= 30.0 * 1e-6 * diffs[1e-3][0]
    assert diffs[1e-9][1] <= 30.0 * 1e-6 * diffs[1e-3][1] + 1e-15


@pytest.mark.parametrize("model", ["thesis", "unsteady"])
def test_reset_repeats_the_flight(vehicle, model):
    """A Simulation flown, reset() and flown again flies the same flight bit
    for bit (reset() is the initial state of the config at t = 0): the CoM
    track of two 0.3 s trim-3hz runs is equal."""
    sim = _sim(vehicle, aero_model=model, duration_s=0.3)
    first = sim.run(progress=False)
    sim.reset()
    second = sim.run(progress=False)
    np.testing.assert_array_equal(second.com_w_m, first.com_w_m)


# ------------------------------------------------- (c) MuJoCo integrates them

def test_implicitfast_advances_the_states_by_euler(vehicle):
    """implicitfast, dt = 1 ms, one flap cycle (0.34 s): each step advances
    d.act by dt times the rates the aero kernel computed at the step's start
    (MuJoCo's explicit Euler for activations), bit for bit; the lag and stall
    states change (not constant), stay finite, f stays in [0, 1], and the
    finite-span lag's second state (A2 = 0: one state, DeLaurier) stays 0."""
    sim = _sim(vehicle, integrator="implicitfast", dt_s=1e-3)
    d, dt = sim.data, sim.config.dt_s
    steps = int(round(0.34 / dt))
    hist = np.empty((steps + 1, sim.model.na))
    hist[0] = d.act
    with sim.callback:
        for i in range(steps):
            before = d.act.copy()
            sim._begin_step()                       # the passive callback: the rates at this state
            rates = sim.callback.rates.reshape(-1).copy()
            sim._end_step()
            np.testing.assert_array_equal(d.act, before + dt * rates)
            hist[i + 1] = d.act
    _check_evolved(sim, hist)


def test_rk4_advances_the_states_by_classic_rk4(vehicle):
    """RK4, dt = 2.5e-4 s, one flap cycle: the act_dyn callback is called at
    the stage times t, t + h/2, t + h/2, t + h of each step and the step
    advances d.act by h (k1 + 2 k2 + 2 k3 + k4) / 6 of the rates it gave, to
    1e-15 (rounding of the weighted sum); the states change, stay finite,
    f in [0, 1]."""
    sim = _sim(vehicle, integrator="rk4", dt_s=2.5e-4)
    d, h = sim.data, sim.config.dt_s
    steps = int(round(0.34 / h))
    hist = np.empty((steps + 1, sim.model.na))
    hist[0] = d.act
    calls = []
    with sim.callback:
        assert native.is_ours(mujoco.get_mjcb_act_dyn())
        inner = native.act_dyn_pointer()      # the native act_dyn (fwuav_mj.sim.native): a C function pointer

        def spy(m, dd, i):
            out = inner(m._address, dd._address, i)
            calls.append((dd.time, dd.act_dot.copy()))
            return out

        mujoco.set_mjcb_act_dyn(spy)
        for i in range(steps):
            calls.clear()
            before, t0 = d.act.copy(), d.time
            sim.advance(1)
            (t1, k1), (t2, k2), (t3, k3), (t4, k4) = calls[-4:]
            np.testing.assert_allclose([t1 - t0, t2 - t0, t3 - t0, t4 - t0], [0.0, h / 2, h / 2, h], rtol=0, atol=1e-15)
            np.testing.assert_allclose(d.act, before + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), rtol=0, atol=1e-15)
            hist[i + 1] = d.act
    _check_evolved(sim, hist)


def _check_evolved(sim, hist):
    n = sim.wing.n_stations
    x = hist.reshape(hist.shape[0], N_STATES, n)
    assert np.all(np.isfinite(hist))
    assert np.all(np.ptp(x[:, X_LAG1], axis=0) > 1e-4)          # m^2/s (rad): the lag follows the flapping
    assert np.all(np.ptp(x[:, X_ATTACHED], axis=0) > 1e-4)
    assert np.all((x[:, X_ATTACHED] >= 0.0) & (x[:, X_ATTACHED] <= 1.0))
    if sim.wing.lag[LAG_A2] == 0.0 and sim.wing.lag[LAG_WAKE] == 0.0:     # a one-state angle lag
        assert np.all(x[:, X_LAG2] == 0.0)


# ---------------------------------------------------------- (d) in vacuum

@pytest.mark.parametrize("integrator,dt", [("implicitfast", 1e-3), ("rk4", 2.5e-4)])
def test_in_vacuum_the_unsteady_model_flies_as_the_thesis_model(vehicle, integrator, dt):
    """Aero and gravity off (a flapping vehicle in vacuum, trim-3hz's 6 m/s
    start): over 0.5 s the qpos and qvel trajectories with --aero unsteady
    equal the thesis model's bit for bit. With the loads off the new code
    (the aero_states actuator, its 300 activations, the act_dyn callback)
    adds no force and changes no arithmetic of the multibody dynamics. Both
    models fly the same vehicle values: the unsteady model's own calibrated
    values ([unsteady_calibrated]: wing position, tail setting, twist) are
    given to the thesis model too, since they move the wings' mass and the
    tail servo's target."""
    unsteady = vehicle.for_model("unsteady")
    thesis = vehicle.replace(**{k: p.value for k, p in vehicle.model_params.get("unsteady", {}).items()})
    for name in ("wing", "twist", "tail", "fuselage", "vehicle", "kinematics", "actuators", "environment"):
        assert getattr(thesis, name) == getattr(unsteady, name)
    runs = []
    for v, model in ((thesis, "thesis"), (unsteady, "unsteady")):
        sim = _sim(v, aero_model=model, aero=False, gravity=False, integrator=integrator, dt_s=dt)
        assert sim.vehicle.aero_model == model
        d = sim.data
        steps = sim.steps()
        q, w = np.empty((steps, sim.model.nq)), np.empty((steps, sim.model.nv))
        with sim.callback:
            for i in range(steps):
                sim.advance(1)
                q[i], w[i] = d.qpos, d.qvel
        runs.append((q, w))
    (q0, w0), (q1, w1) = runs
    np.testing.assert_array_equal(q1, q0)
    np.testing.assert_array_equal(w1, w0)


def test_logged_lag_angle_of_the_vortex_wake_is_its_upwash_angle(vehicle):
    """A /wings/strips sample's lag angle (section_kernel.capture_strips)
    with the vortex wake is its upwash angle sum_m C_m (z_m - Gamma) / V
    (aero.wake), to 1e-12 of its scale, on states away from rest; for the
    per-strip lag it stays x1 + x2."""
    from aero.wake import N_FILTERS, kept_matrix
    from fwuav_mj.sim.section_kernel import capture_strips

    sim = _sim(vehicle)
    wing, cb = sim.wing, sim.callback
    n = wing.n_stations
    states = np.ascontiguousarray(_states(sim).copy())
    states[:2] *= np.random.default_rng(11).uniform(0.8, 1.2, (2, n))
    stations = cb.stations.copy()
    row = np.empty((L.N_STRIP_LOG, n))
    capture_strips(row, stations, wing.chord_m, states, 1.225, wing.wake_v, wing.wake_ut)
    gamma, v = stations[L.S_GAMMA], stations[L.S_V]
    up = sum(kept_matrix(wing.wake_v[m], wing.wake_ut[m]) @ (states[m] - gamma) for m in range(N_FILTERS)) / v
    np.testing.assert_allclose(row[L.SL_LAG], up, rtol=0, atol=1e-12 * np.abs(up).max())
    assert np.abs(up).max() > 1e-4                       # rad: a real upwash, not a zero
    capture_strips(row, stations, wing.chord_m, states, 1.225, wing.wake_v[:, :, :0], wing.wake_ut[:, :, :, :0])
    np.testing.assert_array_equal(row[L.SL_LAG], states[0] + states[1])
