"""Geometric twist (aero.twist), docs/model.md and thesis section 3.4.1.

Prescribed sectional AoA: per stroke linear from root to tip (down +5/+5 deg,
up +5/-4 deg); theta_gt = alpha_des - alpha_d - kappa (inflow_d - alpha_d) at the
design point (7 m/s, 4 deg, 2.8 Hz). Tables are bilinear in (phi_w, y), no
extrapolation, and the strokes blend linearly over a window at each reversal.
"""
from __future__ import annotations

import numpy as np
import pytest
from conftest import edit_field, thesis_phi, thesis_phi_dot

from aero.errors import ParameterError
from aero.twist import DOWN, UP, StrokeTable, TwistTable, read_twist_csv, write_twist_csv
from fwuav_mj.vehicle import load_vehicle
from fwuav_mj.vehicle.aero_model import wing_pair

V_D, ALPHA_D, F_D = 7.0, np.radians(4.0), 2.8      # thesis section 3.4.1 design point
SEMI = 0.4544                                      # eq 3.3 A
AOA = {DOWN: (np.radians(5.0), np.radians(5.0)),   # docs/model.md / vehicle file
       UP: (np.radians(5.0), np.radians(-4.0))}


def alpha_des(stroke, y):
    root, tip = AOA[stroke]
    return root + (tip - root) * np.abs(y) / SEMI


def inflow_design(t, y):
    """Inflow angle at the design point, from the flight geometry by hand: air
    (-V cos a, V sin a cos phi - y phi_dot) in the wing frame (chordwise, normal)."""
    phi, phi_dot = thesis_phi(t, F_D), thesis_phi_dot(t, F_D)
    return np.arctan2(V_D * np.sin(ALPHA_D) * np.cos(phi) - phi_dot * np.abs(y), V_D * np.cos(ALPHA_D))


def _time_of_phi(target, t_lo, t_hi, iterations=200):
    """Bisection for phi(t) = target on a monotonic stretch [t_lo, t_hi]."""
    f_lo = thesis_phi(t_lo, F_D) - target
    for _ in range(iterations):
        mid = 0.5 * (t_lo + t_hi)
        fm = thesis_phi(mid, F_D) - target
        if np.sign(fm) == np.sign(f_lo):
            t_lo, f_lo = mid, fm
        else:
            t_hi = mid
    return 0.5 * (t_lo + t_hi)


def grid_node_times(wing, stroke):
    """Times at which phi_w(t) is exactly a node of the stroke's phi grid and the
    blend weight is exactly that stroke's (outside the reversal windows)."""
    T = wing.kinematics.period_s
    tab = wing.twist_table
    top, bot = tab.top_phase, tab.bottom_phase
    start, end = (top, bot) if stroke == DOWN else (bot, top + 1.0)
    grid = wing.phi_down if stroke == DOWN else wing.phi_up
    out = []
    for p in grid[1:-1]:
        t = _time_of_phi(p, start * T, end * T)
        w = float(tab.downstroke_weight(t / T % 1.0))
        if w == (1.0 if stroke == DOWN else 0.0):
            out.append(t)
    return out


@pytest.mark.parametrize("kappa", [1.0, 0.4])
def test_prescribed_aoa_reproduced_at_design_point(thesis_vehicle, kappa):
    """Compliance kappa: at the design point the geometric AoA inflow + theta_gt is
    alpha_des + (1 - kappa)(inflow - alpha_d) (docs/model.md); for kappa = 1
    that is exactly the prescribed AoA, linear root -> tip per stroke (down +5/+5,
    up +5/-4 deg). Checked at every phi-grid node away from the reversal blend
    windows, at all 100 stations, both wings. Tolerance 1e-6 rad (the nodes hold
    the exact phi_dot of eq 3.1)."""
    v = thesis_vehicle.replace(**{"twist.compliance": kappa})
    w = wing_pair(v, F_D)
    y = w.span_y_m
    for stroke in (DOWN, UP):
        times = grid_node_times(w, stroke)
        assert len(times) > 30                         # most of the grid
        for t in times:
            inflow = inflow_design(t, y)
            expect = alpha_des(stroke, y) + (1.0 - kappa) * (inflow - ALPHA_D)
            np.testing.assert_allclose(inflow + w.twist_rad(t), expect, rtol=0, atol=1e-6)


