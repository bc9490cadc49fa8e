"""Both aerodynamic models against stored UVLM solutions (``fwuav validate``).

The references (``models/<vehicle>/uvlm_reference.json``) are Ptera
Software's unsteady ring-vortex lattice solutions of the vehicle's wing as a
flat, untwisted plate flapping with the vehicle's flap law, body held at
(f, V, alpha); ``scripts/uvlm_reference.py`` regenerates them and the file
records its mesh, time step and convergence study. Ours evaluate the same
wing held fixed (aero.held_fixed) with the inviscid settings: no twist,
c_d0 = 0, and for the unsteady model no stall, no camber, full suction and
the thin-plate slope 2 pi (docs/validation.md).

Per point: the cycle-mean lift and thrust (both wings, N) and the RMS
difference of their time histories over the last cycle, relative to the
UVLM history's RMS. Tolerances (the unsteady model must meet them): mean
lift 5 %, mean thrust 10 %, time histories 15 %.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fwuav_mj.errors import InputError
from fwuav_mj.vehicle import Vehicle

REFERENCE_FILE = "uvlm_reference.json"
TOLERANCES = dict(mean_lift=0.05, mean_thrust=0.10, lift_history=0.15, thrust_history=0.15)
# held-fixed cycles per model (also fwuav forces' default): the unsteady states
# start at rest and need a few cycles to become periodic
CYCLES = {"thesis": 1, "unsteady": 4}
SAMPLES_PER_CYCLE = 160


def reference_path(vehicle: Vehicle) -> Path:
    """The UVLM reference file of the vehicle's model folder."""
    return Path(vehicle.path).parent / REFERENCE_FILE


def load_reference(vehicle: Vehicle) -> dict:
    """The stored UVLM reference of the vehicle (InputError if there is none)."""
    path = reference_path(vehicle)
    if not path.is_file():
        raise InputError(f"validate: no UVLM reference {str(path)!r} (scripts/uvlm_reference.py writes it)")
    return json.loads(path.read_text(encoding="utf-8"))


def inviscid_flat_wing(vehicle: Vehicle, aero_model: str) -> Vehicle:
    """The vehicle's wing as the UVLM sees it: flat and untwisted, inviscid."""
    v = vehicle.for_model(aero_model)
    flat = {k: v.twist.design_aoa_deg for k in ("twist.down_root_aoa_deg", "twist.down_tip_aoa_deg",
                                                 "twist.up_root_aoa_deg", "twist.up_tip_aoa_deg")}
    flat["twist.compliance"] = 0.0
    v = v.replace(**flat)
    # settings, not calibrated values: past the calibration bounds on purpose
    wing = dataclasses.replace(v.wing, profile_drag_coeff=0.0)
    u = dataclasses.replace(v.unsteady, lift_slope_per_rad=2.0 * math.pi, zero_lift_aoa_deg=0.0,
                            profile_drag_coeff=0.0, suction_efficiency=1.0, stall=False)
    return dataclasses.replace(v, wing=wing, unsteady=u)


def _history_on(t_ref_s: np.ndarray, freq_hz: float, t_s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Our last cycle's samples at the reference's flap phases (periodic interpolation)."""
    period = 1.0 / freq_hz
    n = SAMPLES_PER_CYCLE
    phase, v = (t_s[-n:] % period) / period, values[-n:]
    order = np.argsort(phase)
    phase, v = phase[order], v[order]
    return np.interp((t_ref_s % period) / period, np.concatenate([phase, phase[:1] + 1.0]),
                     np.concatenate([v, v[:1]]), period=1.0)


@dataclass
class PointComparison:
    """One operating point: ours against the UVLM (errors as fractions)."""
    freq_hz: float
    speed_mps: float
    aoa_deg: float
    reduced_frequency: float
    uvlm_mean_lift_N: float
    uvlm_mean_thrust_N: float
    mean_lift_N: float
    mean_thrust_N: float
    errors: dict

    @property
    def passed(self) -> bool:
        return all(abs(self.errors[k]) <= tol for k, tol in TOLERANCES.items())


def compare_point(vehicle: Vehicle, aero_model: str, point: dict, strips_per_wing: int | None = None) -> PointComparison:
    """Our held-fixed cycle against one stored UVLM point."""
    from aero.held_fixed import held_fixed_forces
    from fwuav_mj.vehicle.aero_model import wing_pair
    f, V, a = point["freq_hz"], point["speed_mps"], point["aoa_deg"]
    wing = wing_pair(inviscid_flat_wing(vehicle, aero_model), f, strips_per_wing)
    res = held_fixed_forces(wing, V, math.radians(a), CYCLES[aero_model], SAMPLES_PER_CYCLE)
    # the air's force only (circulatory and added mass): the UVLM has no wing inertia
    fz, fx = res.fz_aero_N + res.fz_am_N, res.fx_aero_N + res.fx_am_N
    ca, sa = math.cos(math.radians(a)), math.sin(math.radians(a))
    lift, thrust = fz * ca + fx * sa, fx * ca - fz * sa
    n = SAMPLES_PER_CYCLE
    last = dict(mean_lift_N=float(lift[-n:].mean()), mean_thrust_N=float(thrust[-n:].mean()))
    t_ref = np.asarray(point["time_s"])
    errors = {}
    for name, ours, ref in (("lift", lift, point["lift_N"]), ("thrust", thrust, point["thrust_N"])):
        ref = np.asarray(ref)
        on_ref = _history_on(t_ref, f, res.t_s, ours)
        errors[f"{name}_history"] = float(np.sqrt(np.mean((on_ref - ref) ** 2)) / np.sqrt(np.mean(ref ** 2)))
    errors["mean_lift"] = last["mean_lift_N"] / point["mean_lift_N"] - 1.0
    errors["mean_thrust"] = last["mean_thrust_N"] / point["mean_thrust_N"] - 1.0
    return PointComparison(f, V, a, point["reduced_frequency"], point["mean_lift_N"], point["mean_thrust_N"],
                           last["mean_lift_N"], last["mean_thrust_N"], errors)


def validate(vehicle: Vehicle, aero_models: tuple[str, ...] = ("thesis", "unsteady")) -> dict[str, list[PointComparison]]:
    """Every stored point of the vehicle's reference, for each model."""
    ref = load_reference(vehicle)
    return {m: [compare_point(vehicle, m, p) for p in ref["points"]] for m in aero_models}
