"""Body dynamics of the two inertia models (docs/model.md).

Rigid (thesis): one body of constant inertia; the wings move only
kinematically; their inertia force is eq 3.18, F_zwi = -m_w r phi_ddot (per
wing, along body z), in the force equations 5.2/5.16; the eq 5.7 CG shift
z = a phi_w (a = 0.053 cm/deg; the model's origin is the CG at phi_w = 0)
enters the moment arms of the wing forces (eq 5.5); eq 5.17 adds -q_dot I_yy
to M_y; section 5.1.3's pitch damping is the named option -C q.
Multibody: no external force means the CoM does not move (momentum).

phi_w(t) is eq 3.1 with the vehicle file's Fourier coefficients, its
derivatives written out here. Numbers come from the thesis and physics,
never from a run of the code.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from fwuav_mj.sim import layout as L
from fwuav_mj.sim import native
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.frames import quat_from_euler, rotation_from_quat
from fwuav_mj.sim.simulation import Simulation
from fwuav_mj.vehicle.mass import vehicle_inertia


@pytest.fixture(autouse=True)
def _no_callback_left_behind():
    """Hygiene only: a failing test must not leave MuJoCo's process-global
    passive callback installed for the next one."""
    yield
    if mujoco.get_mjcb_passive() is not None:
        mujoco.set_mjcb_passive(None)
        mujoco.set_mjcb_act_dyn(None)
        native.clear()


def flap(vehicle, t, f_hz):
    """Eq 3.1 and its analytic derivatives: (phi, phi_dot, phi_ddot), rad."""
    a = np.asarray(vehicle.kinematics.fourier_a_rad, float)
    b = np.asarray(vehicle.kinematics.fourier_b_rad, float)
    w = 2 * math.pi * f_hz
    t = np.asarray(t, float)
    p, pd, pdd = a[0] + 0 * t, 0 * t, 0 * t
    for k in range(1, len(a)):
        c, s = np.cos(k * w * t), np.sin(k * w * t)
        p = p + a[k] * c + b[k - 1] * s
        pd = pd + k * w * (-a[k] * s + b[k - 1] * c)
        pdd = pdd - (k * w) ** 2 * (a[k] * c + b[k - 1] * s)
    return p, pd, pdd


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


# ------------------------------------------------- eq 3.18 in free motion

def test_rigid_no_aero_moves_as_eq_3_18_alone(vehicle):
    """Rigid mode, aero and gravity off, V0 = 0 (trim-3hz at 3 Hz, theta0 =
    alpha0 = 4 deg), RK4 at dt = 2.5e-4 s for 2 s. The only load left is the
    wings' inertia force of eq 3.18 (it is not aerodynamic, so it must act
    with aero off), F(t) = -2 m_w r phi_ddot(t) z_b on the 0.336 kg body,
    through the CG (force equations 5.2/5.16), so no moment: the attitude
    stays theta0 and the CoM, starting at c0 with v0, follows the analytic
    double integral of the Fourier series
        c(t) = c0 + v0 t - (2 m_w r / m) (phi(t) - phi(0) - phi_dot(0) t) z_b,
    a 1.7 cm oscillation plus a drift of (2 m_w r / m) phi_dot(0) = 0.024 m/s
    (the run starts at rest with phi_dot(0) = 0.58 rad/s): |dev| < 1e-6 m over 2 s.

    Tolerance: RK4 on x'' = f(t) at this dt is < 1e-9 m; the placeholder
    wing masses (1e-7 kg = 3e-6 of the wings' 33 g) add their own hinge
    reaction, 3e-6 of the 0.08 m excursion, ~2.5e-7 m; 1e-6 m is 4x that.
    The pitch stays within 1e-5 rad of theta0 (the placeholders' effect, vs
    0.12 rad if eq 3.18 also pitched the body through the hinge's x offset)."""
    f = 3.0
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=2.0, dt_s=2.5e-4, aero=False, gravity=False,
                                 speed_mps=0.0, inertia="rigid", integrator="rk4")
    res = Simulation(vehicle, cfg).run(progress=False)
    assert res.status == "ok", res.message
    assert res.t_s[-1] == pytest.approx(2.0, abs=1e-9)
    theta0 = math.radians(4.0)
    assert res.pitch_rad[0] == pytest.approx(theta0, abs=1e-12)
    assert np.abs(res.pitch_rad - theta0).max() < 1e-5
    assert np.abs(res.roll_rad).max() < 1e-12 and np.abs(res.yaw_rad).max() < 1e-12

    z_b = np.array([-math.sin(theta0), 0.0, math.cos(theta0)])      # nose-up pitch theta0
    c = 2 * vehicle.wing.mass_kg * vehicle.wing.cg_from_hinge_m / vehicle.total_mass_kg
    t = res.t_s - res.t_s[0]
    p, _, _ = flap(vehicle, t, f)
    p0, pd0, _ = flap(vehicle, 0.0, f)
    expect = res.com_w_m[0] + np.outer(t, res.com_vel_w_mps[0]) - c * np.outer(p - p0 - pd0 * t, z_b)
    assert np.linalg.norm(res.com_vel_w_mps[0]) < 1e-9        # V0 = 0: starts at rest
    assert np.ptp(expect[:, 2]) > 0.05                         # the motion being checked is real
    dev = np.abs(res.com_w_m - expect).max()
    assert dev < 1e-6, f"CoM off the eq 3.18 trajectory by {dev:.3g} m"


# ----------------------------------------------- multibody: CoM stays put

def _flap_reaction_error_bound(vehicle, freq_hz, dt_s):
    """A-priori CoM error of the first-order (implicitfast) step on the wings'
    reaction (as tests/test_fly_physics.py): the reaction 2 m_w r phi_ddot_max
    is applied a step late, a velocity error dt x reaction / m oscillating at
    omega, so a position error of that over omega; 3x the estimate."""
    w = vehicle.wing
    a, b = vehicle.kinematics.fourier_a_rad, vehicle.kinematics.fourier_b_rad
    omega = 2 * math.pi * freq_hz
    phi_ddot_max = omega ** 2 * sum(k * k * math.hypot(a[k], b[k - 1]) for k in range(1, len(a)))
    reaction = 2 * w.mass_kg * w.cg_from_hinge_m * phi_ddot_max
    return 3.0 * dt_s * reaction / vehicle.total_mass_kg / omega


@pytest.mark.parametrize("integrator,dt,bound", [("implicitfast", 1e-3, None), ("rk4", 1e-4, 1e-6)])
def test_multibody_com_stays_put_without_external_force(vehicle, integrator, dt, bound):
    """Multibody, aero and gravity off, V0 = 0, 2 s of flapping at 3 Hz: the
    servo torques are internal, the vehicle starts at rest (reset cancels
    the wings' momentum), so its CoM must not move. implicitfast at
    dt = 1e-3 s: within the first-order bound of _flap_reaction_error_bound
    (~2e-3 m); RK4 at dt = 1e-4 s: < 1e-6 m (fourth order, ~6e-8 m expected)."""
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=2.0, dt_s=dt, aero=False, gravity=False,
                                 speed_mps=0.0, integrator=integrator)
    res = Simulation(vehicle, cfg).run(progress=False)
    assert res.status == "ok", res.message
    assert res.t_s[-1] == pytest.approx(2.0, abs=1e-9)
    assert np.linalg.norm(res.com_vel_w_mps[0]) < 1e-9
    if bound is None:
        bound = _flap_reaction_error_bound(vehicle, 3.0, dt)
    moved = np.abs(res.com_w_m - res.com_w_m[0]).max()
    assert moved < bound, f"CoM moved {moved:.3g} m (bound {bound:.3g} m)"


