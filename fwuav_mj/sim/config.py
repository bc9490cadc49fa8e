"""The inputs of a free-flight run, defined once.

Every field of :class:`FlightConfig` carries its unit, its allowed range and
its command-line option (:func:`field_spec`). The range check in
``__post_init__``, the ``fwuav`` options (fwuav_mj.commands.options) and the
library call ``fwuav_mj.fly(**overrides)`` all read the same metadata; the
case tables of the vehicle file give the defaults of a case.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import Enum, StrEnum
from typing import Any

from aero.errors import check_range
from aero.turbulence import WindField, wind_field
from fwuav_mj.errors import InputError
from fwuav_mj.vehicle import Vehicle, limits


class Inertia(StrEnum):
    """multibody: massive wings on driven hinges (MuJoCo integrates them);
    rigid: the thesis' one body of constant inertia, wings kinematic, eq 3.18
    inertia force and eq 5.7 CG shift applied (docs/model.md)."""
    MULTIBODY = "multibody"
    RIGID = "rigid"


class Integrator(StrEnum):
    """implicitfast: the servos' damping implicit, one aero evaluation a step;
    rk4: fourth order, four aero evaluations a step, for accuracy checks."""
    IMPLICITFAST = "implicitfast"
    RK4 = "rk4"


class AeroModel(StrEnum):
    """thesis: the thesis' quasi-steady lifting line, linear sections (its
    numbers reproduce the thesis); unsteady: the membrane section with stall
    and camber, wake lag, dynamic stall and added mass at mid-chord
    (docs/model.md)."""
    THESIS = "thesis"
    UNSTEADY = "unsteady"


class Turbulence(StrEnum):
    """Dryden turbulence of MIL-F-8785C at low altitude (aero.turbulence)."""
    NONE = "none"
    LIGHT = "light"
    MODERATE = "moderate"
    SEVERE = "severe"


# RK4 treats the servos' damping explicitly: the fuselage rolling against
# both flap servos (roll inertia ~3e-4 kg m^2, 2 x 1.2 N m s/rad) decays at
# ~7600 /s, stable for dt < 2.8 / 7600 s.
RK4_MAX_DT_S = 2.5e-4
MAX_DT_S = 0.005
WIND_MAX_MPS = 20.0        # each component of a steady wind (a 335 g ornithopter flies at 7 m/s)
MIN_DT_S = 1e-5            # 3600 s at 1e-5 s is 3.6e8 steps, over an hour of wall time; finer is no use
MIN_STEPS_PER_CYCLE = 40   # fewer steps per flap cycle diverge (15 Hz at dt 4.9 ms, 20 Hz at 5 ms)


def _spec(unit: str = "", low: float | None = None, high: float | None = None, *, option: str | None = None,
          help: str = "", low_open: bool = False, integer: bool = False, metavar: str | None = None,
          default: object = dataclasses.MISSING) -> Any:
    """A FlightConfig field with its unit, range [low, high] (or (low, high]),
    command-line option and help text."""
    meta = dict(unit=unit, low=low, high=high, option=option, help=help, low_open=low_open, integer=integer,
                metavar=metavar)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class FlightConfig:
    """Everything that defines a free-flight run. Units: SI, angles in deg.

    pitch_deg None: theta0 = alpha0 (thesis). tail_pitch_deg None: the
    vehicle file's tail setting. strips None: the vehicle file's count.
    hold_altitude_m: altitude held by the autopilot (fwuav_mj.sim.autopilot).
    """
    case: str | None = _spec(help="the vehicle file's case this run starts from")
    # The ranges are what the simulator flies (fwuav_mj.vehicle.limits).
    freq_hz: float = _spec("Hz", *limits.FREQ_HZ, low_open=True, option="--freq", metavar="HZ",
                           help="flapping frequency")
    speed_mps: float = _spec("m/s", *limits.SPEED_MPS, option="--speed", metavar="MPS", help="initial airspeed V0")
    aoa_deg: float = _spec("deg", *limits.ANGLE_DEG, option="--aoa", metavar="DEG",
                           help="initial angle of attack alpha0")
    duration_s: float = _spec("s", *limits.DURATION_S, low_open=True, option="--duration", metavar="S",
                              help="simulated time")
    with_tail: bool = _spec(option="--no-tail", help="fly without the tail", default=True)
    with_fin: bool = _spec(option="--no-fin", default=True,
                           help="no fin and no fuselage side force: the thesis' vehicle, whose only lateral "
                                "aerodynamics are the wings'")
    pitch_deg: float | None = _spec("deg", *limits.ANGLE_DEG, option="--pitch", metavar="DEG", default=None,
                                    help="initial pitch theta0 (default: equal to alpha0, as the thesis)")
    tail_pitch_deg: float | None = _spec("deg", -45.0, 45.0, option="--tail-pitch", metavar="DEG", default=None,
                                         help="tail setting angle theta_ti (default: the vehicle file's)")
    dt_s: float = _spec("s", MIN_DT_S, MAX_DT_S, option="--dt", metavar="S", default=1e-3,
                        help=f"MuJoCo timestep (also at most 1/({MIN_STEPS_PER_CYCLE} f))")
    strips: int | None = _spec("", 4, 2000, integer=True, option="--strips", metavar="N", default=None,
                               help="strips per wing (default: the vehicle file's)")
    aero: bool = _spec(option="--no-aero", help="no aerodynamic forces (inertia and gravity only)", default=True)
    aero_model: AeroModel = _spec(option="--aero", default=AeroModel.THESIS,
                                  help="aerodynamic model: thesis (quasi-steady, linear sections, reproduces the "
                                       "thesis) or unsteady (stall, camber, wake lag, dynamic stall)")
    gravity: bool = _spec(option="--no-gravity", help="switch gravity off", default=True)
    altitude_m: float = _spec("m", 0.0, 1e5, low_open=True, option="--altitude", metavar="M", default=100.0,
                              help="initial altitude of the centre of mass")
    window_cycles: int = _spec("", 1, 1000, integer=True, default=5,
                               help="flap cycles at the end of the run that the summary's means cover")
    integrator: Integrator = _spec(option="--integrator", default=Integrator.IMPLICITFAST,
                                   help="MuJoCo integrator: implicitfast (one aero evaluation a step) or rk4 "
                                        f"(four, fourth-order accurate, needs dt <= {RK4_MAX_DT_S:g} s)")
    inertia: Inertia = _spec(option="--inertia", default=Inertia.MULTIBODY,
                             help="multibody: massive wings on driven hinges; rigid: the thesis' one body of "
                                  "constant inertia, wings kinematic, eq 3.18 inertia force and eq 5.7 CG shift")
    pitch_damping_eq517: bool = _spec(option="--pitch-damping", default=False,
                                      help="rigid only: the -q_dot I_yy term of thesis eq 5.17")
    pitch_rate_damping_nms: float = _spec("N m s/rad", 0.0, 10.0, option="--pitch-rate-damping", metavar="NMS",
                                          default=0.0,
                                          help="a pitch-rate damping moment -c q, as the thesis added to its "
                                               "tail-less case (section 5.1.3; its form is not given there)")
    turbulence: Turbulence = _spec(option="--turbulence", default=Turbulence.NONE,
                                   help="Dryden turbulence (MIL-F-8785C, low altitude, at the start altitude), "
                                        "frozen along the flight path: none, light, moderate or severe")
    turbulence_scale: float = _spec("", 0.0, 1.0, low_open=True, option="--turbulence-scale", metavar="X",
                                    default=1.0, help="the turbulence's intensities times X (to find what a "
                                                      "controller holds)")
    seed: int = _spec("", 0, 2 ** 31 - 1, integer=True, option="--seed", metavar="N", default=0,
                      help="seed of the turbulence (the same seed, the same air)")
    gust_mps: float = _spec("m/s", -10.0, 10.0, option="--gust", metavar="MPS", default=0.0,
                            help="a vertical 1-cosine gust of this peak (MIL-F-8785C discrete gust), up +")
    gust_length_m: float = _spec("m", 0.0, 500.0, low_open=True, option="--gust-length", metavar="M", default=10.0,
                                 help="the gust's half length d_m (it is 2 d_m long)")
    gust_start_m: float = _spec("m", 0.0, 1e5, option="--gust-start", metavar="M", default=50.0,
                                help="where along the initial flight path (world x) the gust begins")
    wind_w_mps: tuple = _spec(default=(0.0, 0.0, 0.0),
                              help="a steady wind, world axes (x along the initial flight path, y left, z up)")
    hold_altitude_m: float | None = _spec("m", 0.0, 1e5, low_open=True, option="--hold-altitude", metavar="M",
                                          default=None,
                                          help="hold this altitude (the autopilot, --autopilot, with this "
                                               "altitude target; without M: the start altitude)")
    autopilot: bool = _spec(option="--autopilot", default=False,
                            help="fly the autopilot: altitude and airspeed through the tail and the flap "
                                 "frequency, wings level and heading through the rudder (LQR gains from the "
                                 "periodic trim's one-cycle map)")
    target_altitude_m: float | None = _spec("m", 0.0, 1e5, low_open=True, option="--target-altitude",
                                            metavar="M", default=None,
                                            help="the autopilot's altitude (default: the start altitude)")
    target_airspeed_mps: float | None = _spec("m/s", 1.0, 30.0, option="--airspeed", metavar="MPS", default=None,
                                              help="the autopilot's airspeed (default: the trim's at the flap "
                                                   "frequency)")
    target_heading_deg: float = _spec("deg", -180.0, 180.0, option="--heading", metavar="DEG", default=0.0,
                                      help="the autopilot's heading, nose right + from the initial flight path (world x)")

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _check_field(f, getattr(self, f.name))
        object.__setattr__(self, "integrator", _enum(Integrator, "integrator", self.integrator))
        object.__setattr__(self, "inertia", _enum(Inertia, "inertia", self.inertia))
        object.__setattr__(self, "aero_model", _enum(AeroModel, "aero", self.aero_model))
        object.__setattr__(self, "turbulence", _enum(Turbulence, "turbulence", self.turbulence))
        wind = tuple(self.wind_w_mps) if isinstance(self.wind_w_mps, (list, tuple)) else ()
        if len(wind) != 3:
            raise InputError(f"wind: three components (x, y, z) in m/s, got {self.wind_w_mps!r}")
        object.__setattr__(self, "wind_w_mps", tuple(check_range("wind", w, -WIND_MAX_MPS, WIND_MAX_MPS, "m/s")
                                                     for w in wind))
        label = "hold-altitude" if self.hold_altitude_m is not None else "autopilot"
        if self.hold_altitude_m is not None:
            if self.target_altitude_m is not None and self.target_altitude_m != self.hold_altitude_m:
                raise InputError("hold-altitude: give the altitude once (--hold-altitude or --target-altitude)")
            object.__setattr__(self, "autopilot", True)
            object.__setattr__(self, "target_altitude_m", self.hold_altitude_m)
        for value, option in ((self.target_altitude_m, "target-altitude"), (self.target_airspeed_mps, "airspeed"),
                              (self.target_heading_deg, "heading")):
            if not self.autopilot and value not in (None, 0.0):
                raise InputError(f"{option}: a target of the autopilot: give --autopilot too")
        if self.autopilot and (not self.with_tail or self.rigid or not self.with_fin):
            raise InputError(f"{label}: the autopilot needs the tail servo and the fin (a tailed multibody case "
                             "with its fin)")
        if self.pitch_damping_eq517 and not self.rigid:
            raise InputError("pitch-damping: eq 5.17 belongs to the rigid model (--inertia rigid)")
        if self.dt_s * self.freq_hz * MIN_STEPS_PER_CYCLE > 1.0 + 1e-9:
            raise InputError(f"dt: must be <= {1.0 / (MIN_STEPS_PER_CYCLE * self.freq_hz):.3g} s at "
                             f"{self.freq_hz:g} Hz (at least {MIN_STEPS_PER_CYCLE} steps per flap cycle), "
                             f"got {self.dt_s:g}")
        if self.integrator is Integrator.RK4 and not self.rigid and self.dt_s > RK4_MAX_DT_S:
            raise InputError(f"dt: must be <= {RK4_MAX_DT_S:g} s with --integrator rk4 (the fuselage's small "
                             f"roll inertia against the flap servos' damping is a stiff mode), got {self.dt_s:g}")

    @property
    def rigid(self) -> bool:
        """The thesis' rigid-body model."""
        return self.inertia is Inertia.RIGID

    @property
    def initial_pitch_deg(self) -> float:
        return self.aoa_deg if self.pitch_deg is None else self.pitch_deg

    @classmethod
    def from_case(cls, vehicle: Vehicle, case: str, **overrides: object) -> FlightConfig:
        """The vehicle file's flight case with overrides (None values are ignored).
        The aerodynamic model is the vehicle's (Vehicle.for_model) unless overridden."""
        cases = flight_cases(vehicle)
        if case not in cases:
            raise InputError(f"case: unknown case {case!r} (choose from {', '.join(cases)})")
        c = cases[case]
        base = dict(case=case, freq_hz=c.freq_hz, speed_mps=c.speed_mps, aoa_deg=c.aoa_deg,
                    duration_s=c.duration_s, with_tail=c.tail, pitch_deg=c.pitch_deg, aero_model=vehicle.aero_model,
                    autopilot=bool(c.autopilot))
        unknown = set(overrides) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise InputError(f"{sorted(unknown)[0]}: not an input of a flight (FlightConfig fields: "
                             f"{', '.join(f.name for f in dataclasses.fields(cls))})")
        base.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**base)

    def to_dict(self) -> dict:
        """Plain values (enums as their strings), JSON-safe."""
        return {k: (v.value if isinstance(v, Enum) else v) for k, v in dataclasses.asdict(self).items()}