def test_prescribed_twist_between_nodes_is_linear_in_phi(wing_design):
    """Between phi-grid nodes the table is interpolated linearly in phi (bilinear
    table, docs/model.md): at any time outside the reversal windows the twist
    equals the linear interpolation, at that phi, of the exact kappa = 1 twists
    alpha_des - inflow at the two neighbouring grid nodes (the table's own phi
    grid per stroke, nodes uniform in phase; inflow from the flight geometry by
    hand). Tolerance 1e-6 rad.
    The heave inflow reaches atan(0.45 * 7.5 / 7) ~ 26 deg, so an untwisted or
    misplaced table fails by orders of magnitude."""
    w = wing_design
    T = w.kinematics.period_s
    tab = w.twist_table
    y = w.span_y_m
    top, bot = tab.top_phase, tab.bottom_phase
    checked = 0
    for stroke, (a, b) in ((DOWN, (top, bot)), (UP, (bot, top + 1.0))):
        grid = tab.strokes[stroke].phi_rad
        for frac in np.linspace(0.07, 0.93, 13):
            t = (a + frac * (b - a)) * T
            if tab.downstroke_weight(t / T % 1.0) != (1.0 if stroke == DOWN else 0.0):
                continue
            phi = thesis_phi(t, F_D)
            i = int(np.clip(np.searchsorted(grid, phi) - 1, 0, grid.size - 2))
            s = (phi - grid[i]) / (grid[i + 1] - grid[i])
            t_i = _time_of_phi(grid[i], a * T, b * T, 80)
            t_j = _time_of_phi(grid[i + 1], a * T, b * T, 80)
            node_i = alpha_des(stroke, y) - inflow_design(t_i, y)
            node_j = alpha_des(stroke, y) - inflow_design(t_j, y)
            np.testing.assert_allclose(w.twist_rad(t), (1 - s) * node_i + s * node_j, rtol=0, atol=1e-6)
            checked += 1
    assert checked >= 20


def test_compliance_zero_is_flat_wing(thesis_vehicle):
    """kappa = 0 (docs/model.md): theta_gt = alpha_des - alpha_d, independent
    of phi_w and time within a stroke: downstroke 5 - 4 = 1 deg at every station,
    upstroke (5 - 9 y/0.4544) - 4 deg, at mid-stroke times (1e-12 rad)."""
    v = thesis_vehicle.replace(**{"twist.compliance": 0.0})
    w = wing_pair(v, F_D)
    T = w.kinematics.period_s
    tab = w.twist_table
    y = w.span_y_m
    for stroke, (a, b) in ((DOWN, (tab.top_phase, tab.bottom_phase)),
                           (UP, (tab.bottom_phase, tab.top_phase + 1.0))):
        for frac in (0.2, 0.4, 0.5, 0.7, 0.85):
            t = (a + frac * (b - a)) * T
            np.testing.assert_allclose(w.twist_rad(t), alpha_des(stroke, y) - ALPHA_D, rtol=0, atol=1e-12)
    np.testing.assert_allclose(alpha_des(DOWN, y) - ALPHA_D, np.radians(1.0))


def bilinear(phi, y, stroke):
    """A bilinear function theta = a + b phi + c y + d phi y, different per stroke."""
    a, b, c, d = (0.1, 0.3, -0.5, 0.7) if stroke == DOWN else (-0.05, -0.2, 0.4, -0.9)
    return a + b * phi + c * y + d * phi * y


def bilinear_table(phi_grid, y_grid):
    tables = []
    for s in (DOWN, UP):
        P, Y = np.meshgrid(phi_grid, y_grid, indexing="ij")
        tables.append(StrokeTable(np.asarray(phi_grid), np.asarray(y_grid), bilinear(P, Y, s)))
    return TwistTable(tables[0], tables[1], (0.009, 0.58), 0.05)


PHI_GRID = np.array([-0.5, -0.41, -0.2, -0.05, 0.0, 0.13, 0.3, 0.45, 0.6])
Y_GRID = np.array([0.0, 0.05, 0.1, 0.22, 0.3, 0.4, SEMI])


def test_bilinear_interpolation_exact_via_csv(tmp_path):
    """Bilinear interpolation reproduces a bilinear function exactly (to 1e-12 rad)
    on a non-uniform grid, after a round trip through write_twist_csv /
    read_twist_csv (repr floats are exact)."""
    path = tmp_path / "twist.csv"
    write_twist_csv(bilinear_table(PHI_GRID, Y_GRID), path)
    tab = read_twist_csv(path, (0.009, 0.58), 0.05)
    rng = np.random.default_rng(1)
    phi = rng.uniform(-0.5, 0.6, 200)
    y = rng.uniform(0.0, SEMI, 200)
    for s in (DOWN, UP):
        np.testing.assert_array_equal(tab.strokes[s].phi_rad, PHI_GRID)
        np.testing.assert_array_equal(tab.strokes[s].y_m, Y_GRID)
        np.testing.assert_allclose(tab.query(s, phi, y), bilinear(phi, y, s), rtol=0, atol=1e-12)
    # grid corners and edges are inside the table
    np.testing.assert_allclose(tab.query(DOWN, 0.6, SEMI), bilinear(0.6, SEMI, DOWN), atol=1e-12)
    np.testing.assert_allclose(tab.query(UP, -0.5, 0.0), bilinear(-0.5, 0.0, UP), atol=1e-12)


