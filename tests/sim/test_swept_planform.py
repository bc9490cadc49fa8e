"""A wing described by a planform table with leading-edge x (models/testwing
shows the format): its strips sit at their quarter-chord points, which the
strip velocities, the moment arms and the drawing use."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from fwuav_mj.errors import InputError
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.simulation import Simulation
from fwuav_mj.vehicle import load_vehicle, model_dir
from fwuav_mj.vehicle.aero_model import chord_law
from fwuav_mj.vehicle.planform import read_planform_csv

SHIFT_M = 0.05      # quarter-chord line moved forward of the hinge line


def _testwing_with(tmp_path, csv_text: str):
    src = model_dir("testwing")
    for name in ("testwing.toml", "README.md"):
        shutil.copy(src / name, tmp_path / name)
    (tmp_path / "planform.csv").write_text(csv_text)
    return load_vehicle(tmp_path / "testwing.toml")


def test_table_reads_the_leading_edge(tmp_path):
    """le_x_m is optional; with it the quarter-chord point is le_x - c/4."""
    v = _testwing_with(tmp_path, f"y_m,chord_m,le_x_m\n0.0,0.15,{0.0375 + SHIFT_M}\n0.45,0.15,{0.0375 + SHIFT_M}\n")
    law = chord_law(v)
    np.testing.assert_allclose(law.quarter_chord_x_of_y(np.array([0.0, 0.2, 0.45])), SHIFT_M, atol=1e-15)
    y, c, le = read_planform_csv(model_dir("testwing") / "planform.csv")
    assert le is None and c[0] == 0.15


def test_bad_leading_edge_column_is_one_line(tmp_path):
    """A column the table does not know is a one-line error naming the file."""
    (tmp_path / "p.csv").write_text("y_m,chord_m,sweep\n0,0.1,0\n0.4,0.1,0\n")
    with pytest.raises(InputError, match="columns must be y_m,chord_m or y_m,chord_m,le_x_m"):
        read_planform_csv(tmp_path / "p.csv")


def _cleo_with(tmp_path, csv_text: str):
    """Cleo 1.1 with its wing given as a planform table (a MuJoCo model needs
    the vehicle's inertia, which the test wing's file does not balance)."""
    text = (model_dir("cleo11") / "cleo11.toml").read_text()
    text = text.replace('planform_csv = { value = ""', 'planform_csv = { value = "planform.csv"', 1)
    (tmp_path / "cleo11.toml").write_text(text)
    (tmp_path / "planform.csv").write_text(csv_text)
    return load_vehicle(tmp_path / "cleo11.toml")


def _wing_wrenches(vehicle):
    cfg = FlightConfig(case=None, freq_hz=3.0, speed_mps=7.0, aoa_deg=5.0, duration_s=1.0, with_tail=True)
    sim = Simulation(vehicle, cfg)
    sim.pose_held(0.08, np.radians(5.0), [7.0, 0.0, 0.0])
    sim.callback.compute()
    return sim, sim.callback.wrench[:2].copy()


def test_shifted_quarter_chord_line_moves_only_the_moment(tmp_path):
    """Held fixed, each wing turns only about its hinge (the wing's x axis),
    so moving every strip along x by dx leaves the strip velocities and
    forces as they are and adds (R_wing (dx, 0, 0)) x F to each wing's
    moment about its hinge (rigid-body statics), to 1e-12."""
    table = [(0.0, 0.20), (0.2, 0.18), (0.4544, 0.08)]
    plain = _cleo_with(tmp_path, "y_m,chord_m\n" + "".join(f"{y},{c}\n" for y, c in table))
    sim, w0 = _wing_wrenches(plain)
    shifted_dir = tmp_path / "shifted"
    shifted_dir.mkdir()
    shifted = _cleo_with(shifted_dir, "y_m,chord_m,le_x_m\n" + "".join(f"{y},{c},{c / 4 + SHIFT_M}\n"
                                                                       for y, c in table))
    sim2, w1 = _wing_wrenches(shifted)
    np.testing.assert_allclose(w1[:, 0:3], w0[:, 0:3], rtol=0, atol=1e-12)
    for k, body in enumerate((sim.index.wing_left, sim.index.wing_right)):
        R = sim.data.xmat[body].reshape(3, 3)
        arm = R @ np.array([SHIFT_M, 0.0, 0.0])
        np.testing.assert_allclose(w1[k, 3:6], w0[k, 3:6] + np.cross(arm, w0[k, 0:3]), rtol=0, atol=1e-12)
