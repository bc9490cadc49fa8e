"""The unsteady model's span force (the turning impulse, aero.unsteady) inside MuJoCo.

In an asymmetric state (rolling, yawing, sideslipping, wings at unequal
angles and rates) the kernel's span force of every strip must be
-(kappa m_a u_n + rho Gamma A_b)(omega_z sin theta + omega_x cos theta)
with omega the wing body's angular velocity in its own frame (from
MuJoCo's mj_objectVelocity, turned by the body's xmat), and the wing wrenches must be the strips'
forces (f_x, am_y, f_z + am_z) summed in the wing frame, the added mass at
mid-chord, and turned to world by the wing body's xmat (docs/model.md).
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from aero.unsteady import BOUND_RING_CHORDS
from fwuav_mj.sim import layout as L
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.frames import quat_from_euler
from fwuav_mj.sim.simulation import Simulation


@pytest.fixture(scope="module")
def sim(vehicle):
    v = vehicle.for_model("unsteady")
    cfg = FlightConfig.from_case(v, "trim-3hz", duration_s=0.1, dt_s=1e-3, aero_model="unsteady")
    s = Simulation(v, cfg)
    m, d = s.model, s.data
    s.reset()
    d.time = 0.0731
    fq, fv = s.index.free_qpos, s.index.free_qvel
    d.qpos[fq + 3:fq + 7] = quat_from_euler(0.21, 0.12, -0.4)
    d.qvel[fv:fv + 3] = (7.1, 0.8, -0.6)
    d.qvel[fv + 3:fv + 6] = (1.4, -0.9, 0.5)
    d.qpos[s.index.flap_qpos] = (0.31, -0.18)
    d.qvel[s.index.flap_qvel] = (3.9, -2.2)
    mujoco.mj_forward(m, d)
    s.callback.compute()
    return s


def _local_omega(sim, body):
    """The body's angular velocity in its own frame (xmat's axes: for a body,
    mj_objectVelocity's local frame is its inertial frame, ximat)."""
    res = np.zeros(6)
    mujoco.mj_objectVelocity(sim.model, sim.data, mujoco.mjtObj.mjOBJ_BODY, body, res, 0)
    return sim.data.xmat[body].reshape(3, 3).T @ res[0:3]


def test_span_force_is_the_turning_impulse(sim):
    cb, wing = sim.callback, sim.wing
    st, stat = cb.stations, cb.stat
    n = wing.n_stations
    rho, c, dy = cb.prm[L.P_RHO], wing.chord_m, wing.width_m
    side = stat[L.T_WING].astype(int)
    omega = np.array([_local_omega(sim, b) for b in (sim.index.wing_left, sim.index.wing_right)])[side]
    theta = st[L.S_TWIST, :n]
    u_n = st[L.S_UZ, :n] * np.cos(theta) - st[L.S_UX, :n] * np.sin(theta) + 0.25 * c * st[L.S_PITCH_RATE, :n]
    impulse = (wing.added_mass_factor * 0.25 * math.pi * rho * c * c * dy * u_n
               + rho * st[L.S_GAMMA, :n] * BOUND_RING_CHORDS * c * dy)
    expected = -impulse * (omega[:, 2] * np.sin(theta) + omega[:, 0] * np.cos(theta))
    assert np.abs(expected).max() > 1e-3          # the state turns both wings' normals
    np.testing.assert_allclose(st[L.S_AMY, :n], expected, rtol=0, atol=1e-12 * np.abs(expected).max())


def test_wing_wrenches_carry_the_span_force(sim):
    cb, wing, d = sim.callback, sim.wing, sim.data
    st, stat = cb.stations, cb.stat
    n = wing.n_stations
    side = stat[L.T_WING].astype(int)
    f = np.column_stack([st[L.S_FX, :n], st[L.S_AMY, :n], st[L.S_FZ, :n] + st[L.S_AMZ, :n]])
    r = np.column_stack([stat[L.T_RX], stat[L.T_RY], np.zeros(n)])
    mid = r.copy()
    mid[:, 0] -= 0.25 * wing.chord_m                # the added mass acts at mid-chord
    am = np.column_stack([np.zeros(n), st[L.S_AMY, :n], st[L.S_AMZ, :n]])
    for s, (b, row) in enumerate(((sim.index.wing_left, L.W_WING_L), (sim.index.wing_right, L.W_WING_R))):
        R, mine = d.xmat[b].reshape(3, 3), side == s
        force = R @ f[mine].sum(axis=0)
        torque = R @ (np.cross(r[mine], f[mine] - am[mine]) + np.cross(mid[mine], am[mine])).sum(axis=0)
        scale = np.abs(force).max()
        np.testing.assert_allclose(cb.wrench[row, 0:3], force, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(cb.wrench[row, 3:6], torque, rtol=0, atol=1e-12 * scale)
