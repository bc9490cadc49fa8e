"""The inertia comparison (fwuav_mj.studies.inertia, fwuav inertia) and the
rigid-only options of fly; the command line's --json and one-line errors.

Physics fixed here: the multibody CG at phi_w is the wings' CGs
(hinge + r (0, +-cos phi_w, sin phi_w)) averaged with the fixed fuselage and
tail, so its height above the phi_w = 0 CG (the model's origin) is
z(phi) = 2 m_w r sin(phi) / m exactly: slope 2 m_w r (pi/180) 100 / m =
0.0727 cm/deg for small angles, less by sin's curvature over the stroke
(|phi_w| <= ~0.5 rad). Thesis eq 5.7's line is z = 0.053 phi_w + 0.9 (cm).
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fwuav_mj
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.studies.inertia import inertia_over_cycle
from fwuav_mj.vehicle.aero_model import chord_law
from fwuav_mj.vehicle.mass import parallel_axis, vehicle_parts

ROOT = Path(__file__).resolve().parents[2]


def _cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "fwuav_mj.cli", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


def _phi(vehicle, t, f_hz):
    a = np.asarray(vehicle.kinematics.fourier_a_rad, float)
    b = np.asarray(vehicle.kinematics.fourier_b_rad, float)
    w = 2 * math.pi * f_hz
    return a[0] + sum(a[k] * np.cos(k * w * t) + b[k - 1] * np.sin(k * w * t) for k in range(1, len(a)))


def _rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _composite_of_parts(vehicle, phi):
    """Whole-vehicle inertia about its instantaneous CG and that CG (body
    axes) from the vehicle file's parts, each wing turned about its hinge
    (axis +x left, -x right) by phi; pure numpy, no MuJoCo."""
    strips = chord_law(vehicle).strips(vehicle.wing.strips_per_wing)
    parts = vehicle_parts(vehicle, strips.mean_chord_m)
    w = vehicle.wing
    posed = []
    for p in parts.values():
        if p.name.startswith("wing"):
            side = 1.0 if p.name == "wing_left" else -1.0
            hinge = np.array([w.hinge_x_m, side * w.hinge_y_m, w.hinge_z_m])
            R = _rot_x(side * phi)
            posed.append((p.mass_kg, hinge + R @ (p.com_m - hinge), R @ p.inertia_kgm2 @ R.T))
        else:
            posed.append((p.mass_kg, p.com_m, p.inertia_kgm2))
    m = sum(x[0] for x in posed)
    cg = sum(x[0] * x[1] for x in posed) / m
    I = sum(parallel_axis(mi, ci - cg, Ii) for mi, ci, Ii in posed)
    return I, cg


@pytest.fixture(scope="module")
def inertia_cycle(vehicle):
    """What ``fwuav inertia --case trim-3hz`` computes over one flap cycle:
    inertia_over_cycle at the case's frequency."""
    return inertia_over_cycle(vehicle, FlightConfig.from_case(vehicle, "trim-3hz").freq_hz)


def test_inertia_cli_json_and_plots(tmp_path):
    """``fwuav inertia --case trim-3hz --duration 2 --json P --out DIR``:
    exit 0; JSON keys inertia_variation_percent (xx, yy, zz),
    cg_shift_fit (slope_cm_per_deg, offset_cm), thesis_cg_line equal to eq
    5.7's [0.053, 0.9], modes with the multibody and rigid summaries of the
    2 s flights (status ok, duration 2 s); the PNG files are written (PNG
    signature, non-empty)."""
    js, out = tmp_path / "i.json", tmp_path / "plots"
    p = _cli("inertia", "--case", "trim-3hz", "--duration", "2", "--json", str(js), "--out", str(out))
    assert p.returncode == 0, p.stdout + p.stderr
    r = json.loads(js.read_text())
    assert r["case"] == "trim-3hz"
    assert set(r["inertia_variation_percent"]) == {"xx", "yy", "zz"}
    assert set(r["cg_shift_fit"]) == {"slope_cm_per_deg", "offset_cm"}
    assert r["thesis_cg_line"] == [0.053, 0.9]
    assert set(r["modes"]) == {"multibody", "rigid"}
    for mode in ("multibody", "rigid"):
        s = r["modes"][mode]
        assert s["status"] == "ok", s.get("message")
        assert s["duration_s"] == pytest.approx(2.0, abs=1e-6)
    pngs = sorted(out.glob("*.png"))
    assert len(pngs) >= 3
    for png in pngs:
        data = png.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000


