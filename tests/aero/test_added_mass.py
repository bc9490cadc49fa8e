"""The 3-D added mass (aero.added_mass) and the unsteady model's turning impulse (aero.unsteady)."""
import math

import numpy as np
import pytest
from scipy.special import ellipe

from aero.added_mass import added_mass_ratio, lattice_ratio
from fwuav_mj.studies.validation import inviscid_flat_wing
from fwuav_mj.vehicle import load_vehicle
from fwuav_mj.vehicle.aero_model import wing_pair

SEMI_M = 0.45


def _ellipse(y):
    return 0.15 * np.sqrt(np.maximum(1.0 - (np.asarray(y) / SEMI_M) ** 2, 0.0))


def _straight(y):
    return 0.0 * np.asarray(y)


def test_elliptic_plate_in_heave_is_kochins():
    """An elliptic flat plate (semi-axes 0.45 m and 0.075 m) moving normal to
    itself: its added mass over strip theory's is 1 / E(e), e^2 = 1 - (b/a)^2
    (Kochin; Lamb, Hydrodynamics, section 108): 0.9639. The extrapolated
    lattice is held to 0.3 %; each lattice alone is above it and the finer
    nearer."""
    exact = 1.0 / ellipe(1.0 - (0.075 / SEMI_M) ** 2)
    assert added_mass_ratio(_ellipse, _straight, SEMI_M, "heave") == pytest.approx(exact, rel=3e-3)
    coarse, fine = (lattice_ratio(_ellipse, _straight, SEMI_M, "heave", n, c) for n, c in ((16, 6), (32, 12)))
    assert coarse > fine > exact


@pytest.mark.parametrize("name", ["testwing", "cleo11"])
def test_the_vehicles_flap_factor_is_mesh_converged(name):
    """The flap mode's factor from the default meshes ((16, 6) and twice)
    against finer ones ((32, 12) and twice): within 0.5 %; and below the
    heave factor, since the flap mode weights the tips, where the flow
    escapes."""
    w = wing_pair(load_vehicle(f"models/{name}/{name}.toml").for_model("unsteady"), 4.0)
    law, semi = w.chord_law, w.line.semi_span_m
    default = added_mass_ratio(law.chord_of_y, law.quarter_chord_x_of_y, semi, "flap")
    finer = added_mass_ratio(law.chord_of_y, law.quarter_chord_x_of_y, semi, "flap", (32, 12))
    assert default == pytest.approx(finer, rel=5e-3)
    assert default < added_mass_ratio(law.chord_of_y, law.quarter_chord_x_of_y, semi, "heave") < 1.0
    assert w.added_mass_factor == default


def test_flapping_added_mass_has_no_mean_vertical_force():
    """A body's periodic motion in potential flow leaves no mean force (its
    fluid impulse is periodic). On the flat wing flapping with the thesis'
    asymmetric stroke, the added mass's force along the turning normal has a
    mean vertical part of -kappa sum m_a y <phi_dot^2 sin phi> (an
    integration by parts of m_a y phi_ddot cos phi); the added mass's share
    of the span force (am_y less the bound vortex's, rho Gamma A_b phi_dot
    outward in the held wing's frame) cancels it to round-off."""
    from aero.unsteady import BOUND_RING_CHORDS
    w = wing_pair(inviscid_flat_wing(load_vehicle(), "unsteady"), 4.7)
    speed, aoa = 7.0, math.radians(5.0)
    t = np.arange(200) / 200 / 4.7
    phi, phi_dot, _ = w.kinematics.state(t)
    w.reset()
    normal, span = np.empty(t.size), np.empty(t.size)
    for i, ti in enumerate(t):
        d = w.held_loads(float(ti), speed, aoa)
        normal[i] = d["am_z"].sum() * math.cos(phi[i])
        bound = 1.225 * d["gamma"] * BOUND_RING_CHORDS * w.chord_m * w.width_m * phi_dot[i]
        span[i] = (d["am_y"] + bound).sum() * math.sin(phi[i])
    m_a_y = w.added_mass_factor * 0.25 * math.pi * 1.225 * np.sum(w.chord_m ** 2 * w.width_m * w.span_y_m)
    expected = -m_a_y * np.mean(phi_dot ** 2 * np.sin(phi))
    scale = np.abs(normal).max()
    assert abs(expected) > 1e-3 * scale
    assert normal.mean() == pytest.approx(expected, rel=1e-6, abs=1e-9 * scale)
    assert abs((normal + span).mean()) < 1e-9 * scale
