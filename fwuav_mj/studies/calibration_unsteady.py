"""Calibrate the unsteady model on Cleo 1.1's real flight (thesis section 5.3).

Cleo 1.1 flew level at about 7 m/s flapping at 4.7 Hz (the tail setting is
the pilot's, so it is free). The tuned parameters and their physical bounds
(docs/calibration.md):

- the prescribed sectional AoA of the twist table, each stroke's root and
  tip, -12 ... +12 deg: below stall of a thin membrane section;
- the twist compliance kappa, 0 ... 1 (thesis section 3.4.1 is 1);
- the wing's quarter-chord line from the CG, hinge_x: the CG lies 0-40 % of
  the root chord (0-0.082 m) behind the root leading edge of a flying
  ornithopter, so x_LE = hinge_x + c_root/4 is in [0, 0.082] m, within the
  thesis model's own bound [-0.08, 0.02] m;
- the tail setting, -30 ... +10 deg (the pilot's);
- the section's profile drag c_d0, 0.015-0.05, and c_l,max, 0.8-1.5 (thin
  and cambered plates at Re 6e4-1.2e5), and the fuselage's drag area,
  0.001-0.01 m^2 (the thesis model's bound).

The search starts from the vehicle file's own calibrated values of the
unsteady model ([unsteady_calibrated]) where it has them, else from each
parameter's estimate (the value before any calibration: the thesis' section
3.4.1 twist, kappa 1).

Targets: mean airspeed within 5 % of 7.0 m/s and |mean climb rate| < 0.15 m/s
over the last 47 cycles (10 s) of the case flown 40 s (CALIBRATION_FLIGHT:
whole periods of its phugoid, which the case's 5-cycle window at 20 s is not). A Nelder-Mead search in
logistic coordinates keeps every value strictly inside its bounds; a value
within 1 % of the range from a bound is reported as binding. Its cost is
zero once both errors are within half their tolerances (target_cost), so
that the parameters move from where they start no further than the flight
needs; a written calibration meets the targets at its start, so a second
run returns it unchanged.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from fwuav_mj.vehicle import Vehicle
from fwuav_mj.vehicle.aero_model import chord_law

CASE = "freeflight-4.7hz"
# The flight the targets are read on: the case flown 40 s, its means over the last
# 47 flap cycles (10 s). The 4.7 Hz flight carries a lightly damped phugoid of about
# 3 s (climb rate +-0.4 m/s at 20 s, more than the climb tolerance); the case's own
# 5-cycle window at 20 s covers a third of one period, so its means depend on the
# phugoid's phase. Ten seconds cover three periods and end before the spiral
# divergence has grown from round-off (a bank of a quarter degree at 40 s).
CALIBRATION_FLIGHT = dict(duration_s=40.0, window_cycles=47)
TARGET_SPEED_MPS, SPEED_TOLERANCE = 7.0, 0.05
CLIMB_TOLERANCE_MPS = 0.15
TWIST_AOA_DEG = (-12.0, 12.0)
TAIL_SETTING_DEG = (-30.0, 10.0)
CG_BEHIND_LE_M = (0.0, 0.082)
TWIST_KEYS = ("twist.down_root_aoa_deg", "twist.down_tip_aoa_deg", "twist.up_root_aoa_deg", "twist.up_tip_aoa_deg")
TAIL_KEY = "tail.setting_deg"


def parameter_bounds(vehicle: Vehicle) -> dict[str, tuple[float, float]]:
    """The tuned parameters and their physical bounds (module docstring)."""
    root_chord = float(chord_law(vehicle).chord_of_y(np.array([0.0]))[0])
    lo_h = max(CG_BEHIND_LE_M[0] - root_chord / 4, vehicle.params["wing.hinge_x_m"].bounds[0])
    hi_h = min(CG_BEHIND_LE_M[1] - root_chord / 4, vehicle.params["wing.hinge_x_m"].bounds[1])
    out = {k: TWIST_AOA_DEG for k in TWIST_KEYS}
    out.update({"twist.compliance": (0.0, 1.0), "wing.hinge_x_m": (lo_h, hi_h), TAIL_KEY: TAIL_SETTING_DEG})
    for key in ("unsteady.profile_drag_coeff", "unsteady.cl_max", "fuselage.drag_area_m2"):
        out[key] = vehicle.params[key].bounds
    return out


@dataclass
class UnsteadyCalibration:
    """values: the tuned {"section.key": value}; bounds; the flight's summary;
    met: both targets; binding: parameters within 1 % of a bound."""
    values: dict
    bounds: dict
    summary: dict
    met: bool
    binding: list = field(default_factory=list)
    flights: int = 0


def _fly(vehicle: Vehicle, values: dict) -> dict:
    """The 4.7 Hz flight with these values; a polar the section model cannot
    make (aero.polar) is a failed flight, not an error of the search."""
    from aero.errors import ParameterError
    from fwuav_mj.flight import fly
    shared = {k: v for k, v in values.items() if k != TAIL_KEY}
    try:
        v = vehicle.for_model("unsteady").replace(**shared)
        return fly(case=CASE, vehicle=v, tail_pitch_deg=values[TAIL_KEY], **CALIBRATION_FLIGHT).summary.to_dict()
    except ParameterError as exc:
        return dict(status="invalid", message=str(exc))


def _meets(s: dict) -> bool:
    return (s.get("status") == "ok" and abs(s["mean_airspeed_mps"] / TARGET_SPEED_MPS - 1) < SPEED_TOLERANCE
            and abs(s["mean_climb_rate_mps"]) < CLIMB_TOLERANCE_MPS)


# The flight is good enough once both errors are inside this fraction of their tolerances:
# the search moves the parameters no further than that (not to the targets' centre,
# which pushed the fuselage's drag area onto its lower bound for a few cm/s of speed).
SATISFIED_FRACTION = 0.5


def target_cost(summary: dict) -> float:
    """Zero once the mean airspeed and climb rate are within SATISFIED_FRACTION
    of their tolerances, else the squared excess in units of the tolerances."""
    errors = ((summary["mean_airspeed_mps"] - TARGET_SPEED_MPS) / (SPEED_TOLERANCE * TARGET_SPEED_MPS),
              summary["mean_climb_rate_mps"] / CLIMB_TOLERANCE_MPS)
    return float(sum(max(abs(e) - SATISFIED_FRACTION, 0.0) ** 2 for e in errors))


# scipy.optimize's Nelder-Mead default simplex steps (nonzdelt, zdelt in _minimize_neldermead)
SIMPLEX_RELATIVE_STEP, SIMPLEX_ZERO_STEP = 0.05, 0.00025


def _default_simplex(z0: np.ndarray) -> np.ndarray:
    """scipy's default Nelder-Mead simplex: z0 and each coordinate 5 % larger
    (0.00025 where it is 0)."""
    sim = np.repeat(z0[None, :], z0.size + 1, axis=0)
    for k in range(z0.size):
        sim[k + 1, k] = (1 + SIMPLEX_RELATIVE_STEP) * z0[k] if z0[k] != 0 else SIMPLEX_ZERO_STEP
    return sim


def _start_value(vehicle: Vehicle, key: str) -> float:
    """Where the search starts for a parameter: the file's own calibrated
    value of the unsteady model, else its estimate, else its value."""
    own = vehicle.model_params.get("unsteady", {})
    if key in own:
        return own[key].value
    p = vehicle.params[key]
    return p.value if p.estimate is None else p.estimate


def calibrate_unsteady(vehicle: Vehicle, max_flights: int = 80, log: Callable[[str], object] = print,
                       threads: int = 1) -> UnsteadyCalibration:
    """Tune the parameters of parameter_bounds on the 4.7 Hz flight; threads:
    the initial simplex's flights at once (the search itself is sequential)."""
    from scipy.optimize import minimize

    from fwuav_mj.studies.parallel import ahead_of_time
    bounds = parameter_bounds(vehicle)
    names = list(bounds)
    lo = np.array([bounds[k][0] for k in names])
    hi = np.array([bounds[k][1] for k in names])
    start = np.array([_start_value(vehicle.as_loaded or vehicle, k) for k in names], dtype=float)
    start = np.clip(start, lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo))
    to_x = lambda z: lo + (hi - lo) / (1.0 + np.exp(-z))
    best = dict(cost=np.inf)

    values_at = lambda z: dict(zip(names, map(float, to_x(z))))
    z0 = -np.log((hi - lo) / (start - lo) - 1.0)
    simplex = _default_simplex(z0)
    summary_at = ahead_of_time(lambda z: _fly(vehicle, values_at(z)), simplex, threads)

    def cost(z: np.ndarray) -> float:
        values = values_at(z)
        s = summary_at(z)
        c = 1e3 if s.get("status") != "ok" else target_cost(s)
        if c < best["cost"]:
            best.update(cost=c, values=values, summary=s)
        log(f"flight: V {s.get('mean_airspeed_mps', float('nan')):.3f} m/s, climb "
            f"{s.get('mean_climb_rate_mps', float('nan')):+.3f} m/s, cost {c:.3f}")
        return c

    res = minimize(cost, z0, method="Nelder-Mead",
                   options=dict(maxfev=max_flights, xatol=1e-3, fatol=1e-3, initial_simplex=simplex))
    values, summary = best["values"], best["summary"]
    binding = [k for k in names if min(values[k] - bounds[k][0], bounds[k][1] - values[k]) < 0.01 * (bounds[k][1] - bounds[k][0])]
    return UnsteadyCalibration(values, bounds, summary, _meets(summary), binding, int(res.nfev))