# ---------------------------------- held states: the kernel's rigid terms

@pytest.fixture(scope="module")
def rigid_sim(vehicle):
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.1, inertia="rigid")
    return Simulation(vehicle, cfg)


def _hold(sim, t, pos, euler, vel_w, omega_b):
    """Set a state (wings posed at phi_w(t)), forward, evaluate the loads."""
    m, d = sim.model, sim.data
    sim.reset()
    d.time = t
    fq, fv = sim.index.free_qpos, sim.index.free_qvel
    d.qpos[fq:fq + 3] = pos
    d.qpos[fq + 3:fq + 7] = quat_from_euler(*euler)
    d.qvel[fv:fv + 3] = vel_w
    d.qvel[fv + 3:fv + 6] = omega_b
    phi, phi_dot, _ = sim.kin.state(t)
    for j in ("flap_left", "flap_right"):
        d.qpos[m.joint(j).qposadr[0]] = phi
        d.qvel[m.joint(j).dofadr[0]] = phi_dot
    mujoco.mj_forward(m, d)
    sim.callback.compute()


STATES = [  # t, position, (roll, pitch, yaw), world velocity, body rates
    (0.041, (1.0, -2.0, 50.0), (0.05, 0.12, 0.3), (6.5, 0.4, -0.3), (0.2, -0.5, 0.1)),
    (0.137, (0.0, 0.0, 100.0), (-0.2, -0.1, 1.0), (5.0, -1.0, 0.8), (-0.3, 0.6, -0.4)),
    (0.290, (0.0, 0.0, 100.0), (0.0, 0.07, 0.0), (7.36, 0.0, 0.0), (0.0, -0.4, 0.0)),
]