def test_table_twist_through_wing_pair(tmp_path, vehicle_path, vehicle_text):
    """A measured table (twist.source = 'table') used by WingPair: at run time the
    per-station, phi-linear lookup is still exact for a bilinear function (1e-12
    rad) at mid-stroke times of both strokes, both wings (|y| is used), where the
    blend weight is exactly 1 or 0."""
    write_twist_csv(bilinear_table(PHI_GRID, Y_GRID), tmp_path / "measured.csv")
    text = edit_field(vehicle_text, "twist", "source", "value", '"table"')
    text = edit_field(text, "twist", "table_csv", "value", '"measured.csv"')
    (tmp_path / "v.toml").write_text(text)
    w = wing_pair(load_vehicle(tmp_path / "v.toml"), 2.85)
    T = w.kinematics.period_s
    top, bot = w.kinematics.reversal_phases()
    for stroke, (a, b) in ((DOWN, (top, bot)), (UP, (bot, top + 1.0))):
        for frac in (0.2, 0.5, 0.8):
            t = (a + frac * (b - a)) * T
            assert w.twist_table.downstroke_weight(t / T % 1.0) == (1.0 if stroke == DOWN else 0.0)
            phi = thesis_phi(t, 2.85)
            np.testing.assert_allclose(w.twist_rad(t), bilinear(phi, w.span_y_m, stroke), rtol=0, atol=1e-12)


@pytest.mark.parametrize("phi,y", [(0.61, 0.1), (-0.51, 0.1), (0.0, 0.46), (0.0, -0.01), (np.nan, 0.1)])
def test_query_outside_table_is_input_error(phi, y):
    """A query outside the table (phi grid [-0.5, 0.6] rad, y [0, 0.4544] m) is an
    ParameterError, never an extrapolation (docs/model.md); one-line message."""
    tab = bilinear_table(PHI_GRID, Y_GRID)
    with pytest.raises(ParameterError) as exc:
        tab.query(DOWN, phi, y)
    assert "\n" not in str(exc.value)


def test_table_not_covering_flap_range_is_input_error(tmp_path, vehicle_text):
    """A table over phi in [-0.2, 0.2] rad cannot serve a wing flapping over
    -21.6 ... +26.7 deg (-0.377 ... 0.467 rad, eq 3.1): building the WingPair is an
    ParameterError."""
    write_twist_csv(bilinear_table(np.array([-0.2, 0.0, 0.2]), Y_GRID), tmp_path / "short.csv")
    text = edit_field(vehicle_text, "twist", "source", "value", '"table"')
    text = edit_field(text, "twist", "table_csv", "value", '"short.csv"')
    (tmp_path / "v.toml").write_text(text)
    with pytest.raises(ParameterError, match="phi_w"):
        wing_pair(load_vehicle(tmp_path / "v.toml"), 2.8)


def _csv_lines(tmp_path):
    path = tmp_path / "ok.csv"
    write_twist_csv(bilinear_table(PHI_GRID, Y_GRID), path)
    return path.read_text().splitlines()


@pytest.mark.parametrize("case", ["columns", "order", "missing-row", "duplicate-row", "bad-stroke",
                                  "not-number", "no-up-rows", "no-file"])
def test_malformed_csv_is_input_error(tmp_path, case):
    """CSVs with wrong columns, missing or repeated grid points, a bad stroke name,
    a non-number, a stroke without rows, or no file: ParameterError with a one-line
    message (docs/model.md, measured table of a full grid per stroke; the
    7 x 9 grid has 63 rows per stroke)."""
    lines = _csv_lines(tmp_path)
    assert len(lines) == 1 + 2 * PHI_GRID.size * Y_GRID.size
    if case == "columns":
        lines[0] = "stroke,phi,y,theta"
    elif case == "order":
        lines[0] = "stroke,y_m,phi_w_rad,theta_gt_rad"
    elif case == "missing-row":
        del lines[5]
    elif case == "duplicate-row":
        lines[5] = lines[6]
    elif case == "bad-stroke":
        lines[3] = lines[3].replace("down", "sideways")
    elif case == "not-number":
        lines[3] = lines[3].rsplit(",", 1)[0] + ",abc"
    elif case == "no-up-rows":
        lines = [l for l in lines if not l.startswith("up")]
    path = tmp_path / "bad.csv"
    if case != "no-file":
        path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ParameterError) as exc:
        read_twist_csv(path, (0.009, 0.58))
    assert "\n" not in str(exc.value)


