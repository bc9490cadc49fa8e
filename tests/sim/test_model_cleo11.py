"""Facts of the compiled Cleo 1.1 MuJoCo model (docs/).

References: docs/README.md (model folder contents; masses of thesis
section 1.1: fuselage 270 g with avionics, each wing 33 g), the vehicle file
models/cleo11/cleo11.toml ([vehicle] inertia of the whole vehicle about its CG
at phi_w = 0; the tail's mass is part of the fuselage's 270 g), the comment of
cleo11.xml (the fuselage frame origin is the whole-vehicle centre of mass at
phi_w = 0) and fwuav_mj.vehicle.mass.vehicle_inertia (the vehicle file's tensor,
body axes x nose, y left, z up).

The composite inertia is computed here from MuJoCo's own compiled numbers
(body_mass, body_inertia in the principal frame ximat, centre xipos), not from
fwuav_mj.vehicle.mass' parts.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from fwuav_mj.sim.model import MODEL_DIR, ModelOptions, build_model
from fwuav_mj.vehicle.mass import vehicle_inertia

VEHICLE_BODIES = ("fuselage", "wing_left", "wing_right", "tail")


@pytest.fixture(scope="module")
def model_tail(vehicle):
    return build_model(vehicle, ModelOptions(timestep_s=1e-3, with_tail=True))


@pytest.fixture(scope="module")
def model_notail(vehicle):
    return build_model(vehicle, ModelOptions(timestep_s=1e-3, with_tail=False))


def _reference_pose(m, vehicle):
    """Fuselage at the world origin, level (world axes = body axes), phi_w = 0,
    tail hinge at the vehicle file's setting angle (thesis section 5.2.3)."""
    d = mujoco.MjData(m)
    d.qpos[:] = m.qpos0
    if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "tail_pitch") >= 0:
        d.qpos[m.joint("tail_pitch").qposadr[0]] = math.radians(vehicle.tail.setting_deg)
    for j in ("flap_left", "flap_right"):
        d.qpos[m.joint(j).qposadr[0]] = 0.0
    mujoco.mj_forward(m, d)
    return d


def _composite(m, d):
    """Total mass, centre of mass and inertia about it (world axes) of all bodies."""
    bodies = range(1, m.nbody)
    mass = sum(m.body_mass[b] for b in bodies)
    com = sum(m.body_mass[b] * d.xipos[b] for b in bodies) / mass
    inertia = np.zeros((3, 3))
    for b in bodies:
        R = d.ximat[b].reshape(3, 3)
        r = d.xipos[b] - com
        inertia += R @ np.diag(m.body_inertia[b]) @ R.T + m.body_mass[b] * (r @ r * np.eye(3) - np.outer(r, r))
    return mass, com, inertia


@pytest.mark.parametrize("name", ["cleo11.xml", "scene.xml", "cleo11.toml", "README.md"])
def test_model_folder_has_its_files(name):
    """docs/README.md: models/cleo11/ holds the MJCF (cleo11.xml,
    scene.xml), the vehicle file cleo11.toml, and a README."""
    path = MODEL_DIR / name
    assert MODEL_DIR.name == "cleo11" and MODEL_DIR.parent.name == "models"
    assert path.is_file() and path.stat().st_size > 0, f"missing {path}"