@pytest.mark.parametrize("state", STATES)
def test_rigid_wing_wrench_is_strips_plus_eq_3_18_plus_eq_5_7(vehicle, rigid_sim, state):
    """For a held state (general attitude, speed and rates, t with phi_w != 0)
    each wing's row of the rigid kernel (force, torque about the point, point)
    is, built here from the per-strip outputs S_FX, S_FZ + S_AMZ (wing frame,
    strip at (0, side y, 0)) and the wing pose (fuselage pose turned about
    the hinge axis +-x by phi_w(t), hinge at the vehicle file's (x_h, +-y_h,
    z_h); MuJoCo's posed wing body must agree to 1e-12):
        point  = hinge,
        force  = F_aero + F_318,         F_318 = -m_w r phi_ddot z_b (eq 3.18),
        torque = sum r_k x f_k (about the hinge) + (CG - hinge) x F_318
                 - (dz z_b) x (F_aero + F_318),
    with CG the body origin (the vehicle CG) and dz = 0.053 cm/deg x phi_w
    = 0.0304 m/rad x phi_w (eq 5.7's slope; the CG rises with phi_w, so the
    arms about it shrink). Tolerance 1e-11 N, N m (round-off on ~1 N)."""
    t, pos, euler, vel, omega = state
    sim = rigid_sim
    _hold(sim, t, pos, euler, vel, omega)
    m, d = sim.model, sim.data
    fus = sim.fuselage_id
    Rf = d.xmat[fus].reshape(3, 3)
    x_cg = d.xpos[fus].copy()
    z_b = Rf[:, 2]
    phi, _, phi_ddot = flap(vehicle, t, 3.0)
    assert abs(phi) > 0.05
    assert sim.callback.scalars[L.C_PHI] == pytest.approx(phi, abs=1e-12)
    slope = vehicle.rigid.cg_shift_slope_cm_per_deg * 0.01 / math.radians(1.0)
    assert slope == pytest.approx(0.0303667, rel=1e-5)
    dz = slope * phi
    w = vehicle.wing
    st = sim.callback.stations
    wing = sim.wing
    for row, side, name in ((L.W_WING_L, +1, "wing_left"), (L.W_WING_R, -1, "wing_right")):
        Rw = Rf @ rot_x(side * phi)
        hinge = x_cg + Rf @ np.array([w.hinge_x_m, side * w.hinge_y_m, w.hinge_z_m])
        b = m.body(name).id
        np.testing.assert_allclose(d.xmat[b].reshape(3, 3), Rw, rtol=0, atol=1e-12)
        np.testing.assert_allclose(d.xpos[b], hinge, rtol=0, atol=1e-12)
        mask = wing.side == side
        f_loc = np.zeros((mask.sum(), 3))
        f_loc[:, 0] = st[L.S_FX, mask]
        f_loc[:, 2] = st[L.S_FZ, mask] + st[L.S_AMZ, mask]
        r_loc = np.zeros((mask.sum(), 3))
        r_loc[:, 1] = side * wing.span_y_m[mask]
        f_w = f_loc @ Rw.T
        F_aero = f_w.sum(axis=0)
        tau_strips = np.cross(r_loc @ Rw.T, f_w).sum(axis=0)
        F_318 = -w.mass_kg * w.cg_from_hinge_m * phi_ddot * z_b
        F = F_aero + F_318
        tau = tau_strips + np.cross(x_cg - hinge, F_318) - np.cross(dz * z_b, F)
        got = sim.callback.wrench[row]
        assert np.linalg.norm(F_aero) > 0.1      # the aero part is present
        np.testing.assert_allclose(got[6:9], hinge, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got[0:3], F, rtol=0, atol=1e-11)
        np.testing.assert_allclose(got[3:6], tau, rtol=0, atol=1e-11)


