"""The vehicle file's schema: every parameter with its unit and physical range.

A vehicle file (TOML, e.g. ``models/cleo11/cleo11.toml``) holds every number of
the model as ``key = { value, unit, source[, bounds, estimate] }``
(docs/parameters.md). The dataclasses below define the schema once: each
field names its unit and the range of what is physical (the limits of a
real vehicle, not the parameters themselves). :mod:`fwuav_mj.vehicle.file`
loads a file into a :class:`Vehicle`; no parameter value is written in code.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from aero.errors import ParameterError, check_range
from aero.lag import LAG_KINDS
from aero.lifting_line import LIFTING_LINES
from fwuav_mj.errors import InputError
from fwuav_mj.vehicle import limits

if TYPE_CHECKING:
    from aero.polar import MembranePolar

INF = math.inf


def _p(unit: str, low: float = -INF, high: float = INF, kind: type = float,
       length: int | tuple[int, int] | None = None, low_open: bool = False,
       choices: tuple[str, ...] | None = None) -> Any:
    """Schema entry for one parameter: unit, physical range, type; a list's
    length, exact or (fewest, most); a string's allowed values."""
    return field(metadata=dict(unit=unit, low=low, high=high, kind=kind,
                               length=length, low_open=low_open, choices=choices))


@dataclass(frozen=True)
class Environment:
    air_density_kgpm3: float = _p("kg/m^3", 0.0, 2.0, low_open=True)
    gravity_mps2: float = _p("m/s^2", 0.0, 20.0)


@dataclass(frozen=True)
class Kinematics:
    # eq 3.1 with 1 ... MAX_FLAP_HARMONICS harmonics: a0 ... an and b1 ... bn
    fourier_a_rad: tuple = _p("rad", -1.5, 1.5, length=(2, limits.MAX_FLAP_HARMONICS + 1))
    fourier_b_rad: tuple = _p("rad", -1.5, 1.5, length=(1, limits.MAX_FLAP_HARMONICS))


@dataclass(frozen=True)
class Wing:
    span_fit_A_m: float = _p("m", 0.0, 5.0, low_open=True)
    span_fit_B: float = _p("rad", 0.0, 1.0, low_open=True)
    span_fit_C: float = _p("rad", -1.0, 1.0)
    fit_strip_count: int = _p("1", 1, 10000, kind=int)
    chord_poly_m: tuple = _p("m", -INF, INF, length=6)
    planform_csv: str = _p("", kind=str)    # "" : the fits above; else a (y_m, chord_m) table
    strips_per_wing: int = _p("1", 4, 2000, kind=int)
    mass_kg: float = _p("kg", 0.0, 1.0, low_open=True)
    cg_from_hinge_m: float = _p("m", 0.0, 5.0, low_open=True)
    thickness_m: float = _p("m", 0.0, 0.05, low_open=True)
    radius_of_gyration_m: float = _p("m", 0.0, 5.0, low_open=True)
    hinge_x_m: float = _p("m", -1.0, 1.0)
    hinge_y_m: float = _p("m", 0.0, 1.0)
    hinge_z_m: float = _p("m", -1.0, 1.0)
    lift_slope_per_rad: float = _p("1/rad", 0.0, 10.0, low_open=True)
    profile_drag_coeff: float = _p("1", 0.0, 1.0)


@dataclass(frozen=True)
class Twist:
    source: str = _p("", kind=str, choices=("prescribed", "table"))
    table_csv: str = _p("", kind=str)
    design_speed_mps: float = _p("m/s", 0.0, 100.0, low_open=True)
    design_aoa_deg: float = _p("deg", -30.0, 30.0)
    design_freq_hz: float = _p("Hz", 0.0, 50.0, low_open=True)
    down_root_aoa_deg: float = _p("deg", -45.0, 45.0)
    down_tip_aoa_deg: float = _p("deg", -45.0, 45.0)
    up_root_aoa_deg: float = _p("deg", -45.0, 45.0)
    up_tip_aoa_deg: float = _p("deg", -45.0, 45.0)
    compliance: float = _p("1", 0.0, 1.0)
    blend_fraction: float = _p("1", 0.0, 0.5)
    table_phi_points: int = _p("1", 5, 10000, kind=int)


