"""Build the Cleo 1.1 MuJoCo model from its MJCF and its vehicle file (MjSpec).

``models/cleo11/cleo11.xml`` holds the structure; every number comes from the
vehicle file and reaches the model here, through MjSpec, at load time. Model
variants (no tail, rigid body) are built here too, never by editing XML text.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from aero.geometry import ChordLaw
from aero.unsteady import N_STATES
from fwuav_mj.sim.index import AERO_STATES_ACTUATOR
from fwuav_mj.vehicle import Vehicle, model_dir
from fwuav_mj.vehicle.aero_model import chord_law
from fwuav_mj.vehicle.mass import Part, rot_y, vehicle_inertia, vehicle_parts

if TYPE_CHECKING:
    from fwuav_mj.sim.config import FlightConfig

MODEL_DIR = model_dir("cleo11")
VEHICLE_XML = MODEL_DIR / "cleo11.xml"
SCENE_XML = MODEL_DIR / "scene.xml"

FUSELAGE_RADIUS_M = 0.025  # drawn fuselage radius (visual only)
TAIL_BOOM_RADIUS_M = 0.004  # drawn tail boom radius (visual only)


def wing_planform_vertices(chord_law: ChordLaw, side: int, thickness_m: float, sections: int = 25) -> np.ndarray:
    """Planform of one wing as a thin slab, wing frame (origin at the hinge):
    leading edge c/4 ahead of the quarter-chord point, trailing edge 3c/4
    behind it (the point on the hinge line for the thesis wing, at the
    table's leading edge for a planform table). Returns (4 * (sections + 1), 3)
    vertices, m."""
    s = chord_law.section_edges(sections)
    y = chord_law.y_of_section(s)
    c = chord_law.chord_of_section(s)
    x_qc = chord_law.quarter_chord_x_of_y(y)
    verts = []
    for yi, ci, xq in zip(y, c, x_qc):
        for x in (xq + 0.25 * ci, xq - 0.75 * ci):
            for z in (-0.5 * thickness_m, 0.5 * thickness_m):
                verts.append((x, side * yi, z))
    return np.asarray(verts)


def tail_planform_vertices(area_m2: float, aspect_ratio: float, thickness_m: float) -> np.ndarray:
    """Delta tail as a thin slab, tail frame: apex at the hinge, trailing edge aft."""
    span = np.sqrt(aspect_ratio * area_m2)
    root = 2.0 * area_m2 / span
    pts = [(0.0, 0.0), (-root, 0.5 * span), (-root, -0.5 * span)]
    return np.asarray([(x, y, z) for x, y in pts for z in (-0.5 * thickness_m, 0.5 * thickness_m)])


def fin_planform_vertices(area_m2: float, aspect_ratio: float, thickness_m: float) -> np.ndarray:
    """Triangular fin as a thin slab, tail frame: its root along the tail
    chord from the hinge aft, its tip above the root's trailing end."""
    height = np.sqrt(aspect_ratio * area_m2)
    root = 2.0 * area_m2 / height
    pts = [(0.0, 0.0), (-root, 0.0), (-root, height)]
    return np.asarray([(x, y, z) for x, z in pts for y in (-0.5 * thickness_m, 0.5 * thickness_m)])


def _set_inertial(body: mujoco.MjsBody, mass_kg: float, com_m: Sequence[float] | np.ndarray,
                  inertia_kgm2: np.ndarray) -> None:
    body.explicitinertial = True
    body.mass = mass_kg
    body.ipos = np.asarray(com_m, dtype=float)
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    I = np.asarray(inertia_kgm2)
    body.fullinertia = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]


