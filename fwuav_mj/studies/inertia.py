"""What the rigid-body assumption costs (``fwuav inertia``).

1. Over one flap cycle of the multibody model (kinematics only, body held),
   the whole-vehicle inertia tensor about its instantaneous centre of mass
   (thesis Fig 1.3) and the vertical CG shift (Fig 5.3) against phi_w, with
   a straight-line fit like eq 5.7.
2. The same case flown in both modes, multibody and rigid, side by side.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from fwuav_mj.outputs import save_figure
from fwuav_mj.sim.frames import rotation_from_quat
from fwuav_mj.sim.index import VehicleIndex
from fwuav_mj.sim.model import ModelOptions, build_model
from fwuav_mj.vehicle.aero_model import flap_kinematics

if TYPE_CHECKING:
    from pathlib import Path

    from fwuav_mj.vehicle import Vehicle


def composite_inertia(model: mujoco.MjModel, data: mujoco.MjData, root_body: int) -> tuple[np.ndarray, np.ndarray]:
    """Inertia (3, 3) of the subtree of root_body about its centre of mass,
    world axes, and that centre (3,), from MuJoCo's body masses and inertias
    (after mj_kinematics and mj_comPos)."""
    com = data.subtree_com[root_body].copy()
    total = np.zeros((3, 3))
    for b in range(model.nbody):
        if model.body_rootid[b] != model.body_rootid[root_body] or b == 0:
            continue
        m = model.body_mass[b]
        R = data.ximat[b].reshape(3, 3)
        r = data.xipos[b] - com
        total += R @ np.diag(model.body_inertia[b]) @ R.T + m * (r @ r * np.eye(3) - np.outer(r, r))
    return total, com


def inertia_over_cycle(vehicle: Vehicle, freq_hz: float, samples: int = 121) -> dict:
    """Multibody vehicle, fuselage fixed at the origin: body-axes inertia about
    the instantaneous CG and the CG's height against phi_w over one cycle."""
    model = build_model(vehicle, ModelOptions())
    data = mujoco.MjData(model)
    kin = flap_kinematics(vehicle, freq_hz)
    ix = VehicleIndex.from_model(model)
    fus = ix.fuselage
    t = np.arange(samples) / (samples * freq_hz)
    phi = kin.angle_rad(t)
    inertia = np.empty((samples, 3, 3))
    cg = np.empty((samples, 3))
    for i, p in enumerate(phi):
        mujoco.mj_resetData(model, data)
        data.qpos[ix.flap_qpos] = p
        if ix.tail_qpos is not None:
            data.qpos[ix.tail_qpos] = math.radians(vehicle.tail.setting_deg)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        I_w, com = composite_inertia(model, data, fus)
        R = rotation_from_quat(data.xquat[fus])
        inertia[i] = R.T @ I_w @ R
        cg[i] = R.T @ (com - data.xpos[fus])
    diag = np.stack([inertia[:, k, k] for k in range(3)], axis=1)
    variation = {ax: float((diag[:, k].max() - diag[:, k].min()) / diag[:, k].mean() * 100.0)
                 for k, ax in enumerate(("xx", "yy", "zz"))}
    slope, offset = np.polyfit(np.degrees(phi), cg[:, 2] * 100.0, 1)
    return dict(t_s=t, phi_rad=phi, inertia_b=inertia, cg_b_m=cg, inertia_variation_percent=variation,
                cg_shift_fit=dict(slope_cm_per_deg=float(slope), offset_cm=float(offset)))


def fly_both(vehicle: Vehicle, case: str, duration_s: float | None = None) -> dict:
    """The case flown multibody and rigid: {mode: FlightResult}."""
    from fwuav_mj.sim.config import FlightConfig
    from fwuav_mj.sim.simulation import Simulation
    out = {}
    for mode in ("multibody", "rigid"):
        cfg = FlightConfig.from_case(vehicle, case, duration_s=duration_s, inertia=mode)
        out[mode] = Simulation(vehicle, cfg).run(progress=False)
    return out


def plots(cycle: dict, flights: dict, vehicle: Vehicle, out_dir: str | Path) -> list:
    import matplotlib
    matplotlib.use("Agg")
    from pathlib import Path

    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    phi_deg = np.degrees(cycle["phi_rad"])
    order = np.argsort(phi_deg)
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, ax_name in enumerate(("Ixx", "Iyy", "Izz")):
        ax.plot(phi_deg[order], cycle["inertia_b"][order, k, k], ".-", ms=3, label=ax_name)
    ax.set(xlabel="phi_w (deg)", ylabel="kg m^2", title="Whole-vehicle inertia about its CG vs flap angle (Fig 1.3)")
    ax.grid(alpha=0.3)
    ax.legend()
    paths.append(save_figure(fig, out / "fig1_3_inertia_vs_phi.png"))

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(phi_deg[order], cycle["cg_b_m"][order, 2] * 100, ".", ms=3, label="multibody model")
    fit = cycle["cg_shift_fit"]
    line = np.array([phi_deg.min(), phi_deg.max()])
    ax.plot(line, fit["slope_cm_per_deg"] * line + fit["offset_cm"], "-",
            label=f"fit {fit['slope_cm_per_deg']:.4f} phi + {fit['offset_cm']:.3f}")
    r = vehicle.rigid
    ax.plot(line, r.cg_shift_slope_cm_per_deg * line + r.cg_shift_offset_cm, "--",
            label=f"thesis eq 5.7: {r.cg_shift_slope_cm_per_deg} phi + {r.cg_shift_offset_cm}")
    ax.set(xlabel="phi_w (deg)", ylabel="vertical CG shift (cm)", title="CG height vs flap angle (Fig 5.3)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    paths.append(save_figure(fig, out / "fig5_3_cg_shift.png"))

    fig, axs = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    for mode, res in flights.items():
        style = "-" if mode == "multibody" else "--"
        axs[0].plot(res.t_s, res.airspeed_mps, style, lw=0.8, label=mode)
        axs[1].plot(res.t_s, np.degrees(res.pitch_rad), style, lw=0.8, label=mode)
        axs[2].plot(res.t_s, -res.omega_b_radps[:, 1], style, lw=0.8, label=mode)
        axs[3].plot(res.t_s, res.altitude_m, style, lw=0.8, label=mode)
    for a, lab in zip(axs, ("V (m/s)", "pitch (deg)", "q (rad/s, nose up +)", "altitude (m)")):
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
    axs[0].legend()
    axs[0].set_title("Multibody against rigid body (thesis) inertia")
    axs[-1].set_xlabel("time (s)")
    paths.append(save_figure(fig, out / "modes_overlay.png"))
    return paths