@dataclass(frozen=True)
class Tail:
    arm_m: float = _p("m", 0.0, 5.0, low_open=True)
    area_m2: float = _p("m^2", 0.0, 5.0, low_open=True)
    ac_from_hinge_m: float = _p("m", 0.0, 1.0)
    lift_coeff_zero: float = _p("1", -2.0, 2.0)
    lift_slope_per_rad: float = _p("1/rad", 0.0, 10.0)
    wake_factor: float = _p("1", 0.0, 3.0, low_open=True)
    setting_deg: float = _p("deg", -45.0, 45.0)
    mass_kg: float = _p("kg", 0.0, 1.0, low_open=True)
    thickness_m: float = _p("m", 0.0, 0.05, low_open=True)
    aspect_ratio: float = _p("1", 0.1, 10.0)


@dataclass(frozen=True)
class Fin:
    """The vertical fin on the tail body (fwuav_mj.sim.lateral_kernel); its
    mass is part of the tail's."""
    area_m2: float = _p("m^2", 0.0, 1.0, low_open=True)
    aspect_ratio: float = _p("1", 0.1, 10.0)
    lift_slope_per_rad: float = _p("1/rad", 0.0, 10.0)
    ac_from_hinge_m: float = _p("m", 0.0, 1.0)
    ac_height_m: float = _p("m", 0.0, 1.0)
    mass_kg: float = _p("kg", 0.0, 0.1, low_open=True)


@dataclass(frozen=True)
class Fuselage:
    mass_kg: float = _p("kg", 0.0, 10.0, low_open=True)
    length_m: float = _p("m", 0.0, 5.0, low_open=True)
    drag_area_m2: float = _p("m^2", 0.0, 1.0)
    side_force_area_m2: float = _p("m^2", 0.0, 1.0)


@dataclass(frozen=True)
class VehicleInertia:
    inertia_xx_kgm2: float = _p("kg m^2", 0.0, 10.0, low_open=True)
    inertia_yy_kgm2: float = _p("kg m^2", 0.0, 10.0, low_open=True)
    inertia_zz_kgm2: float = _p("kg m^2", 0.0, 10.0, low_open=True)
    inertia_xz_kgm2: float = _p("kg m^2", -10.0, 10.0)


@dataclass(frozen=True)
class Rigid:
    cg_shift_slope_cm_per_deg: float = _p("cm/deg", -1.0, 1.0)
    cg_shift_offset_cm: float = _p("cm", -10.0, 10.0)
    wing_placeholder_mass_kg: float = _p("kg", 0.0, 1e-3, low_open=True)


@dataclass(frozen=True)
class Actuators:
    flap_kp_nm_per_rad: float = _p("N m/rad", 0.0, 1e6, low_open=True)
    flap_kv_nms_per_rad: float = _p("N m s/rad", 0.0, 1e4)
    tail_kp_nm_per_rad: float = _p("N m/rad", 0.0, 1e6, low_open=True)
    tail_kv_nms_per_rad: float = _p("N m s/rad", 0.0, 1e4)
    rudder_kp_nm_per_rad: float = _p("N m/rad", 0.0, 1e6, low_open=True)
    rudder_kv_nms_per_rad: float = _p("N m s/rad", 0.0, 1e4)


@dataclass(frozen=True)
class Unsteady:
    """The ``unsteady`` aerodynamic model (aero.polar, aero.unsteady,
    docs/model.md): the membrane section, the wake lag, dynamic stall and
    the nonlinear lifting line's solver."""
    lift_slope_per_rad: float = _p("1/rad", 0.0, 10.0, low_open=True)
    zero_lift_aoa_deg: float = _p("deg", -15.0, 5.0)
    cl_max: float = _p("1", 0.3, 3.0)
    stall_aoa_deg: float = _p("deg", 3.0, 30.0)
    profile_drag_coeff: float = _p("1", 0.0, 0.5)
    cn90: float = _p("1", 0.0, 3.0)
    suction_efficiency: float = _p("1", 0.0, 1.0)
    stall: bool = _p("", kind=bool)
    wake_lag: str = _p("", kind=str, choices=LAG_KINDS)
    lifting_line: str = _p("", kind=str, choices=LIFTING_LINES)
    stall_lag_tau1: float = _p("1", 0.0, 50.0, low_open=True)
    stall_lag_tau2: float = _p("1", 0.0, 50.0)
    lifting_line_tolerance: float = _p("1", 0.0, 1.0, low_open=True)
    lifting_line_max_iterations: int = _p("1", 1, 100, kind=int)

    def polar(self) -> MembranePolar:
        """The section polar (aero.polar.MembranePolar) of these values; a
        one-line ParameterError if no smooth stall fits them."""
        from aero.polar import MembranePolar  # numba and scipy: only when a model is built
        return MembranePolar(self.lift_slope_per_rad, math.radians(self.zero_lift_aoa_deg), self.cl_max,
                             math.radians(self.stall_aoa_deg), self.cn90, self.suction_efficiency,
                             self.profile_drag_coeff, self.stall)