def test_rigid_eq_3_18_gives_no_moment_about_the_cg_and_acts_with_aero_off(vehicle):
    """Rigid, aero off, a held state: each wing row is eq 3.18 alone, force
    -m_w r phi_ddot z_b (33 g, r = 0.212 m; 1.38 N at t = 0.01 s, 3 Hz), and its moment
    about the vehicle CG, torque + (point - CG) x force, is zero (force
    equation only; the eq 5.7 term -(dz z_b) x F vanishes for F along z_b),
    1e-12 N m. Tail and fuselage rows are zero (aero off)."""
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.1, inertia="rigid", aero=False)
    sim = Simulation(vehicle, cfg)
    t = 0.01
    _hold(sim, t, (0.0, 0.0, 100.0), (0.1, 0.2, -0.3), (6.0, 0.5, -0.5), (0.3, -0.4, 0.2))
    _, _, phi_ddot = flap(vehicle, t, 3.0)
    fus = sim.fuselage_id
    z_b = sim.data.xmat[fus].reshape(3, 3)[:, 2]
    x_cg = sim.data.xpos[fus]
    F_318 = -vehicle.wing.mass_kg * vehicle.wing.cg_from_hinge_m * phi_ddot * z_b
    assert np.linalg.norm(F_318) > 1.0
    for row in (L.W_WING_L, L.W_WING_R):
        got = sim.callback.wrench[row]
        np.testing.assert_allclose(got[0:3], F_318, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got[3:6] + np.cross(got[6:9] - x_cg, got[0:3]), 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim.callback.wrench[L.W_TAIL, 0:6], 0.0, rtol=0, atol=0)
    np.testing.assert_allclose(sim.callback.wrench[L.W_FUS, 0:6], 0.0, rtol=0, atol=0)


def test_rigid_symmetric_flight_wings_give_pitch_moment_only(vehicle, rigid_sim):
    """Eqs 5.3-5.5: in symmetric flight (wings level, no sideslip, only a
    pitch rate) the two wings' moments about the CG cancel in roll and yaw,
    M_X = M_Z = 0 (1e-12 of the pitching moment), and M_Y != 0 (body axes)."""
    sim = rigid_sim
    _hold(sim, 0.041, (0.0, 0.0, 100.0), (0.0, 0.08, 0.0),
          rotation_from_quat(quat_from_euler(0.0, 0.08, 0.0)) @ np.array([7.0, 0.0, -0.2]), (0.0, -0.3, 0.0))
    d = sim.data
    fus = sim.fuselage_id
    Rf = d.xmat[fus].reshape(3, 3)
    M = np.zeros(3)
    for row in (L.W_WING_L, L.W_WING_R):
        wr = sim.callback.wrench[row]
        M += wr[3:6] + np.cross(wr[6:9] - d.xpos[fus], wr[0:3])
    M_b = Rf.T @ M
    assert abs(M_b[1]) > 1e-3
    assert abs(M_b[0]) < 1e-12 * max(1.0, abs(M_b[1])) + 1e-13
    assert abs(M_b[2]) < 1e-12 * max(1.0, abs(M_b[1])) + 1e-13


# --------------------------------------------------------- damping options

@pytest.mark.parametrize("inertia", ["rigid", "multibody"])
def test_pitch_rate_damping_is_minus_c_q(vehicle, inertia):
    """--pitch-rate-damping C (section 5.1.3's damping, as -C q): for a held
    state with body rates (0.3, -0.8, 0.2) rad/s the fuselage row's torque is
    -C q y_b with q = omega . y_b = -0.8 rad/s (a nose-down rate, body y
    left), C = 0.5 N m s/rad: 0.4 N m about y_b, to 1e-14 N m; it opposes the
    rotation (M . omega = -C q^2 < 0). With the callback installed the loads
    reach MuJoCo: qfrc_passive on the free joint's rotational dofs (body axes)
    changes by exactly (0, -C q, 0) between C = 0.5 and C = 0, 1e-12, and no
    other dof changes."""
    C = 0.5
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.1, inertia=inertia, pitch_rate_damping_nms=C)
    sim = Simulation(vehicle, cfg)
    omega_b = np.array([0.3, -0.8, 0.2])
    euler = (0.1, 0.2, 0.4)
    R = rotation_from_quat(quat_from_euler(*euler))
    _hold(sim, 0.05, (0.0, 0.0, 100.0), euler, R @ np.array([6.0, 0.0, 0.0]), omega_b)
    y_b = sim.data.xmat[sim.fuselage_id].reshape(3, 3)[:, 1]
    q = omega_b[1]
    tau = sim.callback.wrench[L.W_FUS, 3:6]
    np.testing.assert_allclose(tau, -C * q * y_b, rtol=0, atol=1e-14)
    assert tau @ (R @ omega_b) < 0.0

    m, d = sim.model, sim.data
    fv = sim.index.free_qvel
    with sim:
        mujoco.mj_forward(m, d)
        with_c = d.qfrc_passive.copy()
        sim.callback.prm[L.P_PITCH_DAMPING] = 0.0
        try:
            mujoco.mj_forward(m, d)
        finally:
            sim.callback.prm[L.P_PITCH_DAMPING] = C
        without = d.qfrc_passive.copy()
    expect = np.zeros(m.nv)
    expect[fv + 3:fv + 6] = (0.0, -C * q, 0.0)
    np.testing.assert_allclose(with_c - without, expect, rtol=0, atol=1e-12)


