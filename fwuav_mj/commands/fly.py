"""``fwuav fly``: a headless free-flight run of a thesis case."""
from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import TYPE_CHECKING

from fwuav_mj.commands.common import bounded, config_option, config_overrides, field_default, vehicle_input, write_json
from fwuav_mj.sim.config import WIND_MAX_MPS

if TYPE_CHECKING:
    from fwuav_mj.sim.result import FlightSummary

_HOLD_START = -1.0   # --hold-altitude without a value: hold the start altitude

HELP = "free flight of a thesis case in MuJoCo (headless), with a summary"
DESCRIPTION = """\
Fly the vehicle headless in MuJoCo with the per-strip lifting-line aero in the
passive callback. Cases (thesis chapter 5): tailless (2.85 Hz), trim-3hz,
climb-3.5hz, freeflight-4.7hz; every input can be overridden.

Units: speeds m/s, angles deg (pitch and AoA nose up +, tail angle trailing
edge down +), frequency Hz, times s. Means in the summary are over the last 5
flap cycles (window_s). Status: ok, diverged, ground, interrupted.

Exit status: 0 ok or ground, 1 diverged, interrupted or off-target (the
autopilot saturated or lost a target), 2 bad input, 4 the
run flew (its summary is printed) but its log could not be finished (the
line on stderr says why; `fwuav recover` rewrites what was flushed)."""

# FlightConfig fields that `fwuav fly` (and commands that fly a case) expose, in --help order.
FLIGHT_OPTIONS = ("freq_hz", "speed_mps", "aoa_deg", "pitch_deg", "tail_pitch_deg", "with_tail", "with_fin", "duration_s",
                  "dt_s", "strips", "altitude_m", "integrator", "inertia", "pitch_damping_eq517",
                  "pitch_rate_damping_nms", "hold_altitude_m", "autopilot", "target_altitude_m",
                  "target_airspeed_mps", "target_heading_deg", "aero_model", "aero", "gravity", "turbulence",
                  "turbulence_scale", "seed",
                  "gust_mps", "gust_length_m", "gust_start_m")


def case_names() -> str:
    """The shipped vehicle file's flight cases, for --help."""
    try:
        from fwuav_mj.sim.config import flight_cases
        from fwuav_mj.vehicle import load_vehicle
        return ", ".join(flight_cases(load_vehicle()))
    except Exception:   # --help must work even with a broken install; fly then says what is wrong
        return "see the vehicle file's [cases]"


def add_flight_arguments(p: argparse.ArgumentParser, duration_default_help: str = "the case's") -> None:
    """Options shared by fly, bench and other commands that fly a case."""
    p.add_argument("--case", default="trim-3hz", metavar="NAME",
                   help=f"flight case of the vehicle file: {case_names()} (default trim-3hz)")
    p.add_argument("--vehicle", metavar="PATH", help="vehicle file (default models/cleo11/cleo11.toml)")
    p.add_argument("--wind", nargs=3, dest="wind_w_mps", metavar=("X", "Y", "Z"),
                   type=bounded("wind", -WIND_MAX_MPS, WIND_MAX_MPS, "m/s"),
                   help=f"a steady wind, world axes (x along the initial flight path, y left, z up), each in "
                        f"[{-WIND_MAX_MPS:g}, {WIND_MAX_MPS:g}] m/s (default none)")
    for name in FLIGHT_OPTIONS:
        if name == "hold_altitude_m":
            config_option(p, name, nargs="?", const=_HOLD_START)
        elif name == "duration_s":
            config_option(p, name, help_default=f"default {duration_default_help}")
        else:
            config_option(p, name)


def flight_overrides(args: argparse.Namespace) -> dict:
    """FlightConfig overrides of the flight options (``--hold-altitude``
    without a value holds the start altitude)."""
    overrides = config_overrides(args, FLIGHT_OPTIONS)
    if getattr(args, "wind_w_mps", None) is not None:
        overrides["wind_w_mps"] = tuple(args.wind_w_mps)
    if getattr(args, "hold_altitude_m", None) == _HOLD_START:
        overrides["hold_altitude_m"] = overrides.get("altitude_m", field_default("altitude_m"))
    return overrides


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_flight_arguments(p)
    p.add_argument("--summary-json", metavar="PATH", help="write the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no printed summary")
    p.add_argument("--no-log", action="store_true", help="write no MCAP log")
    p.add_argument("--log", metavar="PATH", help="MCAP log file (default logs/<case>-<UTC time>-<pid>.mcap); "
                                                 "an existing file is refused unless --force")
    p.add_argument("--force", action="store_true", help="overwrite the --log file if it exists")
    p.add_argument("--memory-budget", type=bounded("memory-budget", 0.0, 1e4, "GiB", low_open=True), metavar="GIB",
                   help="refuse a run that would need more memory than this, GiB (default: half of the memory "
                        "available)")
    add_log_rate_arguments(p)