@dataclass(frozen=True)
class Autopilot:
    """The autopilot's design weights and command limits
    (fwuav_mj.studies.autopilot_design, fwuav_mj.sim.autopilot): Bryson's
    rule, a state weighted by 1/typical^2 and a command by 1/authority^2."""
    typical_airspeed_mps: float = _p("m/s", 0.0, 10.0, low_open=True)
    typical_aoa_deg: float = _p("deg", 0.0, 30.0, low_open=True)
    typical_rate_degps: float = _p("deg/s", 0.0, 1000.0, low_open=True)
    typical_attitude_deg: float = _p("deg", 0.0, 45.0, low_open=True)
    typical_altitude_m: float = _p("m", 0.0, 100.0, low_open=True)
    typical_heading_deg: float = _p("deg", 0.0, 90.0, low_open=True)
    integral_cycles: float = _p("1", 0.0, 1e4, low_open=True)
    tail_authority_deg: float = _p("deg", 0.0, 45.0, low_open=True)
    freq_authority_hz: float = _p("Hz", 0.0, 5.0, low_open=True)
    rudder_authority_deg: float = _p("deg", 0.0, 45.0, low_open=True)
    tail_range_deg: float = _p("deg", 0.0, 45.0, low_open=True)
    freq_min_hz: float = _p("Hz", *limits.FREQ_HZ, low_open=True)
    freq_max_hz: float = _p("Hz", *limits.FREQ_HZ, low_open=True)
    rudder_max_deg: float = _p("deg", 0.0, 45.0, low_open=True)


@dataclass(frozen=True)
class Case:
    """A flight case: inputs and, where the thesis gives them, its results."""
    freq_hz: float = _p("Hz", *limits.FREQ_HZ, low_open=True)
    speed_mps: float = _p("m/s", *limits.SPEED_MPS)
    aoa_deg: float = _p("deg", *limits.ANGLE_DEG)
    duration_s: float = _p("s", *limits.DURATION_S, low_open=True)
    tail: bool = _p("", kind=bool)
    # Optional entries (None when the file does not give them).
    pitch_deg: float | None = _p("deg", *limits.ANGLE_DEG)
    autopilot: bool | None = _p("", kind=bool)
    expected: str | None = _p("", kind=str)
    thesis_airspeed_mps: float | None = _p("m/s", 0.0, 100.0)
    thesis_pitch_deg: float | None = _p("deg", -90.0, 90.0)
    thesis_aoa_deg: float | None = _p("deg", -90.0, 90.0)
    thesis_tail_angle_deg: float | None = _p("deg", -90.0, 90.0)


CASE_OPTIONAL = {"pitch_deg", "autopilot", "expected", "thesis_airspeed_mps", "thesis_pitch_deg",
                  "thesis_aoa_deg", "thesis_tail_angle_deg"}

SECTIONS = {
    "environment": Environment,
    "kinematics": Kinematics,
    "wing": Wing,
    "twist": Twist,
    "tail": Tail,
    "fin": Fin,
    "fuselage": Fuselage,
    "vehicle": VehicleInertia,
    "rigid": Rigid,
    "actuators": Actuators,
    "unsteady": Unsteady,
    "autopilot": Autopilot,
}
# The aerodynamic models, and the section that holds each one's own
# calibrated values of shared parameters ("section.key" = { value, ... }).
AERO_MODELS = ("thesis", "unsteady")
CALIBRATED_SECTION = {"thesis": None, "unsteady": "unsteady_calibrated"}

SOURCE_PREFIXES = ("thesis:", "standard:", "estimate:", "calibrated:")


@dataclass(frozen=True)
class Param:
    """One parameter as written in the file.

    estimate: for calibrated values, the estimate calibration started from.
    """
    value: object
    unit: str
    source: str
    bounds: tuple[float, float] | None
    estimate: float | None = None


