"""Names resolved to ids once, when the model is built.

:class:`VehicleIndex` holds every body id, qpos/qvel address and actuator id
that the callback, the runner, the logger, the trim, the held-fixed loads,
the inertia study and the benchmark need, so that none of them looks a name
up again or reads another module's private attributes. A part the model does
not have (no tail; the rigid model's welded tail and missing servos) is -1
or None.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

FLAP_ACTUATORS = ("flap_left", "flap_left_rate", "flap_right", "flap_right_rate")
AERO_STATES_ACTUATOR = "aero_states"   # zero-gain, dyntype user: its activations are the aero states
TAIL_ACTUATOR = "tail_pitch"
RUDDER_ACTUATOR = "rudder"
ACTUATOR_ORDER = (*FLAP_ACTUATORS, TAIL_ACTUATOR, RUDDER_ACTUATOR)   # the recorder's actuator_force columns
CHILD_BODIES = (("wing_left", "fuselage"), ("wing_right", "fuselage"), ("tail", "fuselage"), ("rudder", "tail"))


def dof_chain(model: mujoco.MjModel, body_id: int) -> np.ndarray:
    """The dofs that move ``body_id``, from its own up to the root (nv,), -1 padded."""
    chain = np.full(model.nv, -1, dtype=np.int64)
    if body_id < 0:
        return chain
    b = body_id
    while b > 0 and model.body_dofnum[b] == 0:
        b = model.body_parentid[b]
    j = model.body_dofadr[b] + model.body_dofnum[b] - 1 if b > 0 else -1
    i = 0
    while j >= 0:
        chain[i] = j
        i += 1
        j = model.dof_parentid[j]
    return chain


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    return mujoco.mj_name2id(model, kind, name)


@dataclass(frozen=True)
class ChildFrame:
    """A body under the fuselage for the logs' /tf: its name, its parent's,
    its pose in the parent's frame (pos (3,), quat wxyz (4,)), and its hinge
    (axis (3,) in its own frame and qpos address), or None for both when
    welded."""
    name: str
    parent: str
    pos: tuple
    quat: tuple
    axis: tuple | None
    qpos_adr: int | None


@dataclass(frozen=True)
class VehicleIndex:
    """Ids and addresses of the Cleo model (see module docstring).

    Bodies: fuselage, root (its tree's root), wing_left, wing_right, tail,
    fin (the rudder body that carries the fin; -1 without a fin).
    Free joint ``root``: qpos free_qpos + (0:3 position, 3:7 quat wxyz),
    qvel free_qvel + (0:3 linear velocity, world; 3:6 angular, body).
    flap_qpos, flap_qvel: (2,) left, right. actuators: name -> id of those
    the model has. aero_states: the actuator holding the unsteady model's
    states (fwuav_mj.sim.model.add_aero_states), None without.
    """
    fuselage: int
    root: int
    wing_left: int
    wing_right: int
    tail: int
    fin: int
    free_qpos: int
    free_qvel: int
    flap_qpos: np.ndarray
    flap_qvel: np.ndarray
    tail_qpos: int | None
    tail_qvel: int | None
    rudder_qpos: int | None
    actuators: dict
    child_frames: tuple
    aero_states: int | None = None

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> VehicleIndex:
        body = lambda n: _id(model, mujoco.mjtObj.mjOBJ_BODY, n)
        joint = lambda n: _id(model, mujoco.mjtObj.mjOBJ_JOINT, n)
        fus, tail = body("fuselage"), body("tail")
        flaps = [joint("flap_left"), joint("flap_right")]
        tail_joint, rudder_joint = joint("tail_pitch"), joint("rudder")
        actuators = {n: a for n in ACTUATOR_ORDER
                     if (a := _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n)) >= 0}
        free = joint("root")
        states = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, AERO_STATES_ACTUATOR)
        return cls(
            fuselage=fus, root=int(model.body_rootid[fus]), wing_left=body("wing_left"),
            wing_right=body("wing_right"), tail=tail, fin=body("rudder"),
            free_qpos=int(model.jnt_qposadr[free]), free_qvel=int(model.jnt_dofadr[free]),
            flap_qpos=np.array([model.jnt_qposadr[j] for j in flaps]),
            flap_qvel=np.array([model.jnt_dofadr[j] for j in flaps]),
            tail_qpos=int(model.jnt_qposadr[tail_joint]) if tail_joint >= 0 else None,
            tail_qvel=int(model.jnt_dofadr[tail_joint]) if tail_joint >= 0 else None,
            rudder_qpos=int(model.jnt_qposadr[rudder_joint]) if rudder_joint >= 0 else None,
            actuators=actuators, child_frames=_child_frames(model), aero_states=states if states >= 0 else None)

    @property
    def has_tail(self) -> bool:
        return self.tail >= 0

    @property
    def has_servos(self) -> bool:
        """The flap servos exist (not in the rigid model, whose wings are posed)."""
        return "flap_left" in self.actuators

    def actuator_ids(self) -> np.ndarray:
        """Actuator ids in ACTUATOR_ORDER, -1 where the model has none (int64)."""
        return np.array([self.actuators.get(n, -1) for n in ACTUATOR_ORDER], dtype=np.int64)

    def position(self) -> slice:
        """qpos slice of the fuselage position, world, m."""
        return slice(self.free_qpos, self.free_qpos + 3)

    def quat(self) -> slice:
        """qpos slice of the fuselage attitude, wxyz."""
        return slice(self.free_qpos + 3, self.free_qpos + 7)

    def velocity(self) -> slice:
        """qvel slice of the fuselage origin's linear velocity, world axes, m/s."""
        return slice(self.free_qvel, self.free_qvel + 3)

    def angular_velocity(self) -> slice:
        """qvel slice of the fuselage angular velocity, body axes, rad/s."""
        return slice(self.free_qvel + 3, self.free_qvel + 6)

    def free_dofs(self) -> slice:
        """qvel slice of all six free-joint dofs."""
        return slice(self.free_qvel, self.free_qvel + 6)


def _child_frames(model: mujoco.MjModel) -> tuple:
    frames = []
    for name, parent in CHILD_BODIES:
        b = _id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if b < 0:
            continue
        j = model.body_jntadr[b]
        frames.append(ChildFrame(name, parent, tuple(model.body_pos[b]), tuple(model.body_quat[b]),
                                 tuple(model.jnt_axis[j]) if j >= 0 else None,
                                 int(model.jnt_qposadr[j]) if j >= 0 else None))
    return tuple(frames)
