"""``fwuav calibrate``: tune the estimated parameters on the 3 Hz trim."""
from __future__ import annotations

import argparse

from fwuav_mj.commands.common import bounded, config_option, threads_option, vehicle_input, write_json

HELP = "calibrate the estimated parameters on the thesis' 3 Hz trim (writes the vehicle file with --write)"
DESCRIPTION = """\
Tune the vehicle file's estimated parameters, inside their bounds only, until
the trim-3hz free flight gives the thesis' trim: mean V within 3 % of
7.36 m/s, pitch and AoA within 1 deg of 5 and 5.42 deg, tail angle within
1 deg of -10.9 deg, |climb rate| < 0.15 m/s (means over the last 5 flap
cycles of the 20 s flight). Stage 1 balances the vehicle held at the thesis
trim state; stage 2 tunes on the free flight itself (about 2-3 minutes).
It starts from each parameter's recorded estimate, so it reproduces the
values in models/cleo11/cleo11.toml. --write puts the result into the file
with 'calibrated:' sources."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", metavar="PATH", help="vehicle file (default models/cleo11/cleo11.toml)")
    p.add_argument("--max-flights", type=bounded("max-flights", 1, 2000, integer=True), default=160,
                   metavar="N", help="free flights allowed in stage 2 (default 160)")
    p.add_argument("--write", action="store_true", help="write the calibrated values into the vehicle file")
    config_option(p, "aero_model", help="model to calibrate: thesis (on the thesis' 3 Hz trim) or unsteady (on "
                  "Cleo 1.1's real flight, 7 m/s level at 4.7 Hz, inside the physical bounds of docs/calibration.md)")
    threads_option(p, "flights of the search's first simplex at once", note="the search itself is sequential")
    p.add_argument("--json", metavar="PATH", help="write values, checks and history as JSON")
    p.add_argument("--quiet", action="store_true", help="print only the result")


def run(args: argparse.Namespace) -> int:
    from fwuav_mj.outputs import check_output_file
    from fwuav_mj.studies.calibration import TOLERANCES, calibrate
    from fwuav_mj.vehicle import load_vehicle
    from fwuav_mj.vehicle.writer import write_calibrated

    if args.json:
        check_output_file(args.json, "--json", [vehicle_input(args)])

    path = vehicle_input(args)
    vehicle = load_vehicle(path)
    if (args.aero_model or "thesis") == "unsteady":
        return _run_unsteady(args, path, vehicle)
    res = calibrate(vehicle, args.max_flights, log=(lambda *a: None) if args.quiet else print, threads=args.threads)
    print(f"\n{'parameter':<28} {'estimate':>10} {'calibrated':>11}  bounds")
    for name, value in res.values.items():
        p = vehicle.params[name]
        est = p.estimate if p.estimate is not None else p.value
        flag = "  (at bound)" if name in res.binding else ""
        print(f"{name:<28} {est:>10.5g} {value:>11.5g}  [{p.bounds[0]:g}, {p.bounds[1]:g}]{flag}")
    print(f"\n{'trim-3hz':<22} {'thesis':>8} {'ours':>8} {'error':>8}  tolerance")
    for key, (kind, tol) in TOLERANCES.items():
        err = res.errors[key]
        err_s = "n/a" if err is None else (f"{100 * err:+.1f} %" if kind == "rel" else f"{err:+.3f}")
        tol_s = f"{100 * tol:g} %" if kind == "rel" else (f"|x| < {tol:g}" if key == "mean_climb_rate_mps" else f"{tol:g}")
        print(f"{key:<22} {res.targets[key]:>8.3f} {res.summary.get(key) or float('nan'):>8.3f} {err_s:>8}  "
              f"{tol_s} {'met' if res.met[key] else 'NOT met'}")
    if res.binding:
        print(f"at a bound: {', '.join(res.binding)}")
    if args.write:
        write_calibrated(path, res.values, vehicle, "fwuav calibrate")
        load_vehicle(path)  # the written file must load
        print(f"wrote {len(res.values)} calibrated values into {path}")
    if args.json:
        write_json(args.json, dict(values=res.values, targets=res.targets, summary=res.summary,
                                   errors=res.errors, met=res.met, binding=res.binding, history=res.history))
    return 0 if res.all_met else 1


def _run_unsteady(args: argparse.Namespace, path: str, vehicle: object) -> int:
    """calibrate --aero unsteady: the real 4.7 Hz flight (studies.calibration_unsteady)."""
    from fwuav_mj.studies.calibration_unsteady import (
        CASE,
        CLIMB_TOLERANCE_MPS,
        SPEED_TOLERANCE,
        TARGET_SPEED_MPS,
        calibrate_unsteady,
    )
    from fwuav_mj.vehicle import load_vehicle
    from fwuav_mj.vehicle.writer import write_model_calibrated

    res = calibrate_unsteady(vehicle, min(args.max_flights, 400), log=(lambda *a: None) if args.quiet else print,
                             threads=args.threads)
    print(f"\n{'parameter':<28} {'calibrated':>11}  bounds")
    for name, value in res.values.items():
        lo, hi = res.bounds[name]
        print(f"{name:<28} {value:>11.5g}  [{lo:.4g}, {hi:.4g}]" + ("  (at bound)" if name in res.binding else ""))
    s = res.summary
    print(f"\n{CASE}: V {s['mean_airspeed_mps']:.3f} m/s (target {TARGET_SPEED_MPS:g} +- {100 * SPEED_TOLERANCE:g} %), "
          f"climb {s['mean_climb_rate_mps']:+.3f} m/s (|x| < {CLIMB_TOLERANCE_MPS:g}): {'met' if res.met else 'NOT met'}")
    if res.binding:
        print(f"at a bound: {', '.join(res.binding)}")
    if args.write:
        write_model_calibrated(path, "unsteady", res.values, res.bounds, vehicle, "fwuav calibrate --aero unsteady")
        load_vehicle(path)
        print(f"wrote {len(res.values)} calibrated values into [unsteady_calibrated] of {path}")
    if args.json:
        write_json(args.json, dict(aero="unsteady", values=res.values, bounds=res.bounds, summary=s, met=res.met,
                                   binding=res.binding, flights=res.flights))
    return 0 if res.met and not res.binding else 1