def test_blend_weight_continuous_across_reversals(wing_design):
    """The downstroke weight is 1 in the downstroke, 0 in the upstroke, 0.5 at
    each reversal and ramps linearly over the 5 % window (vehicle file): sampled
    every dp = 1e-4 of a cycle (across the 0/1 wrap), no step exceeds dp / 0.05
    (the ramp slope), i.e. no jump at the reversals."""
    tab = wing_design.twist_table
    assert tab.blend_fraction == pytest.approx(0.05)
    dp = 1e-4
    p = np.arange(-0.2, 1.2, dp)
    wgt = tab.downstroke_weight(p)
    assert np.all((wgt >= 0.0) & (wgt <= 1.0))
    assert np.max(np.abs(np.diff(wgt))) <= dp / 0.05 * (1 + 1e-9)
    top, bot = tab.top_phase, tab.bottom_phase
    assert tab.downstroke_weight(top) == pytest.approx(0.5, abs=1e-12)
    assert tab.downstroke_weight(bot) == pytest.approx(0.5, abs=1e-12)
    assert tab.downstroke_weight(top + 0.026) == 1.0 and tab.downstroke_weight(bot - 0.026) == 1.0
    assert tab.downstroke_weight(bot + 0.026) == 0.0 and tab.downstroke_weight(top - 0.026 + 1.0) == 0.0
    assert tab.downstroke_weight(top + 0.0125) == pytest.approx(0.75, abs=1e-12)


@pytest.mark.parametrize("window", [0.15, 0.3, 0.45, 0.5])
def test_blend_weight_continuous_for_every_allowed_window(window):
    """The vehicle schema accepts blend_fraction up to 0.5 (fwuav_mj.vehicle.Twist).
    With the thesis flap law's reversals (top at phase 0.00897, bottom at 0.58209,
    eq 3.1: upstroke 42.7 % of the cycle) the weight must still have no jump:
    sampled every dp = 1e-4 of a cycle, no step larger than dp / window (the ramp
    slope) -- or the table must refuse the window with an ParameterError."""
    st = StrokeTable(np.array([-1.0, 1.0]), np.array([0.0, 1.0]), np.zeros((2, 2)))
    dp = 1e-4
    try:
        tab = TwistTable(st, st, (0.008974540811527112, 0.5820864781985016), window)
        wgt = tab.downstroke_weight(np.arange(-0.2, 1.2, dp))
    except ParameterError:
        return
    assert np.all((wgt >= 0.0) & (wgt <= 1.0))
    assert np.max(np.abs(np.diff(wgt))) <= dp / window * (1 + 1e-9)


@pytest.mark.parametrize("reversal", ["top", "bottom"])
def test_twist_has_no_jump_at_reversal(thesis_vehicle, reversal):
    """At a reversal phi_dot = 0, so both strokes see the same inflow and their
    twists differ by the prescribed AoA step, 9 deg * y / 0.4544 (up tip -4 vs
    down tip +5 deg). With blend_fraction = 0 the twist jumps by that step across
    the reversal (to 1e-3 rad); with the 5 % blend it changes by less than 1e-5 rad
    between phases 1e-7 cycle either side of the reversal."""
    y = None
    jumps = {}
    for blend in (0.0, 0.05):
        w = wing_pair(thesis_vehicle.replace(**{"twist.blend_fraction": blend}), F_D)
        y = w.span_y_m
        T = w.kinematics.period_s
        p = w.twist_table.top_phase if reversal == "top" else w.twist_table.bottom_phase
        before, after = w.twist_rad((p - 1e-7) * T), w.twist_rad((p + 1e-7) * T)
        jumps[blend] = after - before
    step = np.radians(9.0) * y / SEMI
    sign = 1.0 if reversal == "top" else -1.0     # top: up -> down table
    np.testing.assert_allclose(jumps[0.0], sign * step, rtol=0, atol=1e-3)
    assert np.max(np.abs(jumps[0.05])) < 1e-5
