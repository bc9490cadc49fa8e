"""Trim sweeps over flap frequency (and tail setting, initial speed).

Each point is an independent trim solve (fwuav_mj.studies.trim), run in a separate
process: MuJoCo's passive callback is process-global, so parallel points need
processes. Backends: serial, a local process pool, or a Dask distributed
cluster (optional extra fwuav-mj[cluster]). Every point is deterministic, so
the table does not depend on the backend.
"""
from __future__ import annotations

import csv
import itertools
import math
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

COLUMNS = ("freq_hz", "tail_pitch_deg", "speed_guess_mps", "converged", "residual", "mean_airspeed_mps",
           "mean_pitch_deg", "mean_aoa_deg", "mean_flight_path_deg", "mean_climb_rate_mps", "mean_tail_angle_deg",
           "mean_power_W", "stable", "max_multiplier_modulus", "phugoid_period_s", "phugoid_time_constant_s")


def sweep_points(freqs: Iterable[float], tail_pitches: Iterable[float | None] = (None,),
                 speeds: Iterable[float | None] = (None,)) -> list[dict]:
    return [dict(freq_hz=float(f), tail_pitch_deg=t, speed_guess_mps=s)
            for f, t, s in itertools.product(freqs, tail_pitches, speeds)]


def trim_point(point: dict, vehicle_path: str | None = None, inertia: str = "multibody",
               aero_model: str = "thesis", threads: int = 1) -> dict:
    """One sweep point (runs in a worker process, its Jacobian on ``threads`` threads): a row of COLUMNS."""
    import numpy as np

    from fwuav_mj.studies.trim import find_trim
    from fwuav_mj.vehicle import load_vehicle

    vehicle = load_vehicle(vehicle_path).for_model(aero_model)
    x0 = None
    if point.get("speed_guess_mps") is not None:
        c = vehicle.cases["trim-3hz"]
        x0 = np.array([point["speed_guess_mps"], math.radians(c.aoa_deg), 0.0, math.radians(c.aoa_deg)])
    row = dict(point)
    try:
        res = find_trim(vehicle, point["freq_hz"], point.get("tail_pitch_deg"), inertia, x0=x0, threads=threads)
    except Exception as exc:   # a point that fails is a row saying so, not a lost sweep
        row.update(converged=False, residual=None, error=f"{type(exc).__name__}: {exc}")
        return row
    d = res.to_dict()
    phugoid = [m for m in res.modes if m["label"] == "phugoid"]
    row.update({k: d.get(k) for k in COLUMNS if k in d})
    row.update(converged=res.converged, residual=res.residual, stable=res.stable,
               max_multiplier_modulus=float(max(abs(m) for m in res.multipliers)),
               phugoid_period_s=phugoid[0]["period_s"] if phugoid else None,
               phugoid_time_constant_s=phugoid[0]["time_constant_s"] if phugoid else None)
    return row


def run_sweep(points: Sequence[dict], vehicle_path: str | None = None, inertia: str = "multibody", workers: int = 1,
              aero_model: str = "thesis", scheduler: str | None = None, local_dask: bool = False,
              progress: Callable[[int, int], object] | None = None, threads: int = 1) -> list[dict]:
    """Trim every point; rows in the order of ``points``.

    workers 1: serial in this process. workers > 1: a local process pool.
    scheduler (address) or local_dask: a Dask distributed cluster (a task
    per point). threads: each trim's Jacobian on that many threads of its
    process (or Dask worker).
    """
    jobs = [(p, vehicle_path, inertia, aero_model, threads) for p in points]
    if scheduler or local_dask:
        from fwuav_mj.studies.parallel import dask_map
        return dask_map(trim_point, jobs, scheduler, workers, progress)
    from fwuav_mj.studies.parallel import parallel_map
    return parallel_map(trim_point, jobs, workers, progress)


def write_csv(rows: Iterable[dict], path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(COLUMNS) + ["error"], extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else (repr(r[k]) if isinstance(r[k], float) else r[k]))
                        for k in list(COLUMNS) + ["error"]})
    return path


def trim_map(rows: Sequence[dict], path: str | Path) -> Path:
    """Trim map: V, pitch, climb rate, power and stability against frequency."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r.get("converged")]
    keys = sorted({(r.get("tail_pitch_deg"), r.get("speed_guess_mps")) for r in ok}, key=str)
    fig, axs = plt.subplots(5, 1, figsize=(7, 11), sharex=True)
    for key in keys:
        rs = sorted([r for r in ok if (r.get("tail_pitch_deg"), r.get("speed_guess_mps")) == key],
                    key=lambda r: r["freq_hz"])
        f = [r["freq_hz"] for r in rs]
        label = f"tail {key[0]}" if key[0] is not None else "tail (vehicle file)"
        for ax, k in zip(axs[:4], ("mean_airspeed_mps", "mean_pitch_deg", "mean_climb_rate_mps", "mean_power_W")):
            ax.plot(f, [r[k] for r in rs], "o-", label=label)
        axs[4].plot(f, [r["max_multiplier_modulus"] for r in rs], "o-", label=label)
    for ax, lab in zip(axs, ("V (m/s)", "pitch (deg)", "climb rate (m/s)", "power (W)", "max |Floquet mu|")):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axs[4].axhline(1.0, color="k", lw=0.8, ls="--")
    axs[0].set_title("Periodic trim against flap frequency")
    axs[0].legend(fontsize=8)
    axs[-1].set_xlabel("flap frequency (Hz)")
    from fwuav_mj.outputs import save_figure
    return save_figure(fig, path)