def add_log_rate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--log-rate", type=bounded("log-rate", 0.0, 10000.0, "Hz", low_open=True), default=500.0,
                   metavar="HZ", help="rate of /state, /wings, /tail and /control, Hz (default 500; at most one "
                                      "per step)")
    p.add_argument("--strip-rate", type=bounded("strip-rate", 0.0, 10000.0, "Hz", low_open=True), default=100.0,
                   metavar="HZ", help="rate of /wings/strips (per-strip loads), Hz (default 100)")
    p.add_argument("--tf-rate", type=bounded("tf-rate", 0.0, 10000.0, "Hz", low_open=True), default=60.0,
                   metavar="HZ", help="rate of /tf (3D view), Hz (default 60)")


# Summary keys and the case-table entries with the thesis' value of the same quantity.
THESIS_KEYS = {"mean_airspeed_mps": "thesis_airspeed_mps", "mean_pitch_deg": "thesis_pitch_deg",
               "mean_aoa_deg": "thesis_aoa_deg", "mean_tail_angle_deg": "thesis_tail_angle_deg"}


def thesis_values(vehicle_path: str | None, case: str | None) -> dict:
    """The thesis' results of a case (summary key -> value), where the vehicle file has them."""
    from fwuav_mj.vehicle import load_vehicle
    c = load_vehicle(vehicle_path).cases.get(case) if case else None
    if c is None:
        return {}
    return {k: getattr(c, t) for k, t in THESIS_KEYS.items() if getattr(c, t) is not None}


def format_summary(s: FlightSummary | dict, thesis: dict | None = None) -> str:
    """The summary (a FlightSummary, or its dict) as a few aligned lines a
    person can read; ``thesis``: the thesis' values to show beside ours."""
    thesis = thesis or {}

    def f(key: str, unit: str, fmt: str = "{:.3f}") -> str:
        v = s.get(key)
        text = "n/a" if v is None else fmt.format(v) + (f" {unit}" if unit else "")
        return text + (f" (thesis {thesis[key]:g})" if key in thesis else "")
    lines = [
        f"status      {s.get('status')}: {s.get('message', '')}",
        f"case        {s.get('case')}, {f('duration_s', 's', '{:.2f}')} simulated, "
        f"means over the last {f('window_s', 's', '{:.2f}')}",
        f"airspeed    {f('mean_airspeed_mps', 'm/s')}",
        f"pitch       {f('mean_pitch_deg', 'deg', '{:.2f}')}   AoA {f('mean_aoa_deg', 'deg', '{:.2f}')}   "
        f"flight path {f('mean_flight_path_deg', 'deg', '{:.2f}')}",
        f"tail angle  {f('mean_tail_angle_deg', 'deg', '{:.2f}')}",
        f"climb rate  {f('mean_climb_rate_mps', 'm/s')}   altitude change {f('altitude_change_m', 'm', '{:.2f}')}",
        f"CG          start {_vec(s.get('cg_start_m'))} m, end {_vec(s.get('cg_end_m'))} m",
        f"sections    max |c_l| {f('max_section_cl', '', '{:.2f}')}   max |effective AoA| "
        f"{f('max_effective_aoa_deg', 'deg', '{:.1f}')}   past stall {f('stalled_strip_fraction', '', '{:.1%}')}",
        f"speed       {f('realtime_factor', 'x real time', '{:.1f}')} ({f('wall_time_s', 's wall', '{:.2f}')})",
    ]
    return "\n".join(lines)


def _vec(v: Sequence[float | None] | None) -> str:
    return "n/a" if v is None else "(" + ", ".join("n/a" if x is None else f"{x:.3f}" for x in v) + ")"


def run(args: argparse.Namespace) -> int:
    import sys

    import fwuav_mj
    from fwuav_mj.errors import InputError
    from fwuav_mj.outputs import check_output_file
    from fwuav_mj.sim.result import STATUS_GROUND, STATUS_OK

    if args.no_log and args.log is not None:
        raise InputError("--log: cannot be given with --no-log (choose one)")
    inputs = [vehicle_input(args)]
    if args.summary_json:   # checked now, not after the flight
        check_output_file(args.summary_json, "--summary-json", inputs + ([args.log] if args.log else []))
    log = None
    if not args.no_log:
        if args.log is not None:
            check_output_file(args.log, "--log", inputs, overwrite=args.force)
        given = {k: v for k, v in vars(args).items() if k not in ("_run", "command") and v not in (None, False)}
        log = fwuav_mj.LogOptions(path=args.log, rate_hz=args.log_rate, strip_rate_hz=args.strip_rate,
                                  tf_rate_hz=args.tf_rate, extra_config=dict(overrides=given), overwrite=args.force)
    result = fwuav_mj.fly(case=args.case, vehicle=args.vehicle, log=log, progress=None if not args.quiet else False,
                          memory_budget_gib=args.memory_budget, **flight_overrides(args))
    summary = result.summary
    if args.summary_json:
        write_json(args.summary_json, summary.to_dict())
    if not args.quiet:
        print(format_summary(summary, thesis_values(args.vehicle, args.case)))
        if result.log_path is not None:
            print(f"log         {result.log_path}" + ("  (INCOMPLETE, see below)" if result.log_error else ""))
    elif summary.status != STATUS_OK:
        print(f"fwuav fly: {summary.status}: {summary.message}", file=sys.stderr)
    if result.log_error is not None:
        print(f"fwuav fly: {result.log_error}", file=sys.stderr)
        return 4
    return 0 if summary.status in (STATUS_OK, STATUS_GROUND) else 1