def test_model_has_the_four_bodies_and_joints(model_tail, model_notail):
    """docs/README.md: free fuselage ('root'), two wings on hinges whose
    axes are parallel to body x (mirrored for the right wing so phi_w > 0 is
    wing-up for both, section 2), and a tail on a pitch hinge (axis along body
    y) carrying the fin on a vertical rudder hinge (axis along the tail's z);
    the tailless variant drops the tail body, joint and servo, the no-fin
    variant the rudder. Axes exact."""
    m = model_tail
    assert m.joint("root").type == mujoco.mjtJoint.mjJNT_FREE
    assert m.body(m.joint("root").bodyid[0]).name == "fuselage"
    np.testing.assert_array_equal(m.joint("flap_left").axis, [1, 0, 0])
    np.testing.assert_array_equal(m.joint("flap_right").axis, [-1, 0, 0])
    assert abs(m.joint("tail_pitch").axis[1]) == 1.0 and m.joint("tail_pitch").axis[[0, 2]].tolist() == [0, 0]
    for b in ("wing_left", "wing_right", "tail"):
        assert m.body_parentid[m.body(b).id] == m.body("fuselage").id
    np.testing.assert_array_equal(m.joint("rudder").axis, [0, 0, 1])
    assert m.body_parentid[m.body("rudder").id] == m.body("tail").id
    assert m.nv == 6 + 4 and model_notail.nv == 6 + 2
    assert mujoco.mj_name2id(model_notail, mujoco.mjtObj.mjOBJ_BODY, "tail") == -1
    assert mujoco.mj_name2id(model_notail, mujoco.mjtObj.mjOBJ_ACTUATOR, "tail_pitch") == -1


def test_wing_up_is_positive_for_both_hinges(model_tail):
    """docs/frames.md: phi_w > 0 raises both wing tips (world z up,
    fuselage level). A point 0.4 m out along each wing at phi = +0.3 rad must
    be at z_hinge + 0.4 sin(0.3), to 1e-12 m."""
    m = model_tail
    d = mujoco.MjData(m)
    for j in ("flap_left", "flap_right"):
        d.qpos[m.joint(j).qposadr[0]] = 0.3
    mujoco.mj_kinematics(m, d)
    for name, side in (("wing_left", 1.0), ("wing_right", -1.0)):
        b = m.body(name).id
        tip = d.xpos[b] + d.xmat[b].reshape(3, 3) @ np.array([0.0, side * 0.4, 0.0])
        assert tip[2] - d.xpos[b][2] == pytest.approx(0.4 * math.sin(0.3), abs=1e-12), name
        assert side * (tip[1] - d.xpos[b][1]) == pytest.approx(0.4 * math.cos(0.3), abs=1e-12), name


@pytest.mark.parametrize("with_tail", [True, False])
def test_total_mass_is_fuselage_plus_two_wings(vehicle, model_tail, model_notail, with_tail):
    """Thesis section 1.1 / vehicle file: fuselage 270 g (tail included) plus
    two wings of 33 g; the compiled model's total equals
    fuselage.mass_kg + 2 wing.mass_kg to 1e-12 kg, with or without the tail
    (without it, its 8 g stay in the fuselage)."""
    m = model_tail if with_tail else model_notail
    expect = vehicle.fuselage.mass_kg + 2 * vehicle.wing.mass_kg
    assert sum(m.body_mass[1:]) == pytest.approx(expect, abs=1e-12)
    assert mujoco.mj_getTotalmass(m) == pytest.approx(expect, abs=1e-12)
    assert m.body_mass[m.body("wing_left").id] == pytest.approx(vehicle.wing.mass_kg, abs=1e-15)
    assert m.body_mass[m.body("wing_right").id] == pytest.approx(vehicle.wing.mass_kg, abs=1e-15)


@pytest.mark.parametrize("with_tail", [True, False])
def test_composite_inertia_equals_vehicle_file(vehicle, model_tail, model_notail, with_tail):
    """Whole-vehicle inertia about its CG at phi_w = 0, tail at its setting
    angle, body axes, computed from MuJoCo's compiled bodies (parallel-axis sum
    of R diag(I) R^T + m (r.r 1 - r r^T)), equals the vehicle file's
    vehicle_inertia(vehicle) to 1e-9 kg m^2 (entries ~ 5e-3: a relative 2e-7,
    round-off of the inertia decomposition is ~ 1e-16 relative)."""
    m = model_tail if with_tail else model_notail
    d = _reference_pose(m, vehicle)
    _, _, inertia = _composite(m, d)
    np.testing.assert_allclose(inertia, vehicle_inertia(vehicle), rtol=0, atol=1e-9)


