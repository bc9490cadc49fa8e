"""The two inertia models as built (docs/model.md).

Multibody: the fuselage, two massive wings and the tail, whose composite
inertia at phi_w = 0 (tail at its setting) must be the vehicle file's tensor
(models/cleo11/cleo11.toml [vehicle], fwuav_mj.vehicle.mass.vehicle_inertia).
Rigid (thesis section 4, eqs 4.8 and 4.12): one body of total mass (fuselage
270 g with the tail, plus 2 x 33 g wings, thesis section 1.1) and exactly the
vehicle file's constant inertia; wings only posed (placeholder masses of the
vehicle file's [rigid] wing_placeholder_mass_kg, no actuators), tail welded.
Eq 5.17's -q_dot I_yy pitch term is the rigid body's I_yy doubled.

Numbers here come from the vehicle file and physics, never from a run.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from fwuav_mj.sim.model import ModelOptions, build_model
from fwuav_mj.studies.inertia import composite_inertia
from fwuav_mj.vehicle.mass import vehicle_inertia


def _quat_mat(q):
    m = np.empty(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, float))
    return m.reshape(3, 3)


def _body_full_inertia(m, b):
    """A body's inertia about its own CoM in its body frame (principal values
    body_inertia in the frame body_iquat)."""
    R = _quat_mat(m.body_iquat[b])
    return R @ np.diag(m.body_inertia[b]) @ R.T


def _at_reference_pose(m, vehicle):
    d = mujoco.MjData(m)
    if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "tail_pitch") >= 0:
        d.qpos[m.joint("tail_pitch").qposadr[0]] = math.radians(vehicle.tail.setting_deg)
    for j in ("flap_left", "flap_right"):
        d.qpos[m.joint(j).qposadr[0]] = 0.0
    mujoco.mj_forward(m, d)      # kinematics, com, crb
    return d


@pytest.fixture(scope="module")
def multibody(vehicle):
    m = build_model(vehicle, ModelOptions())
    return m, _at_reference_pose(m, vehicle)


@pytest.fixture(scope="module")
def rigid(vehicle):
    m = build_model(vehicle, ModelOptions(inertia="rigid"))
    return m, _at_reference_pose(m, vehicle)


def test_multibody_composite_inertia_is_the_vehicle_files(vehicle, multibody):
    """At phi_w = 0 with the tail at its setting (-16 deg, thesis section
    5.2.3) the whole multibody vehicle about its CoM has the vehicle file's
    inertia (Ixx 0.0049, Iyy 0.0039, Izz 0.0083, Ixz 0 kg m^2) to 1e-9 kg m^2,
    computed three ways: fwuav_mj.studies.inertia.composite_inertia; a parallel-axis
    sum written here from the compiled body_mass / body_ipos / body_iquat /
    body_inertia and the bodies' poses (R, p) built from body_pos/body_quat
    and the joint angles; MuJoCo's own composite rigid-body inertia crb of
    the fuselage subtree (10-vector: Ixx Iyy Izz Ixy Ixz Iyz, m r, m about
    subtree_com). Its CoM is the fuselage origin (cleo11.xml: the origin is
    the vehicle CG at phi_w = 0) to 1e-12 m and the mass is 0.336 kg."""
    m, d = multibody
    fus = m.body("fuselage").id
    target = vehicle_inertia(vehicle)
    assert target[0, 0] == 0.0049 and target[1, 1] == 0.0039 and target[2, 2] == 0.0083

    I_a, com_a = composite_inertia(m, d, fus)
    np.testing.assert_allclose(I_a, target, rtol=0, atol=1e-9)
    np.testing.assert_allclose(com_a, np.zeros(3), rtol=0, atol=1e-12)

    # Own sum: fuselage at the world origin, level; children posed by their
    # joints about the joint axis (in the parent frame) by qpos.
    mass, first, parts, poses = 0.0, np.zeros(3), [], {}
    for b in range(1, m.nbody):          # MuJoCo orders a parent before its children
        parent = m.body_parentid[b]
        if parent == 0:
            R, p = np.eye(3), np.zeros(3)
        else:
            R = _quat_mat(m.body_quat[b])
            p = m.body_pos[b].copy()
            if m.body_jntnum[b]:
                j = m.body_jntadr[b]
                ang = d.qpos[m.jnt_qposadr[j]]
                qj = np.empty(4)
                mujoco.mju_axisAngle2Quat(qj, m.jnt_axis[j], ang)
                R = R @ _quat_mat(qj)
            R_parent, p_parent = poses[parent]
            R, p = R_parent @ R, p_parent + R_parent @ p
        poses[b] = (R, p)
        c = p + R @ m.body_ipos[b]
        Ib = R @ _body_full_inertia(m, b) @ R.T
        parts.append((m.body_mass[b], c, Ib))
        mass += m.body_mass[b]
        first += m.body_mass[b] * c
    com_b = first / mass
    I_b = sum(Ib + mb * ((c - com_b) @ (c - com_b) * np.eye(3) - np.outer(c - com_b, c - com_b))
              for mb, c, Ib in parts)
    assert mass == pytest.approx(vehicle.fuselage.mass_kg + 2 * vehicle.wing.mass_kg, abs=1e-12)
    assert mass == pytest.approx(0.336, abs=1e-12)
    np.testing.assert_allclose(com_b, np.zeros(3), rtol=0, atol=1e-12)
    np.testing.assert_allclose(I_b, target, rtol=0, atol=1e-9)

    crb = d.crb[fus]
    I_c = np.array([[crb[0], crb[3], crb[4]], [crb[3], crb[1], crb[5]], [crb[4], crb[5], crb[2]]])
    assert crb[9] == pytest.approx(0.336, abs=1e-12)
    np.testing.assert_allclose(crb[6:9], np.zeros(3), rtol=0, atol=1e-12)
    np.testing.assert_allclose(I_c, target, rtol=0, atol=1e-9)


def test_multibody_wings_carry_their_mass(vehicle, multibody):
    """The multibody wings are the vehicle file's 33 g each (thesis section
    1.1), the tail its 8 g (of which the rudder body, the fin on its hinge,
    holds the fin's 2 g, mass-balanced on the hinge), and the fuselage body
    the rest of the 270 g (262 g): the time-varying inertia and CG shift
    come from these masses."""
    m, _ = multibody
    fin = vehicle.fin.mass_kg
    assert m.body("wing_left").mass[0] == pytest.approx(0.033, abs=1e-15)
    assert m.body("wing_right").mass[0] == pytest.approx(0.033, abs=1e-15)
    assert m.body("tail").mass[0] == pytest.approx(vehicle.tail.mass_kg - fin, abs=1e-15)
    assert m.body("rudder").mass[0] == pytest.approx(fin, abs=1e-15)
    np.testing.assert_allclose(m.body("rudder").ipos, np.zeros(3), rtol=0, atol=1e-15)
    assert m.body("fuselage").mass[0] == pytest.approx(0.270 - vehicle.tail.mass_kg, abs=1e-15)
    assert m.nu == 6     # two flap servos (position + rate), the tail servo and the rudder servo


def test_rigid_model_is_one_body_of_the_vehicle_files_inertia(vehicle, rigid):
    """The rigid (thesis) model: the fuselage body holds the total mass
    fuselage + 2 wings = 0.270 + 2 x 0.033 = 0.336 kg (to 1e-15 kg) with its
    CoM at its origin and exactly the vehicle file's inertia (to 1e-15 kg m^2,
    round-off of MuJoCo's principal-axes storage); each wing body has the
    placeholder mass wing_placeholder_mass_kg (1e-9 kg, below 1e-6 of a wing); the tail is welded
    (no tail_pitch joint) and massless; there are no actuators (nu = 0) and
    the only joints are the free root and the two posed flap hinges."""
    m, _ = rigid
    fus = m.body("fuselage").id
    assert m.body_mass[fus] == pytest.approx(vehicle.fuselage.mass_kg + 2 * vehicle.wing.mass_kg, abs=1e-15)
    assert m.body_mass[fus] == pytest.approx(0.336, abs=1e-15)
    np.testing.assert_allclose(m.body_ipos[fus], np.zeros(3), rtol=0, atol=0)
    np.testing.assert_allclose(_body_full_inertia(m, fus), vehicle_inertia(vehicle), rtol=0, atol=1e-15)
    m0 = vehicle.rigid.wing_placeholder_mass_kg
    assert 0.0 < m0 < 1e-6 * vehicle.wing.mass_kg
    for name in ("wing_left", "wing_right"):
        assert m.body(name).mass[0] == pytest.approx(m0, rel=1e-12)
    assert m.body("tail").mass[0] == 0.0
    assert m.nu == 0
    assert sorted(m.joint(j).name for j in range(m.njnt)) == ["flap_left", "flap_right", "root"]


def test_rigid_composite_differs_from_the_file_only_by_the_placeholders(vehicle, rigid):
    """The rigid model's whole subtree (one body plus the two placeholder
    wings) is the vehicle file's tensor to within what the two placeholder
    masses m0 at the wings' distance can add: m0 (k^2 + (y_h + k)^2 + z_h^2)
    per wing with the radius of gyration k = 0.245 m (0.26 m0 kg m^2 in all);
    its mass is 0.336 kg + 2 m0."""
    m, d = rigid
    fus = m.body("fuselage").id
    I, _ = composite_inertia(m, d, fus)
    w = vehicle.wing
    m0 = vehicle.rigid.wing_placeholder_mass_kg
    bound = 2 * m0 * (w.radius_of_gyration_m ** 2 + (w.hinge_y_m + w.radius_of_gyration_m) ** 2 + w.hinge_z_m ** 2)
    assert bound == pytest.approx(0.26 * m0, rel=0.01)
    assert np.abs(I - vehicle_inertia(vehicle)).max() < bound
    assert m.body_subtreemass[fus] == pytest.approx(0.336 + 2 * m0, abs=1e-15)


def test_pitch_damping_doubles_rigid_iyy_only(vehicle):
    """Eq 5.17 (M_y = M_wings + M_tail - q_dot I_yy) moves -q_dot I_yy to the
    left: 2 I_yy q_dot = M_y. So with pitch_damping_eq517 the rigid body's
    inertia is the vehicle file's with I_yy = 2 x 0.0039 = 0.0078 kg m^2 and
    Ixx, Izz, Ixz unchanged (to 1e-15 kg m^2), mass unchanged."""
    m = build_model(vehicle, ModelOptions(inertia="rigid", pitch_damping_eq517=True))
    fus = m.body("fuselage").id
    expect = vehicle_inertia(vehicle).copy()
    expect[1, 1] = 2 * vehicle.vehicle.inertia_yy_kgm2
    assert expect[1, 1] == pytest.approx(0.0078, abs=1e-15)
    np.testing.assert_allclose(_body_full_inertia(m, fus), expect, rtol=0, atol=1e-15)
    assert m.body_mass[fus] == pytest.approx(0.336, abs=1e-15)
