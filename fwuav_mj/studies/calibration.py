"""Calibration of the estimated parameters on the thesis' 3 Hz trim.

Only parameters whose source is an estimate (or an earlier calibration) and
that have bounds in the vehicle file are tuned, and only inside those bounds
(docs/parameters.md, docs/calibration.md). Two stages:

1. Steady balance: bounded least squares (scipy) on the cycle-mean wrench of
   the vehicle held at a target state (fwuav_mj.studies.held_loads): force along and
   normal to the flight path and pitching moment, each zero. A weak pull
   towards the starting estimates picks one solution of the underdetermined
   problem.
2. Free flight: the held state that balances is not the free-flight mean
   (the vehicle pitches about +-15 deg and heaves at the flap frequency, as in
   thesis Fig 5.12), so the parameters stage 1 left inside their bounds are
   tuned on the case's own 20 s flight and its window means.

The result is reproducible: it starts from each parameter's recorded
``estimate`` (or its value when it has none) and is deterministic.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from fwuav_mj.studies.held_loads import mean_loads
from fwuav_mj.vehicle.aero_model import chord_law

if TYPE_CHECKING:
    from fwuav_mj.vehicle import Vehicle

CASE = "trim-3hz"
FREE = (
    "twist.down_root_aoa_deg", "twist.down_tip_aoa_deg", "twist.up_root_aoa_deg", "twist.up_tip_aoa_deg",
    "twist.compliance", "wing.profile_drag_coeff", "fuselage.drag_area_m2", "wing.hinge_x_m",
    "tail.lift_slope_per_rad", "tail.wake_factor",
)
# Thesis tolerances (docs/calibration.md): V within 3 %, angles within 1 deg, |climb| < 0.15 m/s.
TOLERANCES = dict(mean_airspeed_mps=("rel", 0.03), mean_pitch_deg=("abs", 1.0), mean_aoa_deg=("abs", 1.0),
                  mean_tail_angle_deg=("abs", 1.0), mean_climb_rate_mps=("abs", 0.15))
REGULARISATION = 0.02


@dataclass
class CalibrationResult:
    values: dict
    summary: dict
    targets: dict
    errors: dict
    met: dict
    binding: list
    history: list = field(default_factory=list)

    @property
    def all_met(self) -> bool:
        return all(self.met.values())


def thesis_targets(vehicle: Vehicle) -> dict:
    c = vehicle.cases[CASE]
    gamma = c.thesis_pitch_deg - c.thesis_aoa_deg
    return dict(mean_airspeed_mps=c.thesis_airspeed_mps, mean_pitch_deg=c.thesis_pitch_deg,
                mean_aoa_deg=c.thesis_aoa_deg, mean_tail_angle_deg=c.thesis_tail_angle_deg,
                mean_climb_rate_mps=c.thesis_airspeed_mps * math.sin(math.radians(gamma)))


def start_values(vehicle: Vehicle, names: Iterable[str] = FREE) -> dict:
    out = {}
    for n in names:
        p = vehicle.params[n]
        out[n] = p.estimate if p.estimate is not None else p.value
    return out


def steady_balance(vehicle: Vehicle, start: dict, state: tuple[float, float, float], freq_hz: float,
                   samples: int = 48) -> tuple[dict, float]:
    """Stage 1: parameters that zero the held-state mean wrench at state (V, alpha, gamma)."""
    from scipy.optimize import least_squares

    names = list(start)
    lo = np.array([vehicle.params[n].bounds[0] for n in names])
    hi = np.array([vehicle.params[n].bounds[1] for n in names])
    x0 = np.clip(np.array([start[n] for n in names]), lo, hi)
    scale = hi - lo
    weight = vehicle.total_mass_kg * vehicle.environment.gravity_mps2
    chord = chord_law(vehicle).strips(vehicle.wing.strips_per_wing).mean_chord_m

    def residual(z: np.ndarray) -> np.ndarray:
        x = lo + z * scale
        v = vehicle.replace(**dict(zip(names, x)))
        ml = mean_loads(v, freq_hz, *state, samples=samples)
        r = [ml.along_path_N / weight, ml.normal_to_path_N / weight, ml.pitch_moment_Nm / (weight * chord)]
        return np.concatenate([r, REGULARISATION * (z - (x0 - lo) / scale)])

    sol = least_squares(residual, (x0 - lo) / scale, bounds=(0.0, 1.0), x_scale=1.0,
                        diff_step=1e-3, xtol=1e-10, ftol=1e-10, max_nfev=400)
    x = lo + sol.x * scale
    return dict(zip(names, x)), float(np.linalg.norm(sol.fun[:3]))


def free_flight(vehicle: Vehicle, duration_s: float | None = None) -> dict:
    from fwuav_mj.sim.config import FlightConfig
    from fwuav_mj.sim.simulation import Simulation
    cfg = FlightConfig.from_case(vehicle, CASE, duration_s=duration_s)
    return Simulation(vehicle, cfg).run(progress=False).summary.to_dict()


def errors_and_met(summary: dict, targets: dict) -> tuple[dict, dict]:
    errors, met = {}, {}
    for key, (kind, tol) in TOLERANCES.items():
        value = summary.get(key)
        if value is None:
            errors[key], met[key] = None, False
            continue
        if key == "mean_climb_rate_mps":
            errors[key] = value
            met[key] = abs(value) < tol
        elif kind == "rel":
            errors[key] = value / targets[key] - 1.0
            met[key] = abs(errors[key]) <= tol
        else:
            errors[key] = value - targets[key]
            met[key] = abs(errors[key]) <= tol
    return errors, met


def _score(errors: dict) -> float:
    """Sum of squared errors in units of their tolerances."""
    return float(sum((1e3 if errors[k] is None else errors[k] / TOLERANCES[k][1]) ** 2 for k in TOLERANCES))


class _Met(Exception):
    pass


def calibrate(vehicle: Vehicle, max_flights: int = 160, log: Callable[[str], object] = print,
              threads: int = 1) -> CalibrationResult:
    """Both stages of the module docstring; returns the chosen values and checks.

    Stage 1 balances the vehicle held at the thesis trim state. Stage 2 tunes
    the parameters stage 1 left inside their bounds (those at a bound are
    where the physics pushes them: more thrust than the bounds allow) with a
    bounded Nelder-Mead search on the free flight's window means, stopping
    once every tolerance is met with half of it to spare. threads: the
    initial simplex's flights at once (the search itself is sequential).
    """
    from scipy.optimize import minimize

    from fwuav_mj.studies.parallel import ahead_of_time

    targets = thesis_targets(vehicle)
    freq = vehicle.cases[CASE].freq_hz
    state = (targets["mean_airspeed_mps"], targets["mean_aoa_deg"],
             targets["mean_pitch_deg"] - targets["mean_aoa_deg"])
    values, res = steady_balance(vehicle, start_values(vehicle), state, freq)
    log(f"stage 1: held at V {state[0]:.2f} m/s, alpha {state[1]:.2f} deg, gamma {state[2]:.2f} deg: "
        f"balance residual {res:.1e}")
    at_bound = [n for n, x in values.items() if _at_bound(vehicle, n, x)]
    tuned = [n for n in values if n not in at_bound]
    lo = np.array([vehicle.params[n].bounds[0] for n in tuned])
    hi = np.array([vehicle.params[n].bounds[1] for n in tuned])
    history = []
    best = {}

    def values_at(z: np.ndarray) -> dict:
        return dict(values, **dict(zip(tuned, lo + np.clip(z, 0.0, 1.0) * (hi - lo))))

    log(f"stage 2: free flight of {CASE}, tuning {', '.join(tuned)}")
    z0 = (np.array([values[n] for n in tuned]) - lo) / (hi - lo)
    simplex = _simplex(z0)
    summary_at = ahead_of_time(lambda z: free_flight(vehicle.replace(**values_at(z))), simplex, threads)

    def flight(z: np.ndarray) -> float:
        vals = values_at(z)
        summary = summary_at(z)
        errors, met = errors_and_met(summary, targets)
        score = _score(errors)
        history.append(dict(flight=len(history), values=vals, score=score,
                            summary={k: summary.get(k) for k in TOLERANCES}))
        if not best or score < best["score"]:
            best.update(score=score, values=vals, summary=summary, errors=errors, met=met)
            log(f"flight {len(history):3d}: V {summary['mean_airspeed_mps']:.3f} m/s, pitch "
                f"{summary['mean_pitch_deg']:.2f}, AoA {summary['mean_aoa_deg']:.2f}, tail "
                f"{summary['mean_tail_angle_deg']:.2f} deg, climb {summary['mean_climb_rate_mps']:.3f} m/s"
                f"  [{sum(met.values())}/{len(met)} met, score {score:.3f}]")
        if all(abs(errors[k]) <= 0.5 * TOLERANCES[k][1] for k in TOLERANCES if errors[k] is not None) \
                and all(met.values()):
            raise _Met
        return score

    try:
        minimize(flight, z0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(tuned),
                 options=dict(maxfev=max_flights, xatol=1e-4, fatol=1e-4, initial_simplex=simplex))
    except _Met:
        pass
    binding = at_bound + [n for n in tuned if _at_bound(vehicle, n, best["values"][n])]
    return CalibrationResult(best["values"], best["summary"], targets, best["errors"], best["met"],
                             binding, history)


def _at_bound(vehicle: Vehicle, name: str, x: float) -> bool:
    lo, hi = vehicle.params[name].bounds
    return min(x - lo, hi - x) <= 1e-6 * (hi - lo)


def _simplex(z0: np.ndarray, step: float = 0.05) -> np.ndarray:
    """Initial Nelder-Mead simplex: z0 and a step along each axis, inside [0, 1]."""
    pts = [z0]
    for i in range(z0.size):
        p = z0.copy()
        p[i] = p[i] + step if p[i] + step <= 1.0 else p[i] - step
        pts.append(p)
    return np.array(pts)
