"""Turn recorder rows into log messages (in the log writer's process).

The log sink reads raw recorder rows (fwuav_mj.sim.recorder) from the run's
shared memory (fwuav_mj.logs.buffers); the functions here derive the reported
quantities and encode the messages
(fwuav_mj.logs.schema layouts, Foxglove /tf). They take a small picklable
:class:`LogContext` instead of the Simulation so that they run in the writer
process, off the simulation's core.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fwuav_mj.logs.schema import MessageLayout, logged_name
from fwuav_mj.sim import layout as L
from fwuav_mj.sim.autopilot import TERMS as CONTROL_TERMS
from fwuav_mj.sim.derived import (
    MassModel,
    attitude_and_air_data,
    column,
    flap_drive_torque,
    flap_power,
    flap_rates,
    mass_model,
    moments_about_com,
    net_force_w,
    wrenches,
)
from fwuav_mj.sim.frames import axis_angle_quats, quat_mul_batch, world_to_body_batch
from fwuav_mj.sim.recorder import SLICES

if TYPE_CHECKING:
    from fwuav_mj.sim.simulation import Simulation


@dataclass(frozen=True)
class LogContext:
    """What encoding needs of a run's model and vehicle (picklable).

    child_frames: fwuav_mj.sim.index.ChildFrame of each body under the
    fuselage, for /tf. mass: the derived physics' MassModel.
    """
    nq: int
    n_stations: int
    free_qpos: int
    flap_qpos: tuple
    tail_qpos: int | None
    mass: MassModel
    has_tail: bool
    has_controller: bool
    child_frames: tuple

    @classmethod
    def from_sim(cls, sim: Simulation) -> LogContext:
        ix = sim.index
        return cls(nq=sim.model.nq, n_stations=sim.wing.n_stations, free_qpos=ix.free_qpos,
                   flap_qpos=tuple(int(q) for q in ix.flap_qpos), tail_qpos=ix.tail_qpos, mass=mass_model(sim),
                   has_tail=sim.has_tail, has_controller=sim.controller is not None,
                   child_frames=ix.child_frames)


def _ns(t_s: float | np.ndarray) -> np.ndarray:
    return np.round(np.asarray(t_s) * 1e9).astype(np.int64)


def qpos_from_rows(raw: np.ndarray, ctx: LogContext) -> np.ndarray:
    """The model's qpos (n, nq) at recorder rows (n, WIDTH): free joint, hinges."""
    qpos = np.zeros((raw.shape[0], ctx.nq))
    free = ctx.free_qpos
    qpos[:, free:free + 3] = raw[:, SLICES["fus_pos_w_m"]]
    qpos[:, free + 3:free + 7] = raw[:, SLICES["quat_wxyz"]]
    qpos[:, list(ctx.flap_qpos)] = raw[:, SLICES["flap_angle_rad"]]
    if ctx.tail_qpos is not None:
        qpos[:, ctx.tail_qpos] = raw[:, SLICES["tail_joint_rad"]][:, 0]
    return qpos


def tf_frames(raw: np.ndarray, ctx: LogContext) -> list:
    """/tf frames: [(parent, child, positions (n, 3), quaternions (n, 4) w-first)]."""
    n = raw.shape[0]
    qpos = qpos_from_rows(raw, ctx)
    frames = [("world", "fuselage", np.ascontiguousarray(raw[:, SLICES["fus_pos_w_m"]]),
               np.ascontiguousarray(raw[:, SLICES["quat_wxyz"]]))]
    for cf in ctx.child_frames:
        if cf.axis is None:   # welded (the rigid model's tail)
            rot = np.broadcast_to(np.asarray(cf.quat), (n, 4))
        else:
            rot = quat_mul_batch(np.asarray(cf.quat), axis_angle_quats(np.asarray(cf.axis), qpos[:, cf.qpos_adr]))
        frames.append((cf.parent, cf.name, np.broadcast_to(np.asarray(cf.pos), (n, 3)), np.ascontiguousarray(rot)))
    return frames


def encode_batch(ctx: LogContext, layouts: dict[str, MessageLayout], num_raw: np.ndarray, tf_raw: np.ndarray,
                 strip_t_s: np.ndarray, strips: np.ndarray) -> list[tuple[str, np.ndarray, np.ndarray | list[bytes]]]:
    """Messages of one batch: [(topic, t_ns (n,), payload)] where payload is an
    (n, size) uint8 array of serialized messages, or for /tf a list of bytes.

    num_raw, tf_raw: recorder rows at the number and /tf rates; strip_t_s
    (n_strip,) the strip samples' times and strips (n_strip, N_STRIP_LOG, 2N) their
    lift per span, alpha_e, Gamma, twist.
    """
    from fwuav_mj.logs.foxglove import frame_transforms

    out = []
    if len(num_raw):
        cols = numbers_from_rows(num_raw, ctx)
        t_ns = _ns(num_raw[:, 0])
        for topic, name in (("/state", "State"), ("/wings", "Wings"), ("/tail", "Tail"), ("/control", "Control"),
                            ("/wind", "Wind")):
            if (name == "Tail" and not ctx.has_tail) or (name == "Control" and not ctx.has_controller):
                continue
            out.append((topic, t_ns, layouts[name].encode(cols[name])))
    if len(tf_raw):
        t_ns = _ns(tf_raw[:, 0])
        out.append(("/tf", t_ns, frame_transforms(t_ns, tf_frames(tf_raw, ctx))))
    if len(strip_t_s):
        cols = dict(t_s=strip_t_s, lift_per_span_Npm=strips[:, L.SL_LIFT], alpha_e_rad=strips[:, L.SL_AE],
                    gamma_m2ps=strips[:, L.SL_GAMMA], twist_rad=strips[:, L.SL_TWIST],
                    section_cl=strips[:, L.SL_CL], lag_angle_rad=strips[:, L.SL_LAG],
                    attached_fraction=strips[:, L.SL_ATTACHED])
        out.append(("/wings/strips", _ns(strip_t_s), layouts["WingStrips"].encode(cols)))
    return out