def test_inertia_cg_fit_is_the_wings_sin_law(vehicle, inertia_cycle):
    """The fitted CG slope is the least-squares line of the exact multibody
    CG height z = 2 m_w r sin(phi) / m against phi_w (deg) over the cycle's
    121 samples (t = i / (121 f), i = 0..120), to 1e-9 cm/deg and 1e-9 cm;
    it lies between the small-angle slope 2 m_w r (pi/180) 100 / m = 0.0727
    cm/deg times sin(phi_max)/phi_max (the chord of sin across the stroke) and
    the small-angle slope itself; the offset is ~0 (|b| < 0.01 cm: the model's
    origin is the CG at phi_w = 0, unlike the thesis' 0.9 cm)."""
    fit = inertia_cycle["cg_shift_fit"]
    w = vehicle.wing
    m = vehicle.total_mass_kg
    small = 2 * w.mass_kg * w.cg_from_hinge_m * math.radians(1.0) * 100.0 / m
    assert small == pytest.approx(0.07268, rel=1e-3)
    f = 3.0
    t = np.arange(121) / (121 * f)
    phi = _phi(vehicle, t, f)
    z_cm = 100.0 * 2 * w.mass_kg * w.cg_from_hinge_m * np.sin(phi) / m
    slope, offset = np.polyfit(np.degrees(phi), z_cm, 1)
    assert fit["slope_cm_per_deg"] == pytest.approx(slope, abs=1e-9)
    assert fit["offset_cm"] == pytest.approx(offset, abs=1e-9)
    pmax = np.abs(phi).max()
    assert small * math.sin(pmax) / pmax < fit["slope_cm_per_deg"] < small
    assert abs(fit["offset_cm"]) < 0.01


def test_inertia_variation_is_the_parts_composite(vehicle, inertia_cycle):
    """inertia_variation_percent = (max - min) / mean x 100 of each diagonal
    element of the whole-vehicle inertia about its instantaneous CG over the
    cycle's samples, here from the vehicle file's parts with the wings turned
    about their hinges (no MuJoCo), to 1e-6 percentage points. At phi_w = 0
    that composite is the vehicle file's inertia (1e-12), and flapping must
    vary it (Fig 1.3): each variation > 1 %."""
    got = inertia_cycle["inertia_variation_percent"]
    I0, cg0 = _composite_of_parts(vehicle, 0.0)
    np.testing.assert_allclose(I0, np.diag([0.0049, 0.0039, 0.0083]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(cg0, 0.0, rtol=0, atol=1e-12)
    f = 3.0
    phi = _phi(vehicle, np.arange(121) / (121 * f), f)
    diag = np.array([np.diag(_composite_of_parts(vehicle, p)[0]) for p in phi])
    for k, ax in enumerate(("xx", "yy", "zz")):
        expect = (diag[:, k].max() - diag[:, k].min()) / diag[:, k].mean() * 100.0
        assert got[ax] == pytest.approx(expect, abs=1e-6), ax
        assert got[ax] > 1.0


def test_pitch_damping_needs_rigid_inertia():
    """``fwuav fly --pitch-damping`` without ``--inertia rigid``: eq 5.17
    belongs to the rigid model, so it is refused: non-zero exit, exactly one
    line on stderr naming pitch-damping, no traceback."""
    p = _cli("fly", "--pitch-damping", "--duration", "0.1", "--no-log", "--quiet", timeout=120)
    assert p.returncode != 0
    assert "Traceback" not in p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, p.stderr
    assert "pitch-damping" in lines[0]


def test_pitch_damping_with_rigid_runs():
    """Rigid inertia with the eq 5.17 pitch damping (``fwuav fly --inertia
    rigid --pitch-damping``) is accepted: a completed 0.2 s run (summary
    status ok, duration 0.2 s)."""
    s = fwuav_mj.fly(case="trim-3hz", inertia="rigid", pitch_damping_eq517=True, duration_s=0.2).summary.to_dict()
    assert s["status"] == "ok"
    assert s["duration_s"] == pytest.approx(0.2, abs=1e-9)
