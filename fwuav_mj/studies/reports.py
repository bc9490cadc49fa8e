"""CSV and PNG reports of the held-fixed wing forces (thesis Figs 3.11-3.18)."""
from __future__ import annotations

import csv
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from aero.held_fixed import HeldFixedResult



def write_forces_csv(res: HeldFixedResult, path: str | Path) -> None:
    """One row per time sample: flap state, forces by source, power and torque."""
    cols = {
        "t_s": res.t_s, "t_over_T": res.t_s * res.freq_hz,
        "phi_w_rad": res.phi_rad, "phi_w_dot_radps": res.phi_dot_radps,
        "fz_aero_N": res.fz_aero_N, "fz_added_mass_N": res.fz_am_N, "fz_inertia_N": res.fz_inertia_N,
        "fx_aero_N": res.fx_aero_N, "fx_added_mass_N": res.fx_am_N, "fx_inertia_N": res.fx_inertia_N,
        "lift_N": res.lift_N, "thrust_N": res.thrust_N,
        "torque_per_wing_Nm": res.torque_Nm, "power_W": res.power_W,
    }
    with Path(path).open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for row in zip(*cols.values()):
            w.writerow([f"{x:.10g}" for x in row])


def _plt() -> ModuleType:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _finish(ax: Axes, tT: np.ndarray, phi_deg: np.ndarray, fontsize: int = 9) -> None:
    """Grid, legend, and the flap angle on a second axis of its own unit."""
    ax.grid(alpha=0.3)
    twin = ax.twinx()
    twin.plot(tT, phi_deg, "k--", lw=0.8, label="phi_w")
    twin.set_ylabel("flap angle phi_w (deg)")
    lines = ax.get_lines() + twin.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], fontsize=fontsize, loc="best")


def forces_plots(res: HeldFixedResult, out_dir: str | Path) -> list[Path]:
    """PNG plots corresponding to thesis Figs 3.11-3.18. Returns the paths."""
    plt = _plt()
    out = Path(out_dir)
    one = slice(0, res.samples_per_cycle)  # first cycle for the per-cycle figures
    tT = res.t_s[one] * res.freq_hz
    phi_deg = np.degrees(res.phi_rad[one])
    paths = []

    def save(fig: Figure, name: str) -> None:
        p = out / name
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)

    # Fig 3.11 / 3.15: aerodynamic forces over one cycle (N), phi_w on its own axis (deg).
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(tT, res.fz_aero_N[one], label="Fz aero")
    ax.plot(tT, res.fx_aero_N[one], label="Fx aero")
    ax.set(xlabel="t/T", ylabel="force (N)",
           title=f"Aerodynamic forces, {res.freq_hz:g} Hz, V {res.speed_mps:g} m/s (Fig 3.11, 3.15)")
    _finish(ax, tT, phi_deg)
    save(fig, "fig3_11_aero_forces.png")

    # Fig 3.12 / 3.16: inertia forces and total forces.
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    axs[0].plot(tT, res.fz_inertia_N[one], label="Fz inertia")
    axs[0].plot(tT, res.fx_inertia_N[one], label="Fx inertia")
    axs[0].set(title="Inertia forces (eq 3.18)", xlabel="t/T", ylabel="force (N)")
    axs[1].plot(tT, res.fz_total_N[one], label="Fz aero+inertia+added mass")
    axs[1].plot(tT, res.fx_total_N[one], label="Fx aero+inertia+added mass")
    axs[1].set(title="Total wing forces (Fig 3.12, 3.16)", xlabel="t/T", ylabel="force (N)")
    for a in axs:
        _finish(a, tT, phi_deg, fontsize=8)
    save(fig, "fig3_12_inertia_total_forces.png")

    # Fig 3.13 / 3.17: power and torque, each on its own axis.
    fig, axs = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    axs[0].plot(tT, res.power_W[one], label="power, both wings")
    axs[0].set(ylabel="power (W)", title="Estimated flapping power and torque (Fig 3.13, 3.17)")
    axs[1].plot(tT, res.torque_Nm[one], label="torque per wing")
    axs[1].set(xlabel="t/T", ylabel="torque (N m)")
    for a in axs:
        _finish(a, tT, phi_deg)
    save(fig, "fig3_13_power_torque.png")

    # Fig 3.14: spanwise FV and FT at several flap angles (one cycle).
    fig, axs = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    picks = np.linspace(0, res.samples_per_cycle - 1, 6).astype(int)
    for i in picks:
        lab = f"phi_w {phi_deg[i]:+.1f} deg ({'down' if res.phi_dot_radps[i] < 0 else 'up'})"
        axs[0].plot(res.strip_y_m, res.fv_per_span_Npm[i], label=lab)
        axs[1].plot(res.strip_y_m, res.ft_per_span_Npm[i], label=lab)
    axs[0].set(title="FV, normal to the wing (Fig 3.14)", xlabel="wing station y (m)", ylabel="force per span (N/m)")
    axs[1].set(title="FT, along the chord", xlabel="wing station y (m)")
    for a in axs:
        a.grid(alpha=0.3)
    axs[0].legend(fontsize=7)
    save(fig, "fig3_14_spanwise_forces.png")

    # Fig 3.18: aerodynamic forces over the whole run.
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(res.t_s, res.fx_aero_N, label="Fx")
    ax.plot(res.t_s, np.zeros_like(res.t_s), label="Fy")
    ax.plot(res.t_s, res.fz_aero_N, label="Fz")
    ax.set(xlabel="time (s)", ylabel="force (N)", title="Aerodynamic forces on the wings (Fig 3.18)")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, "fig3_18_periodic_forces.png")
    return paths