@dataclass(frozen=True)
class ModelOptions:
    """What varies between models built from one vehicle file.

    timestep_s: MuJoCo timestep. with_tail: keep the tail body and servo.
    """
    timestep_s: float = 1e-3
    with_tail: bool = True
    scene: bool = False  # include the floor, light and sky of scene.xml
    # "rigid": the thesis model, one body of constant inertia; the wings move
    # only kinematically (placeholder masses, no servos), the tail is welded.
    inertia: str = "multibody"
    # eq 5.17's -q_dot I_yy moment is I_yy doubled (rigid model only).
    pitch_damping_eq517: bool = False
    # the unsteady aerodynamic model's states (0: none, the thesis model)
    aero_states: int = 0
    with_fin: bool = True      # draw the fin on the tail (its aerodynamics: fwuav_mj.sim.lateral_kernel)

    @classmethod
    def for_flight(cls, config: FlightConfig, aero_states: int = 0) -> ModelOptions:
        """The options of a flight's model: its config, the scene (floor,
        light, sky; no contacts) so that the logged MJCF renders as it is."""
        return cls(timestep_s=config.dt_s, with_tail=config.with_tail, scene=True, inertia=config.inertia.value,
                   pitch_damping_eq517=config.pitch_damping_eq517, aero_states=aero_states, with_fin=config.with_fin)




