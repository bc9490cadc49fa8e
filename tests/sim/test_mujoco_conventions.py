"""The MuJoCo facts the aero kernel relies on, checked against MuJoCo itself.

docs/the docstring of fwuav_mj/aero_kernel.py
state these facts; every test here compares the kernel's use of them with an
independent MuJoCo computation (mj_objectVelocity, mj_jac, mj_applyFT, or a
central finite difference of positions advanced with mj_integratePos, which is
how mj_step itself advances qpos with qvel):

- xpos[b], xmat[b]: body frame origin and body-to-world rotation (row-major).
- cvel[b] = [omega; v] in world axes, with v the velocity of the point of b
  that is at subtree_com[body_rootid[b]]: a point p of b moves with
  v + omega x (p - subtree_com[root]).
- free joint: qpos[0:3] world position, qpos[3:7] quaternion (w, x, y, z),
  qvel[0:3] world linear velocity of the body origin, qvel[3:6] angular
  velocity in the body's own axes.
- a wrench (f at point p, tau) on body b does generalized work J^T [f; tau],
  which is what mj_applyFT adds to its target.

A "random-ish" state is used throughout: the fuselage translating, rolled,
pitched, yawed and rotating about all three axes, the two wings at different
flap angles and rates, the tail deflected and moving, so that no term of the
velocity composition can vanish by symmetry.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from fwuav_mj.sim import kernel as K
from fwuav_mj.sim import layout as L
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.frames import euler_from_quat, pitch_from_quat, quat_from_euler, rotation_from_quat
from fwuav_mj.sim.index import dof_chain
from fwuav_mj.sim.simulation import Simulation

BODIES = ("fuselage", "wing_left", "wing_right", "tail")


@pytest.fixture(scope="module")
def sim(vehicle):
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.1, dt_s=1e-3)
    return Simulation(vehicle, cfg)


def _set_random_state(sim):
    """Fuselage moving and rotating in 3D, wings and tail at unequal angles/rates."""
    m, d = sim.model, sim.data
    sim.reset()
    d.time = 0.0123
    fq, fv = sim.index.free_qpos, sim.index.free_qvel
    d.qpos[fq:fq + 3] = (1.3, -0.4, 57.0)
    d.qpos[fq + 3:fq + 7] = quat_from_euler(0.31, 0.17, -0.52)
    d.qvel[fv:fv + 3] = (6.7, 0.9, -1.1)          # world linear
    d.qvel[fv + 3:fv + 6] = (0.8, -1.3, 0.6)      # body angular
    d.qpos[sim.index.flap_qpos] = (0.35, -0.22)
    d.qvel[sim.index.flap_qvel] = (4.1, -2.7)
    d.qpos[sim.index.tail_qpos] = math.radians(-12.0)
    d.qvel[sim.index.tail_qvel] = 0.9
    mujoco.mj_forward(m, d)


def _posed_at_plus_minus_h(m, d, h):
    """Two MjData at qpos advanced by +h and -h along qvel with
    mj_integratePos (what mj_step does with qvel), kinematics computed."""
    out = []
    for sgn in (+1.0, -1.0):
        d2 = mujoco.MjData(m)
        d2.qpos[:] = d.qpos
        mujoco.mj_integratePos(m, d2.qpos, d.qvel, sgn * h)
        mujoco.mj_kinematics(m, d2)
        out.append(d2)
    return out


def _point_fd_velocity(m, d, body_id, r_local, h=1e-6):
    """Central difference of the world position of a point fixed in body_id:
    the physical velocity MuJoCo simulates, computed without cvel."""
    plus, minus = (d2.xpos[body_id] + d2.xmat[body_id].reshape(3, 3) @ r_local
                   for d2 in _posed_at_plus_minus_h(m, d, h))
    return (plus - minus) / (2 * h)


def _body_fd_rotation_rate(m, d, body_id, h=1e-6):
    """World angular velocity of body_id from a central difference of xmat."""
    R = [d2.xmat[body_id].reshape(3, 3).copy() for d2 in _posed_at_plus_minus_h(m, d, h)]
    W = (R[0] - R[1]) / (2 * h) @ d.xmat[body_id].reshape(3, 3).T   # = [omega]x
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def test_cvel_is_omega_and_velocity_at_root_subtree_com(sim):
    """cvel[b] = [omega; v at subtree_com[root]] (docs/mujoco_conventions.md).

    For every body, v_origin = cvel[b,3:] + cvel[b,:3] x (xpos[b] -
    subtree_com[root]) must equal mj_objectVelocity's linear velocity of the
    body frame (mjOBJ_XBODY, world orientation; mjOBJ_BODY is the same at the
    body's centre of mass xipos), and cvel[b,:3] its angular velocity, to
    1e-12 (same numbers rearranged, round-off only, velocities ~ 10 m/s).
    Independently, both must equal a central finite difference of the body
    origin and of xmat (h = 1e-6 s, truncation O(h^2 |a|) ~ 1e-10, round-off
    ~ 1e-16 * 57 m / 1e-6 s ~ 1e-8), to 1e-6.
    """
    _set_random_state(sim)
    m, d = sim.model, sim.data
    for name in BODIES:
        b = m.body(name).id
        com = d.subtree_com[m.body_rootid[b]]
        omega, v_com = d.cvel[b, :3], d.cvel[b, 3:]
        v_origin = v_com + np.cross(omega, d.xpos[b] - com)
        res = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, b, res, 0)   # at xpos
        np.testing.assert_allclose(res[:3], omega, rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(res[3:], v_origin, rtol=0, atol=1e-12, err_msg=name)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, b, res, 0)    # at xipos
        np.testing.assert_allclose(res[3:], v_com + np.cross(omega, d.xipos[b] - com),
                                   rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(_point_fd_velocity(m, d, b, np.zeros(3)), v_origin,
                                   rtol=0, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(_body_fd_rotation_rate(m, d, b), omega, rtol=0, atol=1e-6, err_msg=name)


def test_point_velocity_from_cvel_matches_site_and_body_points(sim):
    """A point p of body b moves with cvel[b,3:] + cvel[b,:3] x (p - subtree_com).

    Checked for the fuselage's imu site against mj_objectVelocity(mjOBJ_SITE)
    (1e-12) and for points 0.4 m out on each wing (strip tips) and 0.1 m behind
    the tail hinge against mj_jac (1e-12) and a finite difference (1e-6, see
    the test above for the error budget).
    """
    _set_random_state(sim)
    m, d = sim.model, sim.data
    root_com = d.subtree_com[m.body_rootid[m.body("fuselage").id]]
    s = m.site("imu").id
    b = m.site_bodyid[s]
    pred = d.cvel[b, 3:] + np.cross(d.cvel[b, :3], d.site_xpos[s] - root_com)
    res = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, s, res, 0)
    np.testing.assert_allclose(res[3:], pred, rtol=0, atol=1e-12)
    for name, r_local in (("wing_left", (0.0, 0.4, 0.0)), ("wing_right", (0.0, -0.4, 0.0)),
                          ("tail", (-0.1, 0.0, 0.0))):
        b = m.body(name).id
        r_local = np.asarray(r_local)
        p = d.xpos[b] + d.xmat[b].reshape(3, 3) @ r_local
        pred = d.cvel[b, 3:] + np.cross(d.cvel[b, :3], p - root_com)
        jacp = np.zeros((3, m.nv))
        mujoco.mj_jac(m, d, jacp, None, p, b)
        np.testing.assert_allclose(jacp @ d.qvel, pred, rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(_point_fd_velocity(m, d, b, r_local), pred, rtol=0, atol=1e-6, err_msg=name)


def test_free_joint_velocity_is_world_linear_and_body_angular(sim):
    """Free joint: qvel[0:3] is the world velocity of the body origin,
    qvel[3:6] the angular velocity in body axes (MuJoCo docs; simulation.reset
    relies on it). Finite differences (1e-6, as above) of xpos and xmat give
    v_world = qvel[0:3] and omega_world = xmat @ qvel[3:6]; the state is rolled,
    pitched and yawed so that xmat @ w differs from w by far more than that
    (checked: > 0.1 rad/s)."""
    _set_random_state(sim)
    m, d = sim.model, sim.data
    b = sim.fuselage_id
    fv = sim.index.free_qvel
    R = d.xmat[b].reshape(3, 3)
    w_body = d.qvel[fv + 3:fv + 6]
    assert np.linalg.norm(R @ w_body - w_body) > 0.1
    np.testing.assert_allclose(_point_fd_velocity(m, d, b, np.zeros(3)), d.qvel[fv:fv + 3], rtol=0, atol=1e-6)
    np.testing.assert_allclose(_body_fd_rotation_rate(m, d, b), R @ w_body, rtol=0, atol=1e-6)


def test_quaternion_is_w_first():
    """MuJoCo quaternions are (w, x, y, z) (MuJoCo docs, docs/logs.md).

    (cos a/2, 0, sin a/2, 0) must be the rotation about +y by a:
    [[c, 0, s], [0, 1, 0], [-s, 0, c]] to 1e-15. If the scalar were last this
    quaternion would be a rotation by pi about a tilted axis instead.
    """
    a = 0.7
    R = rotation_from_quat([math.cos(a / 2), 0.0, math.sin(a / 2), 0.0])
    c, s = math.cos(a), math.sin(a)
    np.testing.assert_allclose(R, [[c, 0, s], [0, 1, 0], [-s, 0, c]], rtol=0, atol=1e-15)


def test_free_joint_qpos_quaternion_sets_xquat_and_xmat(sim):
    """The free joint's qpos[3:7] is the body's (w, x, y, z) quaternion:
    after mj_kinematics, xquat equals it and xmat equals its rotation, 1e-12."""
    m, d = sim.model, sim.data
    sim.reset()
    q = np.array([0.9, 0.1, -0.3, 0.2])
    q /= np.linalg.norm(q)
    fq = sim.index.free_qpos
    d.qpos[fq + 3:fq + 7] = q
    mujoco.mj_kinematics(m, d)
    b = sim.fuselage_id
    np.testing.assert_allclose(d.xquat[b], q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d.xmat[b].reshape(3, 3), rotation_from_quat(q), rtol=0, atol=1e-12)
    sim.reset()


def test_strip_air_velocity_is_minus_mujoco_point_velocity_in_wing_frame(sim):
    """docs/model.md steps 1-2: u_i = v_wind - v_i in the wing frame.

    With no wind, each strip's (S_UX, S_UZ) from callback.compute() must equal
    the chordwise and normal components of -R_wing^T (J_p qvel), J_p from
    mj_jac at the strip point xpos + R (0, T_RY, 0) of its wing (T_WING 0 left,
    1 right), to 1e-10 (round-off only; speeds ~ 10 m/s). Left strips must
    lie at +y (body y is left, docs/frames.md), right strips at -y, all
    within the half span 0.4544 m (eq 3.3).
    """
    _set_random_state(sim)
    m, d, cb = sim.model, sim.data, sim.callback
    cb.compute()
    stat = _stat(cb)
    n = cb.stations.shape[1]
    ry, wing = stat[L.T_RY], stat[L.T_WING]
    assert set(np.unique(wing)) == {0.0, 1.0}
    assert np.all(ry[wing == 0] > 0) and np.all(ry[wing == 1] < 0)
    assert np.all(np.abs(ry) <= 0.4544 + 1e-12)
    bodies = (m.body("wing_left").id, m.body("wing_right").id)
    jacp = np.zeros((3, m.nv))
    expect = np.zeros((2, n))
    for k in range(n):
        b = bodies[int(wing[k])]
        R = d.xmat[b].reshape(3, 3)
        p = d.xpos[b] + R @ np.array([0.0, ry[k], 0.0])
        mujoco.mj_jac(m, d, jacp, None, p, b)
        u = R.T @ -(jacp @ d.qvel)
        expect[:, k] = u[0], u[2]
    np.testing.assert_allclose(cb.stations[L.S_UX], expect[0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(cb.stations[L.S_UZ], expect[1], rtol=0, atol=1e-10)


def _stat(cb):
    """The callback's static station rows (N_STAT, 2N): ``cb.stat`` if the
    callback exposes it, else its slice of the packed ``static`` buffer as
    documented in fwuav_mj.sim.kernel (prm (N_PRM) first, then stat)."""
    stat = getattr(cb, "stat", None)
    if stat is not None:
        return stat
    n = cb.stations.shape[1]
    return cb.static[L.N_PRM:L.N_PRM + L.N_STAT * n].reshape(L.N_STAT, n)


def test_apply_wrench_equals_mj_applyFT(sim):
    """aero_kernel.apply_wrench over a body's dof chain adds J^T [f; tau], the
    same generalized force as mujoco.mj_applyFT (aero_kernel docstring), for
    each of the four bodies that carry an aero wrench, to 1e-12 (round-off
    only; forces ~ 1 N, arms ~ 0.5 m). The point is off the body origin so the
    moment transfer (p - com) x f is exercised."""
    _set_random_state(sim)
    m, d = sim.model, sim.data
    rng = np.random.default_rng(7)
    com = d.subtree_com[m.body_rootid[sim.fuselage_id]]
    for name in BODIES:
        b = m.body(name).id
        f, tau = rng.normal(size=3), rng.normal(size=3) * 0.3
        p = d.xpos[b] + rng.normal(size=3) * 0.2
        row = np.concatenate([f, tau, p])
        q_kernel = np.zeros(m.nv)
        K.apply_wrench(d.cdof, com, dof_chain(m, b), row, q_kernel)
        q_mj = np.zeros(m.nv)
        mujoco.mj_applyFT(m, d, f, tau, p, b, q_mj)
        assert np.any(q_mj != 0.0)
        np.testing.assert_allclose(q_kernel, q_mj, rtol=0, atol=1e-12, err_msg=name)


def test_installed_callback_adds_its_wrenches_to_qfrc_passive(sim):
    """docs/mujoco_conventions.md: inside the passive callback xpos, xmat, cvel,
    cdof, subtree_com are current, the MjData MuJoCo passes is ours, and the
    aero loads are added to qfrc_passive, never written over it. With joint
    damping on the flap hinges (so qfrc_passive already holds -b qdot before
    the callback runs), qfrc_passive with the callback installed minus without
    must equal sum over the five wrench rows (wings, tail, fuselage, fin) of
    mj_applyFT on their bodies, to 1e-12 (round-off; forces ~ 1 N)."""
    assert mujoco.get_mjcb_passive() is None
    m, d, cb = sim.model, sim.data, sim.callback
    flap_dofs = sim.index.flap_qvel
    keep = m.dof_damping.copy()
    try:
        m.dof_damping[flap_dofs] = 0.05
        _set_random_state(sim)
        base = d.qfrc_passive.copy()
        assert np.all(base[flap_dofs] != 0.0)
        with cb:
            mujoco.mj_forward(m, d)
        loaded = d.qfrc_passive.copy()
        expect = base.copy()
        for row, name in ((L.W_WING_L, "wing_left"), (L.W_WING_R, "wing_right"),
                          (L.W_TAIL, "tail"), (L.W_FUS, "fuselage"), (L.W_FIN, "rudder")):
            w = cb.wrench[row]
            mujoco.mj_applyFT(m, d, w[0:3].copy(), w[3:6].copy(), w[6:9].copy(), m.body(name).id, expect)
        assert np.abs(loaded - base).max() > 1e-3       # the aero loads are there at all
        np.testing.assert_allclose(loaded, expect, rtol=0, atol=1e-12)
    finally:
        m.dof_damping[:] = keep
        if mujoco.get_mjcb_passive() is not None:
            mujoco.set_mjcb_passive(None)
    assert mujoco.get_mjcb_passive() is None


def test_dof_chain_lists_exactly_the_dofs_that_move_each_body(sim):
    """dof_chain(model, b) must be the dofs whose Jacobian columns are nonzero
    for a point of b (mj_jac): the free joint's 6 for every body, plus the
    body's own hinge for the wings and the tail. Exact set equality."""
    _set_random_state(sim)
    m, d = sim.model, sim.data
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for name in BODIES:
        b = m.body(name).id
        mujoco.mj_jac(m, d, jacp, jacr, d.xpos[b] + np.array([0.05, 0.3, 0.02]), b)
        moving = {j for j in range(m.nv) if np.any(jacp[:, j] != 0) or np.any(jacr[:, j] != 0)}
        chain = {int(j) for j in dof_chain(m, b) if j >= 0}
        assert chain == moving, name
        assert len(chain) == (6 if name == "fuselage" else 7), name


# -- fwuav_mj.sim.frames -----------------------------------------------------------

@pytest.mark.parametrize("roll,pitch,yaw", [(0.0, 0.0, 0.0), (0.3, -0.2, 1.1), (-1.2, 0.8, -2.9),
                                            (2.5, 1.3, 0.4), (-3.0, -1.4, 3.0)])
def test_euler_quaternion_round_trip(roll, pitch, yaw):
    """frames.euler_from_quat(quat_from_euler(r, p, y)) = (r, p, y) for
    |pitch| < 90 deg (3-2-1 angles are unique there), to 1e-12 rad; the
    quaternion has unit norm (1e-15)."""
    q = quat_from_euler(roll, pitch, yaw)
    assert abs(np.linalg.norm(q) - 1.0) < 1e-15
    np.testing.assert_allclose(euler_from_quat(q), (roll, pitch, yaw), rtol=0, atol=1e-12)
    assert pitch_from_quat(q) == pytest.approx(pitch, rel=0, abs=1e-12)   # the altitude hold's scalar form


def test_aerospace_angle_signs():
    """docs/frames.md / frames docstring, world x fwd, y left, z up:
    pitch up + puts the nose (body x) above the horizon: x_world_z = sin(theta);
    roll + is right wing down, i.e. the left wing (body y) up: y_world_z =
    sin(phi); yaw + is nose right, i.e. towards world -y: x_world_y = -sin(psi).
    Each to 1e-15 at 0.3 rad, and the inverse maps MuJoCo's own axis-angle
    quaternions back: nose-up pitch is a rotation about world -y, right-wing-
    down roll about +x, nose-right yaw about -z (1e-12)."""
    a = 0.3
    R = rotation_from_quat(quat_from_euler(0.0, a, 0.0))
    assert R[2, 0] == pytest.approx(math.sin(a), abs=1e-15)
    R = rotation_from_quat(quat_from_euler(a, 0.0, 0.0))
    assert R[2, 1] == pytest.approx(math.sin(a), abs=1e-15)
    R = rotation_from_quat(quat_from_euler(0.0, 0.0, a))
    assert R[1, 0] == pytest.approx(-math.sin(a), abs=1e-15)
    for axis, expect in (((0, -1, 0), (0, a, 0)), ((1, 0, 0), (a, 0, 0)), ((0, 0, -1), (0, 0, a))):
        q = np.zeros(4)
        mujoco.mju_axisAngle2Quat(q, np.asarray(axis, float), a)
        np.testing.assert_allclose(euler_from_quat(q), expect, rtol=0, atol=1e-12, err_msg=str(axis))
