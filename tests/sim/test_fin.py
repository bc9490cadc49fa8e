"""The fin and the fuselage's side force (fwuav_mj.sim.lateral_kernel): the
force of a held sideslip against the formula, nothing in symmetric flight,
and --no-fin the vehicle as it was."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fwuav_mj.sim import layout as L
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.simulation import Simulation
from fwuav_mj.vehicle import load_vehicle

V, BETA = 7.0, math.radians(4.0)
VEHICLE = load_vehicle()


def _held(with_fin: bool, beta_rad: float) -> Simulation:
    cfg = FlightConfig(case=None, freq_hz=3.0, speed_mps=V, aoa_deg=0.0, duration_s=1.0, with_fin=with_fin)
    sim = Simulation(VEHICLE, cfg)
    # the body at zero pitch moving forward and to the left: the air comes from the left
    sim.pose_held(0.0, 0.0, [V * math.cos(beta_rad), V * math.sin(beta_rad), 0.0])
    sim.callback.compute()
    return sim


def test_fin_force_of_a_held_sideslip():
    """Sideslip 4 deg, air from the left: the fin's side force is
    0.5 rho (a_v V_f)^2 S_f C_La,f beta_f with beta_f and V_f of the air at
    its aerodynamic centre in the tail frame (the rudder at 0; to 1e-12
    relative), pushes to the right (weathercock stability), and is all its
    own row (W_FIN, on the rudder body) holds; the tail's row is unchanged."""
    sim, plain = _held(True, BETA), _held(False, BETA)
    d, ix, fin = sim.data, sim.index, VEHICLE.fin
    R = d.xmat[ix.tail].reshape(3, 3)
    air_t = R.T @ np.array([-V * math.cos(BETA), -V * math.sin(BETA), 0.0])   # no rotation: the same at every point
    beta_f = math.atan2(air_t[1], -air_t[0])
    rho, a_v = VEHICLE.environment.air_density_kgpm3, VEHICLE.tail.wake_factor
    lift = 0.5 * rho * a_v ** 2 * (air_t[0] ** 2 + air_t[1] ** 2) * fin.area_m2 * fin.lift_slope_per_rad * beta_f
    side_t = -lift * air_t[0] / math.hypot(air_t[0], air_t[1])
    assert sim.callback.scalars[L.C_FIN_LIFT] == pytest.approx(side_t, rel=1e-12)
    assert side_t < 0.0                                   # to the right: body y is left
    np.testing.assert_allclose(sim.callback.wrench[L.W_TAIL], plain.callback.wrench[L.W_TAIL], rtol=0, atol=1e-12)
    gained = sim.callback.wrench[L.W_FIN, 0:3]
    np.testing.assert_allclose(gained, R @ np.array([lift * air_t[1] / math.hypot(air_t[0], air_t[1]), side_t, 0.0]),
                               rtol=0, atol=1e-12)


def test_fuselage_side_force_of_a_held_sideslip():
    """0.5 rho V (C_Y,beta S) u_y along body y: the fuselage row's gain."""
    sim, plain = _held(True, BETA), _held(False, BETA)
    gained = sim.callback.wrench[L.W_FUS, 0:3] - plain.callback.wrench[L.W_FUS, 0:3]
    expected = 0.5 * VEHICLE.environment.air_density_kgpm3 * V * VEHICLE.fuselage.side_force_area_m2 * (-V * math.sin(BETA))
    np.testing.assert_allclose(gained, [0.0, expected, 0.0], rtol=0, atol=1e-12)


def test_nothing_in_symmetric_flight():
    """No sideslip: the fin and the fuselage add no force at all (the fin's
    row holds only its point)."""
    sim, plain = _held(True, 0.0), _held(False, 0.0)
    np.testing.assert_allclose(sim.callback.wrench[:, :6], plain.callback.wrench[:, :6], rtol=0, atol=1e-15)
    np.testing.assert_allclose(sim.callback.wrench[:L.W_FIN], plain.callback.wrench[:L.W_FIN], rtol=0, atol=1e-15)
    assert sim.callback.scalars[L.C_FIN_LIFT] == 0.0