def add_aero_states(spec: mujoco.MjSpec, count: int) -> None:
    """One zero-gain actuator whose ``count`` activations hold the unsteady
    model's lag and stall states: MuJoCo integrates them with the model's
    integrator and mj_getState carries them; their rates come from the
    act_dyn callback (fwuav_mj.sim.callback). It acts on the left flap hinge
    with zero gain and bias, so it adds no force."""
    a = spec.add_actuator(name=AERO_STATES_ACTUATOR, target="flap_left", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    a.dyntype = mujoco.mjtDyn.mjDYN_USER
    a.actdim = count
    a.gainprm[0] = 0.0
    a.biasprm[:3] = 0.0
    a.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    a.actlimited = mujoco.mjtLimited.mjLIMITED_FALSE


def build_spec(vehicle: Vehicle, options: ModelOptions = ModelOptions()) -> mujoco.MjSpec:
    """MjSpec of the vehicle with every number set from ``vehicle``."""
    spec = mujoco.MjSpec.from_file(str(SCENE_XML if options.scene else VEHICLE_XML))
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.timestep = options.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = [0.0, 0.0, -vehicle.environment.gravity_mps2]

    law = chord_law(vehicle)
    strips = law.strips(vehicle.wing.strips_per_wing)
    rigid = options.inertia == "rigid"
    hinged_rudder = options.with_tail and options.with_fin and not rigid
    parts = vehicle_parts(vehicle, strips.mean_chord_m, with_tail=options.with_tail, with_rudder=hinged_rudder)
    w = vehicle.wing

    fus = spec.body("fuselage")
    if rigid:
        inertia = vehicle_inertia(vehicle).copy()
        if options.pitch_damping_eq517:
            inertia[1, 1] *= 2.0
        _set_inertial(fus, vehicle.total_mass_kg, np.zeros(3), inertia)
    else:
        _set_inertial(fus, parts["fuselage"].mass_kg, parts["fuselage"].com_m, parts["fuselage"].inertia_kgm2)
    half_length_m = 0.5 * vehicle.fuselage.length_m - FUSELAGE_RADIUS_M   # capsule segment
    g = spec.geom("fuselage_body")
    g.fromto = [-half_length_m, 0.0, 0.0, half_length_m, 0.0, 0.0]
    g.size = [FUSELAGE_RADIUS_M, 0.0, 0.0]

    for name, side in (("wing_left", +1), ("wing_right", -1)):
        body = spec.body(name)
        body.pos = [w.hinge_x_m, side * w.hinge_y_m, w.hinge_z_m]
        part = parts[name]
        if rigid:
            m0 = vehicle.rigid.wing_placeholder_mass_kg
            _set_inertial(body, m0, part.com_m - np.asarray(body.pos), part.inertia_kgm2 * m0 / part.mass_kg)
        else:
            _set_inertial(body, part.mass_kg, part.com_m - np.asarray(body.pos), part.inertia_kgm2)
        spec.add_mesh(name=name, uservert=wing_planform_vertices(law, side, w.thickness_m).ravel().tolist())

    a = vehicle.actuators
    for side in ("left", "right"):
        if rigid:  # wings posed from phi_w(t) directly: no servos
            spec.delete(spec.actuator(f"flap_{side}"))
            spec.delete(spec.actuator(f"flap_{side}_rate"))
            continue
        spec.actuator(f"flap_{side}").set_to_position(kp=a.flap_kp_nm_per_rad, kv=0.0)
        spec.actuator(f"flap_{side}_rate").set_to_velocity(kv=a.flap_kv_nms_per_rad)

    tail = spec.body("tail")
    if options.with_tail:
        t = vehicle.tail
        tail.pos = [-t.arm_m, 0.0, 0.0]
        boom = spec.geom("tail_boom")   # drawn only: from the body's tail to the tail hinge
        boom.fromto = [-half_length_m, 0.0, 0.0, -t.arm_m, 0.0, 0.0]
        boom.size = [TAIL_BOOM_RADIUS_M, 0.0, 0.0]
        part = parts["tail"]
        # parts["tail"] is in body axes at the setting angle; the body holds it
        # in its own (tail) frame.
        R = rot_y(-np.radians(t.setting_deg))
        spec.add_mesh(name="tail", uservert=tail_planform_vertices(t.area_m2, t.aspect_ratio, t.thickness_m).ravel().tolist())
        _build_rudder(spec, vehicle, options.with_fin, hinged_rudder, parts.get("rudder"), R)
        if rigid:  # welded at its setting, its mass in the one rigid body
            spec.delete(spec.actuator("tail_pitch"))
            spec.delete(spec.joint("tail_pitch"))
            half_angle = -0.5 * np.radians(t.setting_deg)  # rotation about -y by the setting
            tail.quat = [np.cos(half_angle), 0.0, np.sin(half_angle), 0.0]
            tail.explicitinertial = False   # massless: part of the fuselage body
        else:
            _set_inertial(tail, part.mass_kg, np.zeros(3), R.T @ part.inertia_kgm2 @ R)
            spec.actuator("tail_pitch").set_to_position(kp=a.tail_kp_nm_per_rad, kv=a.tail_kv_nms_per_rad)
            spec.joint("tail_pitch").ref = 0.0
    else:
        spec.delete(spec.actuator("tail_pitch"))
        spec.delete(spec.actuator("rudder"))
        spec.delete(spec.geom("tail_boom"))
        spec.delete(tail)
    if options.aero_states:
        add_aero_states(spec, options.aero_states)
        # the lifting line's warm start (2N angle corrections) as MuJoCo state: d.userdata
        spec.nuserdata = options.aero_states // N_STATES
    return spec


def _build_rudder(spec: mujoco.MjSpec, vehicle: Vehicle, with_fin: bool, hinged: bool, part: Part | None,
                  R_tail: np.ndarray) -> None:
    """The fin (its aerodynamics: fwuav_mj.sim.lateral_kernel) on the rudder
    body: hinged with its servo (multibody), welded to the tail and massless
    (rigid), or gone (no fin)."""
    rudder = spec.body("rudder")
    if not with_fin:
        spec.delete(spec.actuator("rudder"))
        spec.delete(rudder)
        return
    f, t = vehicle.fin, vehicle.tail
    spec.add_mesh(name="fin", uservert=fin_planform_vertices(f.area_m2, f.aspect_ratio, t.thickness_m).ravel().tolist())
    if not hinged:
        spec.delete(spec.actuator("rudder"))
        spec.delete(spec.joint("rudder"))
        rudder.explicitinertial = False
        return
    # the part is in body axes at the tail's setting, its centre of mass on the hinge
    _set_inertial(rudder, part.mass_kg, np.zeros(3), R_tail.T @ part.inertia_kgm2 @ R_tail)
    a = vehicle.actuators
    spec.actuator("rudder").set_to_position(kp=a.rudder_kp_nm_per_rad, kv=a.rudder_kv_nms_per_rad)


def build_model(vehicle: Vehicle, options: ModelOptions = ModelOptions()) -> mujoco.MjModel:
    """Compiled MjModel of the vehicle (see build_spec)."""
    return build_spec(vehicle, options).compile()