@dataclass(frozen=True)
class Vehicle:
    """Every parameter of a vehicle, validated. Sections as attributes."""
    path: Path
    environment: Environment
    kinematics: Kinematics
    wing: Wing
    twist: Twist
    tail: Tail
    fin: Fin
    fuselage: Fuselage
    vehicle: VehicleInertia
    rigid: Rigid
    actuators: Actuators
    unsteady: Unsteady
    autopilot: Autopilot
    cases: dict[str, Case]
    params: dict[str, Param]  # "section.key" -> Param, for reports and calibration
    # per aerodynamic model, its own calibrated values: {"twist.compliance": Param}
    model_params: dict[str, dict[str, Param]] = field(default_factory=dict)
    aero_model: str = "thesis"   # which model's values the sections hold
    as_loaded: Vehicle | None = field(default=None, repr=False, compare=False)   # for_model's starting point

    @property
    def total_mass_kg(self) -> float:
        """Fuselage (tail included) plus both wings."""
        return self.fuselage.mass_kg + 2.0 * self.wing.mass_kg

    def for_model(self, aero_model: str) -> Vehicle:
        """The vehicle with ``aero_model``'s own calibrated values in place of
        the shared ones (the thesis model uses the sections as written)."""
        if aero_model not in AERO_MODELS:
            raise InputError(f"aero: one of {', '.join(AERO_MODELS)}, got {aero_model!r}")
        if aero_model == self.aero_model:
            return self
        base = self.as_loaded or self
        if aero_model == base.aero_model:
            return base
        own = base.model_params.get(aero_model, {})
        out = base.replace(**{k: p.value for k, p in own.items()}) if own else base
        params = dict(out.params)
        params.update(own)     # their sources and (the model's) bounds
        return dataclasses.replace(out, params=params, aero_model=aero_model, as_loaded=base)

    def replace(self, **overrides: float) -> Vehicle:
        """A copy with ``{"section.key": value}`` overrides, validated again.

        Used by calibration and sweeps; bounds are enforced as on load.
        """
        sections = {name: getattr(self, name) for name in SECTIONS}
        params = dict(self.params)
        for dotted, value in overrides.items():
            sec, _, key = dotted.partition(".")
            if sec not in SECTIONS or key not in {f.name for f in dataclasses.fields(SECTIONS[sec])}:
                raise InputError(f"{dotted}: unknown parameter")
            p = params[dotted]
            f = {f.name: f for f in dataclasses.fields(SECTIONS[sec])}[key]
            v = check_value(dotted, value, f.metadata)
            check_bounds(dotted, v, p.bounds, f.metadata["unit"])
            params[dotted] = dataclasses.replace(p, value=v)
            sections[sec] = dataclasses.replace(sections[sec], **{key: v})
        return dataclasses.replace(self, params=params, **sections)


def check_value(name: str, value: object, meta: dict) -> bool | str | int | float | tuple[float, ...]:
    """``value`` checked against a schema entry's type, length and range."""
    kind, length = meta["kind"], meta["length"]
    if kind is bool:
        if not isinstance(value, bool):
            raise InputError(f"{name}: expected true or false, got {value!r}")
        return value
    if kind is str:
        if not isinstance(value, str):
            raise InputError(f"{name}: expected a string, got {value!r}")
        if meta.get("choices") and value not in meta["choices"]:
            raise InputError(f"{name}: one of {', '.join(meta['choices'])}, got {value!r}")
        return value
    if length is not None:
        fewest, most = length if isinstance(length, tuple) else (length, length)
        if not isinstance(value, list) or not fewest <= len(value) <= most:
            count = f"{fewest}" if fewest == most else f"{fewest} to {most}"
            raise InputError(f"{name}: expected a list of {count} numbers, got {value!r}")
        return tuple(_check_number(f"{name}[{i}]", v, meta) for i, v in enumerate(value))
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{name}: expected an integer, got {value!r}")
        _check_number(name, value, meta)
        return value
    return _check_number(name, value, meta)


def _check_number(name: str, value: object, meta: dict) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{name}: expected a number, got {value!r}")
    if not math.isfinite(float(value)):
        raise InputError(f"{name}: must be a finite number, got {value!r}")
    try:
        return check_range(name, value, meta["low"], meta["high"], meta["unit"], low_open=meta["low_open"])
    except ParameterError as exc:    # a vehicle file's value: the user's input
        raise InputError(str(exc)) from None


def check_bounds(name: str, value: float, bounds: tuple[float, float] | None, unit: str) -> None:
    """A value inside its calibration bounds [low, high] (None: no bounds)."""
    if bounds is None:
        return
    lo, hi = bounds
    if not lo <= value <= hi:
        raise InputError(f"{name}: {value!r} is outside its calibration bounds [{lo:g}, {hi:g}] {unit}".rstrip())