def _rigid_accel(vehicle, omega_b, M_b, eq517):
    """Rigid body (aero and gravity off): body-axes angular acceleration under
    an applied body moment M_b at rates omega_b. The callback is installed:
    the eq 5.17 option is the model's doubled I_yy plus the kernel's
    gyroscopic correction."""
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.1, inertia="rigid", aero=False,
                                 gravity=False, speed_mps=0.0, pitch_damping_eq517=eq517)
    sim = Simulation(vehicle, cfg)
    m, d = sim.model, sim.data
    fv = sim.index.free_qvel
    d.qvel[:] = 0.0
    d.qvel[fv + 3:fv + 6] = omega_b
    d.qfrc_applied[:] = 0.0
    d.qfrc_applied[fv + 3:fv + 6] = M_b
    with sim:
        mujoco.mj_forward(m, d)
    return d.qacc[fv + 3:fv + 6].copy()


def _thesis_accel(I, omega, M, eq517):
    """Eq 4.12 (with eq 5.17's -q_dot I_yy added to M_y when eq517): solve
    I w_dot = M - w x I w - [eq517] I_yy w_dot_y e_y. In z-up body axes the
    term keeps its form (q_NED = -w_y and e_y,NED = -e_y)."""
    A = I.copy()
    if eq517:
        A[1, 1] += I[1, 1]
    return np.linalg.solve(A, M - np.cross(omega, I @ omega))


def test_eq_5_17_pitch_equation(vehicle):
    """Eq 5.17 in eq 4.12: I_yy q_dot = M_y - q_dot I_yy - (w x I w)_y, i.e.
    q_dot = (M_y - r p (I_xx - I_zz)) / (2 I_yy). The rigid model with
    pitch_damping_eq517 must give that pitch acceleration for a general
    state (rates (0.7, -1.2, 0.9) rad/s, moment (1e-3, 2e-3, -1e-3) N m), and
    without the option the plain eq 4.12 in all three axes, to 1e-5
    relative (the placeholder wings add ~1e-6 of the inertia)."""
    I = vehicle_inertia(vehicle)
    omega = np.array([0.7, -1.2, 0.9])
    M = np.array([1e-3, 2e-3, -1e-3])
    plain = _rigid_accel(vehicle, omega, M, False)
    np.testing.assert_allclose(plain, _thesis_accel(I, omega, M, False), rtol=1e-5, atol=1e-9)
    damped = _rigid_accel(vehicle, omega, M, True)
    expect = _thesis_accel(I, omega, M, True)
    assert expect[1] == pytest.approx((M[1] - omega[2] * omega[0] * (I[0, 0] - I[2, 2])) / (2 * I[1, 1]), rel=1e-12)
    assert damped[1] == pytest.approx(expect[1], rel=1e-5)


def test_eq_5_17_leaves_roll_and_yaw_equations_alone(vehicle):
    """Eq 5.17 changes only M_y; eq 4.12's roll and yaw rows keep I_yy in
    their gyroscopic terms: I_xx p_dot = M_x - q r (I_zz - I_yy), I_zz r_dot
    = M_z - p q (I_yy - I_xx) (I_xz = 0 here). Doubling I_yy instead
    (fwuav_mj.sim.model, "eq 5.17's -q_dot I_yy moment is I_yy doubled") also
    doubles I_yy in those terms, adding q r I_yy / I_xx to p_dot and
    -p q I_yy / I_zz to r_dot: at (p, q, r) = (0.7, -1.2, 0.9) rad/s that is
    -0.86 and +0.39 rad/s^2: the model gives (0.31, 0.17) rad/s^2 where eqs
    4.12 + 5.17 give (1.17, -0.22) rad/s^2. Tolerance
    1e-5 relative + 1e-6 rad/s^2. (Equivalent only when q r = p q = 0, e.g.
    the symmetric thesis cases.)"""
    I = vehicle_inertia(vehicle)
    omega = np.array([0.7, -1.2, 0.9])
    M = np.array([1e-3, 2e-3, -1e-3])
    damped = _rigid_accel(vehicle, omega, M, True)
    expect = _thesis_accel(I, omega, M, True)
    np.testing.assert_allclose(damped[[0, 2]], expect[[0, 2]], rtol=1e-5, atol=1e-6)
