"""Ensembles: a case flown with the vehicle's estimated parameters drawn inside their bounds.

Every prediction of the README rests on estimates (the tail's area, the
fin, the inertias, the section data ...), each with physical bounds in the
vehicle file. An ensemble flies the case n times, each with the varied
parameters drawn uniformly inside their bounds, conditioned on a vehicle
that can exist (rejection sampling: a draw whose inertias leave the
fuselage an unphysical share, or whose wing radius of gyration is below its
CG radius, is drawn again; the acceptance rate is reported), from a numpy
Generator seeded with ``seed`` (the same seed, the same draws and flights),
and reports for each output the 5/50/95 percentiles, the nominal flight's
value beside them, and which parameters the spread depends on most (the
Spearman rank correlation of each parameter with each output). A member
whose flight fails to build is a row with its error, left out of the
statistics.

``vary_estimates``: every parameter whose source is ``estimate:`` and that
has bounds, of the sections the flown aerodynamic model uses (the unsteady
section only for ``--aero unsteady``; calibrated parameters are fitted, not
varied).
"""
from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fwuav_mj.errors import InputError
from fwuav_mj.outputs import save_figure
from fwuav_mj.vehicle import Vehicle

OUTPUTS = ("mean_airspeed_mps", "mean_pitch_deg", "mean_aoa_deg", "mean_tail_angle_deg", "mean_climb_rate_mps")
PERCENTILES = (5.0, 50.0, 95.0)
MODEL_SECTIONS = {"thesis": ("unsteady",), "unsteady": ()}   # sections a model does not use


def estimate_names(vehicle: Vehicle, aero_model: str = "thesis") -> list[str]:
    """The varied parameters of --vary-estimates (module docstring)."""
    skip = MODEL_SECTIONS[aero_model]
    return [n for n, p in vehicle.params.items()
            if p.source.startswith("estimate:") and p.bounds is not None and isinstance(p.value, float)
            and n.partition(".")[0] not in skip and not n.startswith("cases.")]


def check_names(vehicle: Vehicle, names: Sequence[str]) -> list[str]:
    """The names, each a bounded float parameter of the vehicle file (InputError otherwise)."""
    for n in names:
        p = vehicle.params.get(n)
        if p is None:
            raise InputError(f"vary: {n!r} is not a parameter of the vehicle file (section.key)")
        if p.bounds is None or not isinstance(p.value, float):
            raise InputError(f"vary: {n} has no bounds in the vehicle file, so it cannot be drawn")
    if not names:
        raise InputError("vary: no parameter to vary (give --vary PARAM ... or --vary-estimates)")
    return list(names)


MAX_DRAWS_PER_MEMBER = 200


def physical(vehicle: Vehicle, overrides: dict) -> bool:
    """Whether the vehicle with these values is one that can exist: the file's
    checks, and every part's inertia physical (the fuselage's share of the
    whole-vehicle inertia included; fwuav_mj.vehicle.mass)."""
    from fwuav_mj.vehicle.aero_model import chord_law
    from fwuav_mj.vehicle.mass import vehicle_parts
    try:
        v = vehicle.replace(**overrides)
        vehicle_parts(v, chord_law(v).strips(v.wing.strips_per_wing).mean_chord_m, with_rudder=True)
    except (InputError, ValueError):
        return False
    return True


def draw(vehicle: Vehicle, names: Sequence[str], n: int, seed: int) -> tuple[np.ndarray, int]:
    """(n, len(names)) values, each row uniform inside the parameters' bounds
    and conditioned on a physical vehicle (rejection sampling), and the
    number of draws it took."""
    rng = np.random.default_rng(seed)
    lo = np.array([vehicle.params[k].bounds[0] for k in names])
    hi = np.array([vehicle.params[k].bounds[1] for k in names])
    rows, tries = [], 0
    while len(rows) < n:
        if tries >= MAX_DRAWS_PER_MEMBER * n:
            raise InputError(f"vary: only {len(rows)} of {tries} draws inside the bounds give a physical vehicle "
                             f"(need {n}); vary fewer coupled parameters")
        x = lo + (hi - lo) * rng.random(len(names))
        tries += 1
        if physical(vehicle, dict(zip(names, map(float, x)))):
            rows.append(x)
    return np.array(rows).reshape(n, len(names)), tries


def ensemble_flight(vehicle_path: str | None, case: str, aero_model: str, overrides: dict,
                    duration_s: float | None) -> dict:
    """One member (runs in a worker process): its OUTPUTS, status and message, or its error."""
    import fwuav_mj
    from fwuav_mj.vehicle import load_vehicle
    try:
        vehicle = load_vehicle(vehicle_path).for_model(aero_model).replace(**overrides)
        s = fwuav_mj.fly(case=case, vehicle=vehicle, aero_model=aero_model, duration_s=duration_s).summary
    except Exception as exc:   # a member that cannot fly is a row saying why, not a lost ensemble
        return dict(error=f"{type(exc).__name__}: {exc}")
    row = s.to_dict()
    return dict(status=row["status"], message=row.get("message", ""), **{k: row.get(k) for k in OUTPUTS})


