"""Both aerodynamic models against the stored UVLM solutions of the flat
flapping test wing (models/testwing/uvlm_reference.json: Ptera Software,
ring-vortex UVLM, mesh and time step converged to ~1-2 %, settings in the
file). fwuav_mj.studies.validation evaluates the same flat, untwisted wing
held fixed with the inviscid settings."""
from __future__ import annotations

import pytest

from fwuav_mj.studies.validation import TOLERANCES, compare_point, load_reference
from fwuav_mj.vehicle import load_vehicle, model_dir

VEHICLE = load_vehicle(model_dir("testwing") / "testwing.toml")
REFERENCE = load_reference(VEHICLE)
POINTS = {round(p["reduced_frequency"], 2): p for p in REFERENCE["points"]}


@pytest.fixture(scope="module")
def unsteady() -> dict:
    return {k: compare_point(VEHICLE, "unsteady", p) for k, p in POINTS.items()}


def test_reference_spans_the_reduced_frequencies():
    """The stored points span k = pi f c / V from about 0.04 to 0.4 (the
    flight's range), each with a periodic last cycle (< 0.1 % change)."""
    ks = sorted(POINTS)
    assert ks[0] <= 0.05 and ks[-1] >= 0.38 and len(ks) >= 4
    assert all(p["periodicity_error"] < 1e-3 for p in POINTS.values())


def test_unsteady_lift_matches_uvlm_everywhere(unsteady):
    """Cycle-mean lift within 5 % and the lift history's RMS difference
    within 15 % of the UVLM's RMS, at every stored point."""
    for k, c in unsteady.items():
        assert abs(c.errors["mean_lift"]) <= TOLERANCES["mean_lift"], (k, c.errors)
        assert c.errors["lift_history"] <= TOLERANCES["lift_history"], (k, c.errors)


def test_unsteady_thrust_matches_uvlm_from_k_01_up(unsteady):
    """Cycle-mean thrust within 10 % and the thrust history within 15 % at
    k = 0.1, 0.2 and 0.4 (at k = 0.04 the thrust is a net drag of 0.01 N,
    0.7 % of the lift, where the UVLM's own induced drag is below the
    elliptic minimum: docs/validation.md)."""
    for k in (0.1, 0.2, 0.4):
        c = unsteady[k]
        assert abs(c.errors["mean_thrust"]) <= TOLERANCES["mean_thrust"], (k, c.errors)
        assert c.errors["thrust_history"] <= TOLERANCES["thrust_history"], (k, c.errors)


def test_unsteady_passes_on_the_cleo_wing_from_k_02_up():
    """On Cleo 1.1's tapered wing every tolerance holds at k = 0.23 and 0.39
    (models/cleo11/uvlm_reference.json; below, the thrust is under 5 % of the
    lift: docs/validation.md)."""
    cleo = load_vehicle(model_dir("cleo11") / "cleo11.toml")
    for p in load_reference(cleo)["points"]:
        if p["reduced_frequency"] > 0.2:
            c = compare_point(cleo, "unsteady", p)
            assert c.passed, (p["reduced_frequency"], c.errors)


def test_wake_lag_removes_the_quasi_steady_thrust_excess(unsteady):
    """The quasi-steady thesis model over-predicts the UVLM thrust by more
    than 40 % at k = 0.4 (wake lag missing); the unsteady model's error is
    less than a third of it."""
    thesis = compare_point(VEHICLE, "thesis", POINTS[0.4])
    assert thesis.errors["mean_thrust"] > 0.4
    assert abs(unsteady[0.4].errors["mean_thrust"]) < thesis.errors["mean_thrust"] / 3


@pytest.mark.parametrize("name", ["testwing", "cleo11"])
def test_the_references_induced_drag_is_below_munks_minimum(name):
    """Why the lowest-k points fail (docs/validation.md): at every stored
    spanwise mesh the UVLM's static induced drag is below the least a planar
    wing can have for its lift (Munk: span efficiency e = C_L^2 / (pi AR
    C_Di) <= 1), while Ptera's steady ring VLM on the same meshes falls
    with refinement (to 0.99 at 48 panels on the test wing); our lifting
    line obeys the bound
    (models/<name>/uvlm_reference.json, 'induced_drag_study', from
    scripts/uvlm_reference.py --induced-drag-study)."""
    import math

    import numpy as np

    from fwuav_mj.studies.validation import inviscid_flat_wing
    from fwuav_mj.vehicle.aero_model import wing_pair

    vehicle = load_vehicle(model_dir(name) / f"{name}.toml")
    study = load_reference(vehicle)["induced_drag_study"]
    assert len(study) >= 2
    assert all(row["e_uvlm_static"] > 1.0 for row in study)
    assert study[-1]["e_steady_ring_vlm"] < study[0]["e_steady_ring_vlm"]
    line = wing_pair(inviscid_flat_wing(vehicle, "unsteady"), 3.0).line
    gamma, alpha_i = line.solve(math.radians(5.0), 7.0)
    lift, drag = np.sum(gamma * line.width_m), np.sum(gamma * alpha_i * line.width_m)   # per rho V
    area = np.sum(line.chord_m * line.width_m)
    cl, cdi = 2.0 * lift / (7.0 * area), 2.0 * drag / (7.0 * area)
    assert cl ** 2 / (math.pi * (2.0 * line.semi_span_m) ** 2 / area * cdi) < 1.0
