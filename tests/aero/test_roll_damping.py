"""Roll damping of the lifting line (aero.lifting_line) against Prandtl's
elliptic-wing result, and its sign on the flying vehicle (the MuJoCo
kernel's strips)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aero.lifting_line import LiftingLine

V = 7.0


@pytest.mark.parametrize("aspect_ratio", [5.0, 8.0])
def test_elliptic_wing_roll_damping_is_prandtls(aspect_ratio):
    """An elliptic wing rolling at p sees alpha = -p y / V (the side going
    up less, the other more). Prandtl's lifting line gives only the second
    Fourier term, and the rolling moment coefficient per p b / (2V) is
    C_lp = -(a0 / 8) AR / (AR + 2 a0 / pi) (= -(pi/4) AR / (AR + 4) for
    a0 = 2 pi); Glauert's discrete solution on 100 strips per wing matches
    to 0.5 %."""
    a0 = 2.0 * math.pi
    semi = 0.5
    area = (2 * semi) ** 2 / aspect_ratio
    c0 = 4.0 * area / (math.pi * 2 * semi)
    line = LiftingLine.from_chord(semi, lambda y: c0 * np.sqrt(np.clip(1.0 - (y / semi) ** 2, 0.0, 1.0)), 100, a0)
    p = 0.5                                                    # rad/s, roll right wing down (body y is left)
    alpha = -p * line.y_m / V                                  # the left wing (y > 0) rises: its AoA falls
    gamma, _ = line.solve(alpha, V)
    rho = 1.0
    roll_moment = float(np.sum(rho * V * gamma * line.y_m * line.width_m))   # about x: lift at +y rolls right wing down
    c_lp = roll_moment / (0.5 * rho * V ** 2 * np.sum(line.chord_m * line.width_m) * 2 * semi) / (p * 2 * semi / (2 * V))
    assert c_lp == pytest.approx(-(a0 / 8.0) * aspect_ratio / (aspect_ratio + 2.0 * a0 / math.pi), rel=5e-3)


def test_rolling_vehicle_is_damped_by_its_wings():
    """On the MuJoCo vehicle (held at the trim-3hz start, wings at the flap
    law), a roll rate p adds a rolling moment from the wings that opposes p,
    of the lifting-line size: between 0.5 and 1.5 times the elliptic-wing
    estimate 0.5 rho V^2 S b C_lp (p b / 2V) with the wing's AR."""
    from fwuav_mj.sim import layout as L
    from fwuav_mj.sim.config import FlightConfig
    from fwuav_mj.sim.simulation import Simulation
    from fwuav_mj.vehicle import load_vehicle
    v = load_vehicle()
    sim = Simulation(v, FlightConfig.from_case(v, "trim-3hz", with_fin=False))
    moments = []
    for p in (0.0, 0.5):
        sim.set_state(V, math.radians(4.0), math.radians(4.0), 0.0, lateral=(0.0, p, 0.0, 0.0))
        sim.callback.compute()
        w = sim.callback.wrench
        R = sim.data.xmat[sim.index.fuselage].reshape(3, 3)
        x_axis = R[:, 0]                                       # roll about the fuselage's x, at its origin
        origin = sim.data.xpos[sim.index.fuselage]
        m = sum(w[row, 3:6] + np.cross(w[row, 6:9] - origin, w[row, 0:3]) for row in (L.W_WING_L, L.W_WING_R))
        moments.append(float(m @ x_axis))
    damping = moments[1] - moments[0]
    wing = sim.wing
    area, span = float(np.sum(wing.chord_m * wing.width_m)), 2.0 * wing.line.semi_span_m
    ar = span ** 2 / area
    a0 = wing.line.lift_slope_per_rad
    estimate = 0.5 * v.environment.air_density_kgpm3 * V ** 2 * area * span * (
        -(a0 / 8.0) * ar / (ar + 2.0 * a0 / math.pi)) * (0.5 * span / (2 * V))
    assert damping < 0.0
    assert 0.5 < damping / estimate < 1.5
