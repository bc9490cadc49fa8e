"""Both aerodynamic models against the stored UVLM solutions of the two flat
flapping wings (models/<name>/uvlm_reference.json: Ptera Software 5.1,
ring-vortex UVLM without vortex cores, 48 uniform spanwise panels, settings
and studies in the file). fwuav_mj.studies.validation evaluates the same flat,
untwisted wing held fixed with the inviscid settings.

The unsteady model with Weissinger's lifting line meets the tolerances
(5 % mean lift, 10 % mean thrust, 15 % histories) at every stored point;
with Prandtl's it misses them (docs/validation.md), and those points are
strict expected failures, so that a better model turns them into errors to
be moved to PASSING."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aero.lifting_line import mirror_full
from fwuav_mj.studies.validation import compare_point, inviscid_flat_wing, load_reference
from fwuav_mj.vehicle import load_vehicle, model_dir
from fwuav_mj.vehicle.aero_model import wing_pair

VEHICLES = {name: load_vehicle(model_dir(name) / f"{name}.toml") for name in ("cleo11", "testwing")}
REFERENCES = {name: load_reference(v) for name, v in VEHICLES.items()}
POINTS = {(name, round(p["reduced_frequency"], 2)): p for name, ref in REFERENCES.items() for p in ref["points"]}
# (vehicle, k) -> lifting lines with which the unsteady model meets every tolerance there: Weissinger's
# below k = 0.3 on both wings; Prandtl's nowhere (its lift is 5.5-7 % high)
PASSING = {(name, k): {"weissinger"} for name, k in
           (("cleo11", 0.05), ("cleo11", 0.12), ("cleo11", 0.23), ("cleo11", 0.38), ("testwing", 0.04),
            ("testwing", 0.1), ("testwing", 0.2), ("testwing", 0.4))}


def _unsteady(name: str, lifting_line: str) -> object:
    return VEHICLES[name].replace(**{"unsteady.lifting_line": lifting_line})


@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_reference_spans_the_reduced_frequencies(name):
    """The stored points span k = pi f c / V from about 0.04 to 0.4 (the
    flight's range), each with a periodic last cycle (< 0.1 % change)."""
    ks = sorted(k for n, k in POINTS if n == name)
    assert ks[0] <= 0.05 and ks[-1] >= 0.38 and len(ks) >= 4
    assert all(p["periodicity_error"] < 1e-3 for (n, _), p in POINTS.items() if n == name)


@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_reference_static_wing_is_the_steady_vortex_lattice(name):
    """Without vortex cores the UVLM's static wing is Ptera's steady ring
    VLM on the same mesh: C_L within 0.2 % at every stored spanwise mesh,
    and its span efficiency falls with refinement toward Munk's bound of 1
    (with Ptera's cores the UVLM had 2.6 % more lift and e = 1.04 at every
    mesh: scripts/uvlm_reference.py, without_vortex_cores)."""
    ref = REFERENCES[name]
    assert ref["settings"]["vortex_cores"] == "off"
    study = sorted(ref["induced_drag_study"], key=lambda r: r["spanwise_panels_per_wing"])
    assert len(study) >= 3
    for row in study:
        assert row["CL_uvlm_static"] == pytest.approx(row["CL_steady_ring_vlm"], rel=2e-3)
    e = [row["e_uvlm_static"] for row in study]
    assert all(b < a for a, b in zip(e, e[1:])) and e[-1] < 1.02


@pytest.mark.parametrize("lifting_line", ["prandtl", "weissinger"])
@pytest.mark.parametrize("key", sorted(POINTS), ids=[f"{n}-k{k}" for n, k in sorted(POINTS)])
def test_unsteady_against_uvlm(key, lifting_line, request):
    """Mean lift within 5 %, mean thrust within 10 %, both histories' RMS
    difference within 15 % of the UVLM's RMS (the issue's tolerances)."""
    if lifting_line not in PASSING.get(key, set()):
        request.applymarker(pytest.mark.xfail(strict=True, reason="outside tolerance: docs/validation.md"))
    c = compare_point(_unsteady(key[0], lifting_line), "unsteady", POINTS[key])
    assert c.passed, c.errors


@pytest.mark.parametrize("key", [k for k in sorted(POINTS) if k[1] >= 0.2], ids=lambda k: f"{k[0]}-k{k[1]}")
def test_wake_lag_cuts_the_quasi_steady_thrust_excess(key):
    """From k = 0.2 up the quasi-steady thesis model over-predicts the UVLM
    thrust by 28-58 %; the unsteady model's error is less than half of it."""
    thesis = compare_point(VEHICLES[key[0]], "thesis", POINTS[key])
    unsteady = compare_point(VEHICLES[key[0]], "unsteady", POINTS[key])
    assert thesis.errors["mean_thrust"] > 0.25
    assert abs(unsteady.errors["mean_thrust"]) < thesis.errors["mean_thrust"] / 2


@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_our_lifting_lines_obey_munks_bound(name):
    """Both lifting lines' static induced drag is at least the elliptic
    minimum for their lift (span efficiency e <= 1)."""
    for lifting_line in ("prandtl", "weissinger"):
        line = wing_pair(inviscid_flat_wing(_unsteady(name, lifting_line), "unsteady"), 3.0).line
        gamma, alpha_i = line.solve(math.radians(5.0), 7.0)
        if lifting_line == "weissinger":    # the induced drag's wash is the quarter-chord line's
            tilt = mirror_full(line.tilt_halves[0].T, line.tilt_halves[1].T) @ gamma
            alpha_i = alpha_i - tilt / 7.0
        lift, drag = np.sum(gamma * line.width_m), np.sum(gamma * alpha_i * line.width_m)   # per rho V
        area = np.sum(line.chord_m * line.width_m)
        cl, cdi = 2.0 * lift / (7.0 * area), 2.0 * drag / (7.0 * area)
        assert cl ** 2 / (math.pi * (2.0 * line.semi_span_m) ** 2 / area * cdi) < 1.0
