"""A wing described by a planform table (aero.geometry.TableChordLaw) and the
test wing of models/testwing."""
from __future__ import annotations

import numpy as np
import pytest

from aero.errors import ParameterError
from aero.geometry import TableChordLaw
from aero.held_fixed import held_fixed_forces
from aero.lifting_line import LiftingLine
from fwuav_mj.vehicle import load_vehicle, model_dir
from fwuav_mj.vehicle.aero_model import chord_law, wing_pair


def test_rectangular_table_wing_geometry():
    """A (0, 0.15), (0.45, 0.15) m table: 50 cosine-spaced strips from root to
    tip covering exactly 0.45 m, area 0.0675 m^2, mean chord 0.15 m."""
    st = TableChordLaw([0.0, 0.45], [0.15, 0.15]).strips(50)
    assert st.edges_m[0] == 0.0 and st.edges_m[-1] == pytest.approx(0.45, abs=1e-15)
    assert st.area_m2 == pytest.approx(0.0675, rel=1e-12)
    assert st.mean_chord_m == pytest.approx(0.15, rel=1e-12)
    np.testing.assert_allclose(st.chord_m, 0.15, rtol=1e-12)


def test_rectangular_wing_lift_slope_is_the_lifting_line_value():
    """Both table wings together, aspect ratio 6 at a0 = 2 pi: the lifting
    line's C_L_alpha is 2 pi / (1 + 2 pi (1 + tau) / (pi AR)) with Glauert's
    tau = 0.17-0.19 for a rectangular wing of AR 6, i.e. 4.50-4.52 /rad
    (Anderson, Fundamentals of Aerodynamics, Fig 5.20); within 1 %."""
    line = LiftingLine.from_strips(TableChordLaw([0.0, 0.45], [0.15, 0.15]).strips(50))
    alpha, V = np.radians(2.0), 10.0
    gamma, _ = line.solve(alpha, V)
    lift_per_rho = V * np.sum(gamma * line.width_m)           # L / rho = V * integral of Gamma
    cl = lift_per_rho / (0.5 * V * V * 2 * 0.0675)
    assert cl / alpha == pytest.approx(4.51, rel=0.01)


@pytest.mark.parametrize("y,c", [([0.1, 0.4], [0.1, 0.1]), ([0.0, 0.3, 0.2], [0.1, 0.1, 0.1]),
                                 ([0.0, 0.4], [0.1, -0.1]), ([0.0], [0.1])])
def test_bad_tables_are_refused(y, c):
    """A table that does not start at the root, does not increase, has a
    non-positive chord or a single row: one-line ParameterError."""
    with pytest.raises(ParameterError, match="planform table"):
        TableChordLaw(y, c)


def test_the_test_wing_folder_is_a_complete_vehicle():
    """models/testwing holds its vehicle file, planform and README; the file
    loads, its wing is the table (not the thesis fits) and untwisted, and it
    has no flight case that needs a tail."""
    folder = model_dir("testwing")
    for name in ("testwing.toml", "planform.csv", "README.md"):
        assert (folder / name).is_file(), name
    v = load_vehicle(folder / "testwing.toml")
    law = chord_law(v)
    assert isinstance(law, TableChordLaw) and law.semi_span_m == 0.45
    wing = wing_pair(v, v.cases["forces"].freq_hz)
    assert np.max(np.abs(wing.table_down)) < 1e-12 and np.max(np.abs(wing.table_up)) < 1e-12
    assert not any(c.tail for c in v.cases.values())
    case = v.cases["forces"]
    held = held_fixed_forces(wing, case.speed_mps, np.radians(case.aoa_deg))
    assert np.isfinite(held.lift_N).all() and held.lift_N.mean() > 0.0