@pytest.mark.parametrize("with_tail", [True, False])
def test_fuselage_origin_is_vehicle_cg_at_phi_zero(vehicle, model_tail, model_notail, with_tail):
    """cleo11.xml and fwuav_mj.vehicle.mass: the fuselage frame origin is the
    whole-vehicle centre of mass at phi_w = 0 (tail at its setting, its own CG
    on the hinge). MuJoCo's subtree_com of the fuselage and the composite CG
    computed here must both be at the fuselage origin to 1e-12 m."""
    m = model_tail if with_tail else model_notail
    d = _reference_pose(m, vehicle)
    _, com, _ = _composite(m, d)
    fus = m.body("fuselage").id
    np.testing.assert_allclose(com, d.xpos[fus], rtol=0, atol=1e-12)
    np.testing.assert_allclose(d.subtree_com[fus], d.xpos[fus], rtol=0, atol=1e-12)


def test_hinges_and_tail_at_vehicle_file_offsets(vehicle, model_tail):
    """Vehicle file: wing hinges at (hinge_x, +-hinge_y, hinge_z) from the
    fuselage origin (left +y), tail hinge at arm_m behind it on the x axis
    (thesis l_T, section 5.2). Exact to 1e-15 m."""
    m, w = model_tail, vehicle.wing
    np.testing.assert_allclose(m.body_pos[m.body("wing_left").id], [w.hinge_x_m, w.hinge_y_m, w.hinge_z_m],
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(m.body_pos[m.body("wing_right").id], [w.hinge_x_m, -w.hinge_y_m, w.hinge_z_m],
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(m.body_pos[m.body("tail").id], [-vehicle.tail.arm_m, 0.0, 0.0], rtol=0, atol=1e-15)


def test_wing_centre_of_mass_from_hinge(vehicle, model_tail):
    """Vehicle file wing.cg_from_hinge_m (docs/parameters.md: 0.212 m, the
    area centroid): each wing's CG is that far out along the span from its
    hinge, on the hinge line (x, z offsets 0), to 1e-12 m."""
    m = model_tail
    for name, side in (("wing_left", 1.0), ("wing_right", -1.0)):
        ipos = m.body_ipos[m.body(name).id]
        np.testing.assert_allclose(ipos, [0.0, side * vehicle.wing.cg_from_hinge_m, 0.0], rtol=0, atol=1e-12)


def test_scene_model_steps_without_warnings_with_servos_holding(vehicle):
    """Scene model (ModelOptions(scene=True): floor, light, sky, no contacts)
    stepped 1 s with gravity, the flap servos holding phi_w = 0 and the tail
    servo at its setting: MuJoCo raises no warning (every data.warning counter
    0). Uniform gravity produces no internal load in free fall (equivalence
    principle), so the hinges stay where the servos hold them: |phi| < 1e-9
    rad, tail within 1e-9 rad of its setting; and the CG falls g t^2 / 2 =
    4.905 m within the first-order integrator's error g T dt / 2 ~ 5e-3 m."""
    m = build_model(vehicle, ModelOptions(timestep_s=1e-3, scene=True))
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor") >= 0
    d = mujoco.MjData(m)
    setting = math.radians(vehicle.tail.setting_deg)
    d.qpos[m.joint("tail_pitch").qposadr[0]] = setting
    d.ctrl[:] = 0.0
    d.ctrl[m.actuator("tail_pitch").id] = setting
    mujoco.mj_forward(m, d)
    fus = m.body("fuselage").id
    z0 = d.subtree_com[fus][2]
    for _ in range(1000):
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    counts = {mujoco.mjtWarning(i).name: d.warning[i].number for i in range(len(d.warning))}
    assert all(n == 0 for n in counts.values()), counts
    for j in ("flap_left", "flap_right"):
        assert abs(d.qpos[m.joint(j).qposadr[0]]) < 1e-9, j
    assert abs(d.qpos[m.joint("tail_pitch").qposadr[0]] - setting) < 1e-9
    g = vehicle.environment.gravity_mps2
    assert z0 - d.subtree_com[fus][2] == pytest.approx(0.5 * g * d.time ** 2, abs=0.5 * g * d.time * 1e-3 * 1.5)