def flight_cases(vehicle: Vehicle) -> dict:
    """The vehicle file's free-flight cases by name (the held-fixed 'forces' case excluded)."""
    return {k: c for k, c in vehicle.cases.items() if k != "forces"}


def field_spec(name: str) -> dict:
    """The metadata of a FlightConfig field: unit, low, high, option, help, ..."""
    return dict(_FIELDS[name].metadata)


def _check_field(f: dataclasses.Field, value: object) -> None:
    m = f.metadata
    if value is None or m.get("low") is None:
        return
    label = (m["option"] or f.name).lstrip("-")
    x = check_range(label, value, m["low"], m["high"], m["unit"], low_open=m["low_open"])
    if m["integer"] and x != math.floor(x):
        raise InputError(f"{label}: must be an integer, got {value!r}")


def _enum(cls: type[Enum], name: str, value: object) -> Enum:
    try:
        return cls(value)
    except ValueError:
        raise InputError(f"{name}: must be one of {', '.join(e.value for e in cls)}, got {value!r}") from None


_FIELDS = {f.name: f for f in dataclasses.fields(FlightConfig)}


def flight_wind(config: FlightConfig) -> WindField:
    """The air a flight flies through (aero.turbulence.wind_field): the
    steady wind, the turbulence at the start altitude and the gust, over the
    distance the flight can cover (1.5 x its speed, or 10 m/s, times its
    duration, from 20 m behind the start)."""
    turbulence = None if config.turbulence is Turbulence.NONE else config.turbulence.value
    length = 1.5 * max(config.speed_mps, 10.0) * config.duration_s + 100.0
    return wind_field(config.wind_w_mps, turbulence, config.altitude_m, -20.0, length, config.seed, config.gust_mps,
                      config.gust_length_m, config.gust_start_m, intensity_scale=config.turbulence_scale)
