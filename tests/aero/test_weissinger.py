"""Weissinger's lifting line (aero.weissinger, aero.lifting_line.WeissingerLine)
and the unsteady model's loads with it, on the flat inviscid wings of
fwuav validate: the 2-D limit, a vortex-lattice solution, Munk's bound, and
the induced drag of the circulation it solves for (Trefftz plane)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aero.lifting_line import LiftingLine, WeissingerLine
from aero.unsteady import N_STATES, rest_states
from fwuav_mj.studies.validation import inviscid_flat_wing, load_reference
from fwuav_mj.vehicle import load_vehicle, model_dir
from fwuav_mj.vehicle.aero_model import wing_pair

SPEED_MPS, AOA_RAD = 7.0, math.radians(5.0)


def _glauert_edges(semi_m: float, n: int) -> np.ndarray:
    edges = semi_m * np.cos(np.linspace(np.pi / 2.0, 0.0, n + 1))
    edges[0] = 0.0
    return edges


def test_two_dimensional_limit():
    """At aspect ratio 270 the mid-span circulation is the 2-D flat
    plate's, pi c alpha V (thin-airfoil theory), within 0.5 %."""
    line = WeissingerLine(20.0, _glauert_edges(20.0, 50), np.full(50, 0.15), np.zeros(51))
    gamma, _ = line.solve(AOA_RAD, SPEED_MPS)
    assert gamma[line.left_root_to_tip[0]] / (math.pi * 0.15 * AOA_RAD * SPEED_MPS) == pytest.approx(1.0, abs=5e-3)


def test_lower_lift_slope_than_prandtl_at_low_aspect_ratio():
    """On the rectangular test wing (AR 6) Prandtl's line has 8 % more lift
    than Weissinger's, which is within 1.5 % of Ptera's steady ring VLM at
    its finest stored mesh (48 spanwise panels, no vortex cores), above it
    by less than the VLM's own last refinement step's change."""
    edges, chord = _glauert_edges(0.45, 50), np.full(50, 0.15)
    lift = {}
    for name, line in (("prandtl", LiftingLine(0.45, edges, chord)),
                       ("weissinger", WeissingerLine(0.45, edges, chord, np.zeros(51)))):
        gamma, _ = line.solve(AOA_RAD, SPEED_MPS)
        lift[name] = 2.0 * np.sum(gamma * line.width_m) / (SPEED_MPS * np.sum(line.chord_m * line.width_m))
    study = load_reference(load_vehicle(model_dir("testwing") / "testwing.toml"))["induced_drag_study"]
    vlm = min(study, key=lambda r: -r["spanwise_panels_per_wing"])["CL_steady_ring_vlm"]
    assert lift["prandtl"] / lift["weissinger"] > 1.07
    assert lift["weissinger"] == pytest.approx(vlm, rel=0.015)


def _static_loads(name: str) -> tuple[object, dict]:
    """The unsteady model's loads on the flat inviscid wing at 7 m/s, 5 deg,
    its states at rest, with Weissinger's line."""
    vehicle = load_vehicle(model_dir(name) / f"{name}.toml")
    wing = wing_pair(inviscid_flat_wing(vehicle, "unsteady").replace(**{"unsteady.lifting_line": "weissinger"}), 3.0)
    n = wing.n_stations
    u_x, u_z = np.full(n, -SPEED_MPS * math.cos(AOA_RAD)), np.full(n, SPEED_MPS * math.sin(AOA_RAD))
    states, zero = np.zeros((N_STATES, n)), np.zeros(n)
    for _ in range(30):
        out = wing.evaluate_unsteady(u_x, u_z, zero, zero, zero, states)
        rest_states(out["alpha_qs"], out["alpha_e"], wing.lag, wing.polar_vec, states, out["gamma"])
    return wing, out


@pytest.mark.parametrize("name", ["testwing", "cleo11"])
def test_induced_drag_is_the_trefftz_planes_and_obeys_munk(name):
    """The drag of the section forces (turned to the quarter-chord line's
    wash) equals the Trefftz-plane induced drag of the same circulation
    within 0.2 % (measured 1e-4): D = rho/2 sum Gamma_i w_i dy_i, with w from the trailing
    sheet's 2-D Biot-Savart (Katz & Plotkin, §8.3). Its span efficiency is
    at most 1 (Munk)."""
    wing, out = _static_loads(name)
    line = wing.line
    rho, a = wing.rho, AOA_RAD
    drag = -np.sum(out["f_x"] * math.cos(a) - out["f_z"] * math.sin(a))
    lift = np.sum(out["f_z"] * math.cos(a) + out["f_x"] * math.sin(a))
    # Trefftz plane: trailing vortices of strength Gamma_{j-1} - Gamma_j at the strip edges (y descending)
    e = wing.strips.edges_m
    edges = np.concatenate([e[::-1], -e[1:]])
    shed = -np.diff(np.concatenate([[0.0], out["gamma"], [0.0]]))
    w_down = np.array([np.sum(shed / (2.0 * np.pi * (yk - edges))) for yk in line.y_m])
    trefftz = 0.5 * rho * np.sum(out["gamma"] * w_down * line.width_m)
    assert drag == pytest.approx(trefftz, rel=2e-3)
    area = np.sum(line.chord_m * line.width_m)
    q = 0.5 * rho * SPEED_MPS ** 2
    cl, cdi = lift / (q * area), drag / (q * area)
    assert cl ** 2 / (math.pi * (2.0 * line.semi_span_m) ** 2 / area * cdi) <= 1.0
