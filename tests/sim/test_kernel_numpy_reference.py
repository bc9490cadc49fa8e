"""The per-step kernel's wing wrenches against the same equations in plain numpy.

The kernel (fwuav_mj.sim.kernel) is optimised: lifting-line products through
the mirror blocks of G in register blocks, w from the section law (aero.loads.mirror_matvec,
aero.simd), buffer views, fused passes. This test evaluates docs/model.md's
steps independently, from MuJoCo's own Jacobians and the full (2N, 2N)
matrices G and W, and compares the wing wrenches.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from fwuav_mj.sim import layout as L
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.frames import quat_from_euler
from fwuav_mj.sim.simulation import Simulation


@pytest.fixture(scope="module")
def sim(vehicle):
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.1, dt_s=1e-3)
    return Simulation(vehicle, cfg)


def _asymmetric_state(sim, t_s):
    """Rolling, yawing, sideslipping flight with the wings at unequal angles
    and rates, so both mirror blocks (symmetric and antisymmetric) carry load."""
    m, d = sim.model, sim.data
    sim.reset()
    d.time = t_s
    fq, fv = sim.index.free_qpos, sim.index.free_qvel
    d.qpos[fq + 3:fq + 7] = quat_from_euler(0.21, 0.12, -0.4)
    d.qvel[fv:fv + 3] = (7.1, 0.8, -0.6)          # world linear
    d.qvel[fv + 3:fv + 6] = (1.4, -0.9, 0.5)      # body angular
    d.qpos[sim.index.flap_qpos] = (0.31, -0.18)
    d.qvel[sim.index.flap_qvel] = (3.9, -2.2)
    mujoco.mj_forward(m, d)


def _twist(wing, phi, w_down):
    """theta_gt at the stations: each stroke's table linear in phi (clamped), blended."""
    def stroke(grid, table):
        p = min(max(phi, grid[0]), grid[-1])
        i = min(max(np.searchsorted(grid, p) - 1, 0), grid.size - 2)
        t = (p - grid[i]) / (grid[i + 1] - grid[i])
        return (1.0 - t) * table[i] + t * table[i + 1]
    return w_down * stroke(wing.phi_down, wing.table_down) + (1.0 - w_down) * stroke(wing.phi_up, wing.table_up)


def _reference_wing_wrenches(sim):
    """(2, 9) wing wrench rows (force, torque about the wing origin, origin;
    world) of docs/model.md's quasi-steady strips, in numpy, and the
    circulation (2N,). The flap law's state (phi, its blend weight and
    acceleration) is the kernel's (aero.kinematics, tested in tests/aero)."""
    m, d, cb, wing = sim.model, sim.data, sim.callback, sim.wing
    prm, stat, sc = cb.prm, cb.stat, cb.scalars
    n = wing.n_stations
    bodies = (sim.index.wing_left, sim.index.wing_right)
    side = stat[L.T_WING].astype(int)
    u_x, u_z, r = np.empty(n), np.empty(n), np.zeros((n, 3))
    jacp = np.zeros((3, m.nv))
    for k in range(n):
        b = bodies[side[k]]
        R = d.xmat[b].reshape(3, 3)
        r[k] = stat[L.T_RX, k], stat[L.T_RY, k], 0.0
        mujoco.mj_jac(m, d, jacp, None, d.xpos[b] + R @ r[k], b)
        u = R.T @ (prm[L.P_WIND_X:L.P_WIND_Z + 1] - jacp @ d.qvel)
        u_x[k], u_z[k] = u[0], u[2]
    rho, cd0, c, dy = prm[L.P_RHO], prm[L.P_CD0], wing.chord_m, wing.width_m
    speed = np.hypot(u_x, u_z)
    rhs = (np.arctan2(u_z, -u_x) + _twist(wing, sc[L.C_PHI], sc[L.C_W_DOWN])) * speed
    gamma, w = wing.line.G @ rhs, wing.line.W @ rhs
    drag_over_v = rho * gamma * w / speed + 0.5 * rho * speed * c * cd0
    f = np.zeros((n, 3))
    f[:, 0] = (rho * gamma * u_z + drag_over_v * u_x) * dy
    f[:, 2] = (-rho * gamma * u_x + drag_over_v * u_z) * dy
    f[:, 2] += -0.25 * math.pi * rho * c * c * stat[L.T_SPAN_Y] * sc[L.C_PHI_DDOT] * dy    # added mass, eq 3.17
    rows = np.zeros((2, 9))
    for s, b in enumerate(bodies):
        R, mine = d.xmat[b].reshape(3, 3), side == s
        rows[s, 0:3] = R @ f[mine].sum(axis=0)
        rows[s, 3:6] = R @ np.cross(r[mine], f[mine]).sum(axis=0)
        rows[s, 6:9] = d.xpos[b]
    return rows, gamma


@pytest.mark.parametrize("t_s", [0.0123, 0.101, 0.2207])
def test_wing_wrenches_equal_a_numpy_evaluation(sim, t_s):
    """The kernel's two wing wrench rows (callback.compute()) equal the numpy
    evaluation above in an asymmetric state at three flap phases. They differ
    by round-off only: the kernel's mirror blocks are those of G and W made
    mirror-symmetric to rounding, and its sums run in other orders (measured:
    ~1e-15 of the largest force, a few N). 1e-9 of the largest force (moment)
    is round-off with a wide margin, while a modelling difference (a strip,
    a sign, a block) is a percent or more (the antisymmetric block's sign
    flipped: 50 % and more)."""
    _asymmetric_state(sim, t_s)
    cb = sim.callback
    cb.compute()
    expect, gamma = _reference_wing_wrenches(sim)
    got = cb.wrench[[L.W_WING_L, L.W_WING_R]]
    assert np.abs(expect[:, 0:3]).max() > 0.05                                  # loaded at all
    assert np.abs(gamma - gamma[::-1]).max() > 0.01 * np.abs(gamma).max()       # the wings load unequally
    for cols in (slice(0, 3), slice(3, 6), slice(6, 9)):
        scale = np.abs(expect[:, cols]).max()
        np.testing.assert_allclose(got[:, cols], expect[:, cols], rtol=0, atol=1e-9 * scale)
