"""the independent rigid-body reference (fwuav_mj.reference.rigid_body) and the
MuJoCo rigid model against it (fwuav_mj.studies.verify_rigid).

The reference integrates thesis eqs 4.1, 4.2, 4.8 and 4.12 (NED frames, R2 of
eq 3.8, 3-2-1 Euler angles) with fixed-step RK4. Its own physics is checked
with the loads switched off: free fall (eq 4.8 with F = 0), torque-free
rotation (eq 4.12 with M = 0) and the rotation matrix. Targets for the MuJoCo
comparison (trim-3hz, 2 s, dt 1e-3 s, both RK4; those of ``fwuav
verify-rigid``): max_rel_dev_airspeed < 1e-3, max_abs_dev_pitch_deg < 0.05,
max_abs_dev_q_radps < 0.01.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from fwuav_mj.reference.rigid_body import D, RigidBodyReference, r2_body_to_ned
from fwuav_mj.sim.frames import quat_from_euler, rotation_from_quat
from fwuav_mj.vehicle.aero_model import wing_pair

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def _no_callback_left_behind():
    yield
    if mujoco.get_mjcb_passive() is not None:
        mujoco.set_mjcb_passive(None)


class _NoLoads(RigidBodyReference):
    """The reference with every load (aero, eq 3.18, tail, drag) removed."""

    def _loads_zup(self, t, v_b, w_b):
        return np.zeros(3), np.zeros(3)


@pytest.fixture(scope="module")
def no_loads(vehicle):
    return _NoLoads(vehicle, wing_pair(vehicle, 3.0))


@pytest.mark.parametrize("pitch_deg", [0.0, 10.0])
def test_reference_free_fall(vehicle, no_loads, pitch_deg):
    """Eq 4.8 with F_b = 0 from rest (V0 = 0, no rates), 1 s at dt = 1e-3 s:
    the velocity in NED is (0, 0, g t) and the drop g t^2 / 2 (NED z from
    -100 m to -100 + 4.905 m), whatever the (constant) pitch attitude. RK4 is
    exact on this polynomial motion: 1e-9 m/s, 1e-9 m. Attitude unchanged."""
    g = vehicle.environment.gravity_mps2
    assert g == 9.81
    s0 = no_loads.initial_state(0.0, 0.0, math.radians(pitch_deg), 100.0)
    assert s0[2] == -100.0
    rr = no_loads.run(s0, 1.0, 1e-3)
    s = rr.state[-1]
    assert rr.t_s[-1] == pytest.approx(1.0, abs=1e-12)
    v_ned = r2_body_to_ned(*s[6:9]) @ s[3:6]
    np.testing.assert_allclose(v_ned, [0.0, 0.0, g * 1.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(s[0:3], [0.0, 0.0, -100.0 + 0.5 * g], rtol=0, atol=1e-9)
    np.testing.assert_allclose(s[6:12], [0.0, math.radians(pitch_deg), 0.0, 0.0, 0.0, 0.0], rtol=0, atol=1e-12)
    assert rr.altitude_m[-1] == pytest.approx(100.0 - 0.5 * g, abs=1e-9)


def test_reference_torque_free_rotation_conserves_momentum(vehicle, no_loads):
    """Eq 4.12 with M = 0 and the vehicle file's diagonal inertia (0.0049,
    0.0039, 0.0083 kg m^2; all distinct, so the body rates themselves change,
    here by ~0.9 rad/s in 1 s from (1.5, -2, 0.7) rad/s): the inertial angular
    momentum H = R2 I w and the kinetic energy w.I w / 2 are constant, 1e-9
    relative over 1 s at dt = 1e-3 s (RK4's error here is ~1e-13)."""
    ref = _NoLoads(vehicle, no_loads.wing)
    ref.g = 0.0
    I = ref.inertia_ned
    np.testing.assert_allclose(I, np.diag([0.0049, 0.0039, 0.0083]), rtol=0, atol=1e-15)
    s0 = np.zeros(12)
    s0[6:9] = (0.2, 0.3, -0.4)
    s0[9:12] = (1.5, -2.0, 0.7)
    rr = ref.run(s0, 1.0, 1e-3)
    H = np.array([r2_body_to_ned(*st[6:9]) @ I @ st[9:12] for st in rr.state])
    E = np.array([0.5 * st[9:12] @ I @ st[9:12] for st in rr.state])
    assert np.abs(rr.state[:, 9:12] - s0[9:12]).max() > 0.3       # really tumbling
    assert np.abs(H - H[0]).max() < 1e-9 * np.linalg.norm(H[0])
    assert np.abs(E - E[0]).max() < 1e-9 * E[0]
    np.testing.assert_allclose(rr.state[:, 0:6], 0.0, rtol=0, atol=0)   # no force: stays at rest


def test_r2_is_a_rotation_and_matches_the_mujoco_attitude():
    """R2 (eq 3.8, body to NED, 3-2-1 Euler angles) is orthonormal with
    det +1 (1e-12), and for random angles (roll, yaw in (-pi, pi), pitch in
    (-pi/2, pi/2)) the MuJoCo attitude of the same angles,
    fwuav_mj.sim.frames.quat_from_euler, is the same rotation seen in z-up axes:
    R_mj = D R2 D with D = diag(1, -1, -1), to 1e-12. Checks one known
    angle too: pitch nose-up 30 deg turns the NED nose to (cos, 0, -sin)."""
    rng = np.random.default_rng(5)
    for _ in range(50):
        roll, yaw = rng.uniform(-math.pi, math.pi, 2)
        pitch = rng.uniform(-0.49 * math.pi, 0.49 * math.pi)
        R = r2_body_to_ned(roll, pitch, yaw)
        np.testing.assert_allclose(R @ R.T, np.eye(3), rtol=0, atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
        R_mj = rotation_from_quat(quat_from_euler(roll, pitch, yaw))
        np.testing.assert_allclose(R_mj, D @ R @ D, rtol=0, atol=1e-12)
    th = math.radians(30.0)
    np.testing.assert_allclose(r2_body_to_ned(0.0, th, 0.0) @ [1.0, 0.0, 0.0],
                               [math.cos(th), 0.0, -math.sin(th)], rtol=0, atol=1e-15)


# ------------------------------------------------- MuJoCo rigid vs reference

def test_verify_rigid_meets_its_targets(vehicle):
    """fwuav_mj.studies.verify_rigid.verify_rigid(vehicle, "trim-3hz", 2.0, 1e-3):
    the MuJoCo rigid model and the independent numpy RK4 of eqs 4.1-4.12
    agree: max_rel_dev_airspeed < 1e-3, max_abs_dev_pitch_deg < 0.05,
    max_abs_dev_q_radps < 0.01, the run completes (status ok) over
    the requested 2 s at 1e-3 s."""
    from fwuav_mj.studies.verify_rigid import verify_rigid
    r = verify_rigid(vehicle, "trim-3hz", 2.0, 1e-3)
    assert r["status"] == "ok"
    assert r["case"] == "trim-3hz" and r["duration_s"] == 2.0 and r["dt_s"] == 1e-3
    assert 0.0 <= r["max_rel_dev_airspeed"] < 1e-3
    assert 0.0 <= r["max_abs_dev_pitch_deg"] < 0.05
    assert 0.0 <= r["max_abs_dev_q_radps"] < 0.01
    assert r["speed_ratio"] > 0.0


def test_verify_rigid_cli_writes_json(tmp_path):
    """``fwuav verify-rigid --json P`` (defaults: trim-3hz, 2 s, dt 1e-3 s):
    exit 0 and a JSON with max_rel_dev_airspeed < 1e-3,
    max_abs_dev_pitch_deg < 0.05, max_abs_dev_q_radps < 0.01 and a positive
    speed_ratio (reference wall time / MuJoCo wall time)."""
    out = tmp_path / "v.json"
    p = subprocess.run([sys.executable, "-m", "fwuav_mj.cli", "verify-rigid", "--json", str(out)], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    r = json.loads(out.read_text())
    assert r["max_rel_dev_airspeed"] < 1e-3
    assert r["max_abs_dev_pitch_deg"] < 0.05
    assert r["max_abs_dev_q_radps"] < 0.01
    assert isinstance(r["speed_ratio"], float) and r["speed_ratio"] > 0.0
    assert r["duration_s"] == 2.0 and r["dt_s"] == 1e-3