@dataclass
class EnsembleResult:
    """The members (parameter values and outputs) and their statistics."""
    case: str
    aero_model: str
    seed: int
    names: list
    values: np.ndarray                 # (n, len(names))
    draws: int                         # draws it took to find n physical vehicles
    rows: list                         # per member: OUTPUTS, status, message or error
    nominal: dict                      # the unperturbed flight's OUTPUTS
    percentiles: dict = field(default_factory=dict)     # output -> [p5, p50, p95]
    rank_correlation: dict = field(default_factory=dict)   # output -> {name: rho}

    @property
    def flown(self) -> np.ndarray:
        """Members that flew (bool (n,)): no error and a finite value of every output."""
        return np.array([("error" not in r) and all(r.get(k) is not None and math.isfinite(r[k]) for k in OUTPUTS)
                         for r in self.rows])

    def summarise(self) -> None:
        from scipy.stats import spearmanr
        ok = self.flown
        for k in OUTPUTS:
            y = np.array([r[k] for r, good in zip(self.rows, ok) if good])
            self.percentiles[k] = [float(v) for v in np.percentile(y, PERCENTILES)] if y.size else None
            rho = {}
            if y.size > 2 and np.ptp(y) > 0.0:
                for j, name in enumerate(self.names):
                    x = self.values[ok, j]
                    rho[name] = float(spearmanr(x, y).statistic) if np.ptp(x) > 0.0 else 0.0
            self.rank_correlation[k] = dict(sorted(rho.items(), key=lambda kv: -abs(kv[1])))

    def to_dict(self) -> dict:
        return dict(case=self.case, aero_model=self.aero_model, seed=self.seed, members=len(self.rows),
                    flown=int(self.flown.sum()), varied=list(self.names),
                    distribution="uniform within bounds, conditioned on a physical vehicle",
                    acceptance=len(self.rows) / self.draws if self.draws else None,
                    nominal=self.nominal, percentiles=dict(zip(OUTPUTS, (self.percentiles[k] for k in OUTPUTS))),
                    percentile_levels=list(PERCENTILES), rank_correlation=self.rank_correlation,
                    statuses={s: sum(r.get("status") == s for r in self.rows)
                              for s in sorted({r.get("status", "error") for r in self.rows})})


def run_ensemble(vehicle: Vehicle, case: str, n: int, names: Sequence[str], seed: int = 0, workers: int = 1,
                 aero_model: str = "thesis", duration_s: float | None = None,
                 progress: Callable[[int, int], object] | None = None, threads: int = 1,
                 scheduler: str | None = None, local_dask: bool = False) -> EnsembleResult:
    """Fly the nominal case and n members (module docstring) on ``workers``
    processes of ``threads`` threads, or on a Dask cluster (``scheduler``
    address, or ``local_dask``: one of ``workers`` processes), a task per
    chunk of members flown on ``threads`` threads of its worker
    (fwuav_mj.studies.parallel). The members fly the vehicle file at
    vehicle.path with their drawn values (each flight loads it), so
    ``vehicle`` must be that file as loaded."""
    from fwuav_mj.studies.parallel import dask_map, parallel_map
    names = check_names(vehicle, names)
    values, draws = draw(vehicle.for_model(aero_model), names, n, seed)
    path = str(vehicle.path)
    jobs = [(path, case, aero_model, {}, duration_s)]
    jobs += [(path, case, aero_model, dict(zip(names, map(float, v))), duration_s) for v in values]
    if scheduler or local_dask:
        rows = dask_map(ensemble_flight, jobs, scheduler, workers, progress, threads=threads)
    else:
        rows = parallel_map(ensemble_flight, jobs, workers, progress, threads=threads)
    result = EnsembleResult(case, aero_model, seed, list(names), values, draws, rows[1:], rows[0])
    result.summarise()
    return result


def write_csv(result: EnsembleResult, path: str | Path) -> Path:
    """One row per member: the drawn values, the outputs, status and error."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = [*result.names, *OUTPUTS, "status", "error"]
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns)
        w.writeheader()
        for v, r in zip(result.values, result.rows):
            w.writerow({**dict(zip(result.names, map(repr, map(float, v)))),
                        **{k: "" if r.get(k) is None else repr(r[k]) for k in OUTPUTS},
                        "status": r.get("status", ""), "error": r.get("error", "")})
    return path


def plot(result: EnsembleResult, path: str | Path, top: int = 6) -> Path:
    """Each output's histogram with its 5/50/95 percentiles and the nominal
    value, and beside it the parameters with the largest |rank correlation|."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ok = result.flown
    fig, axs = plt.subplots(len(OUTPUTS), 2, figsize=(11, 2.4 * len(OUTPUTS)))
    for (ax, bar), k in zip(axs, OUTPUTS):
        y = np.array([r[k] for r, good in zip(result.rows, ok) if good])
        if y.size:
            ax.hist(y, bins=min(30, max(5, y.size // 5)), color="0.7")
            for p, ls in zip(result.percentiles[k], (":", "-", ":")):
                ax.axvline(p, color="C0", ls=ls)
        if result.nominal.get(k) is not None:
            ax.axvline(result.nominal[k], color="C3", label="nominal")
        ax.set_xlabel(k)
        rho = list(result.rank_correlation[k].items())[:top]
        bar.barh([r[0] for r in rho][::-1], [r[1] for r in rho][::-1], color="C1")
        bar.set_xlim(-1, 1)
        bar.set_xlabel(f"rank correlation with {k}")
        bar.tick_params(axis="y", labelsize=7)
    axs[0][0].legend(fontsize=8)
    fig.suptitle(f"{result.case}: {int(ok.sum())} of {len(result.rows)} members, {len(result.names)} parameters "
                 f"uniform within bounds on physical vehicles (seed {result.seed}); 5/50/95 % blue, nominal red")
    return save_figure(fig, path, dpi=90)