def layouts_for(ctx: LogContext, names: Iterable[str]) -> dict[str, MessageLayout]:
    return {name: MessageLayout.build(name, nq=ctx.nq, strips=ctx.n_stations) for name in names}


def numbers_from_rows(raw: np.ndarray, ctx: LogContext) -> dict:
    """Columns of the State, Wings, Tail, Control and Wind messages for recorder
    rows (n, WIDTH); the physics comes from fwuav_mj.sim.derived."""
    col = lambda name: column(raw, name)
    dv = attitude_and_air_data(raw)
    R = dv["R_b_to_w"]
    to_b = lambda v_w: world_to_body_batch(R, v_w)
    com = col("com_w_m")
    f = wrenches(raw)[:, :, 0:3]
    moment_about_com = moments_about_com(raw)
    deg = np.degrees
    sc = col("aero_scalars")
    state = dict(
        t_s=raw[:, 0], position_w_m=com, quat_wxyz=col("quat_wxyz"),
        euler_deg=deg(np.stack([dv["roll_rad"], dv["pitch_rad"], dv["yaw_rad"]], axis=1)),
        vel_w_mps=col("com_vel_w_mps"), vel_b_mps=dv["vel_b_mps"], omega_b_radps=col("omega_b_radps"),
        airspeed_mps=dv["airspeed_mps"], aoa_deg=deg(dv["aoa_rad"]), sideslip_deg=deg(dv["sideslip_rad"]),
        flight_path_deg=deg(dv["flight_path_rad"]), altitude_m=com[:, 2], climb_rate_mps=col("com_vel_w_mps")[:, 2],
        force_b_N=to_b(net_force_w(raw, ctx.mass)), moment_b_Nm=to_b(moment_about_com.sum(axis=1)),
        fuselage_position_w_m=col("fus_pos_w_m"), qpos=qpos_from_rows(raw, ctx))
    torque = flap_drive_torque(raw, ctx.mass)
    power = flap_power(raw, ctx.mass)
    wings = dict(
        t_s=raw[:, 0], phi_rad=sc[:, L.C_PHI], phi_dot_radps=sc[:, L.C_PHI_DOT],
        phi_ddot_radps2=sc[:, L.C_PHI_DDOT], downstroke_weight=sc[:, L.C_W_DOWN],
        flap_angle_rad=col("flap_angle_rad"), flap_rate_radps=flap_rates(raw, ctx.mass),
        force_left_b_N=to_b(f[:, L.W_WING_L]), moment_left_b_Nm=to_b(moment_about_com[:, L.W_WING_L]),
        force_right_b_N=to_b(f[:, L.W_WING_R]), moment_right_b_Nm=to_b(moment_about_com[:, L.W_WING_R]),
        actuator_torque_Nm=torque, actuator_power_W=power, power_W=power.sum(axis=1))
    ctl = col("control")
    tail = dict(
        t_s=raw[:, 0], angle_deg=deg(sc[:, L.C_TAIL_ANGLE]), joint_angle_deg=deg(col("tail_joint_rad")),
        lift_N=sc[:, L.C_TAIL_LIFT], moment_Nm=-to_b(moment_about_com[:, L.W_TAIL])[:, 1],
        speed_mps=sc[:, L.C_TAIL_SPEED], force_b_N=to_b(f[:, L.W_TAIL]),
        command_deg=deg(ctl[:, CONTROL_TERMS.index("tail_cmd_rad")]) if ctx.has_controller
        else deg(col("tail_joint_rad")),
        actuator_torque_Nm=col("actuator_force")[:, 4])
    control = dict(t_s=raw[:, 0], **{logged_name(n): deg(ctl[:, i]) if n.endswith("_rad") else ctl[:, i]
                                     for i, n in enumerate(CONTROL_TERMS)})
    wind = dict(t_s=raw[:, 0], wind_w_mps=sc[:, L.C_WIND:L.C_WIND + 3],
                wind_b_mps=to_b(sc[:, L.C_WIND:L.C_WIND + 3]))
    return dict(State=state, Wings=wings, Tail=tail, Control=control, Wind=wind)
