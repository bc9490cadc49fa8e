"""``fwuav validate``: both aerodynamic models against stored UVLM solutions."""
from __future__ import annotations

import argparse

from aero.lifting_line import LIFTING_LINES
from fwuav_mj.commands.common import vehicle_input, write_json

HELP = "the aerodynamic models against stored UVLM (Ptera Software) solutions of the flat flapping wing"
DESCRIPTION = """\
Evaluate the vehicle's wing as a flat, untwisted plate held fixed at each
operating point of its stored UVLM reference (models/<vehicle>/uvlm_reference.json,
written by scripts/uvlm_reference.py with Ptera Software) with the inviscid
settings (c_d0 = 0; unsteady: no stall, no camber, full suction, a0 = 2 pi),
and print ours against the UVLM: cycle-mean lift and thrust (N) and the RMS
difference of the lift and thrust histories over a cycle, as a fraction of
the UVLM history's RMS. Tolerances: mean lift 5 %, mean thrust 10 %,
histories 15 %.

Exit status: 0 if the checked model (--aero, default unsteady) meets every
tolerance at every point, 1 if not, 2 bad input."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", metavar="PATH", help="vehicle file (default models/cleo11/cleo11.toml)")
    p.add_argument("--aero", dest="aero_model", choices=["thesis", "unsteady"], default="unsteady",
                   help="the model whose tolerances decide the exit status (default unsteady); both are printed")
    p.add_argument("--lifting-line", choices=LIFTING_LINES, default=None,
                   help="the unsteady model's lifting line (default: the vehicle file's unsteady.lifting_line)")
    p.add_argument("--json", metavar="PATH", help="write the table as JSON")


def run(args: argparse.Namespace) -> int:
    from fwuav_mj.outputs import check_outputs
    from fwuav_mj.studies.validation import TOLERANCES, reference_path, validate
    from fwuav_mj.vehicle import load_vehicle

    check_outputs([vehicle_input(args)], files={"--json": args.json})
    vehicle = load_vehicle(args.vehicle)
    if args.lifting_line is not None:
        vehicle = vehicle.replace(**{"unsteady.lifting_line": args.lifting_line})
    results = validate(vehicle)
    print(f"UVLM reference: {reference_path(vehicle)}; unsteady lifting line: {vehicle.unsteady.lifting_line}")
    head = f"{'model':<9} {'k':>6} {'f Hz':>5} {'V m/s':>6} {'lift N':>15} {'err':>6} {'thrust N':>15} {'err':>7} " \
           f"{'L hist':>7} {'T hist':>7}"
    print(head)
    for model, points in results.items():
        for p in points:
            e = p.errors
            print(f"{model:<9} {p.reduced_frequency:6.3f} {p.freq_hz:5.2f} {p.speed_mps:6.2f} "
                  f"{p.mean_lift_N:7.3f}/{p.uvlm_mean_lift_N:<7.3f} {100 * e['mean_lift']:+5.1f}% "
                  f"{p.mean_thrust_N:7.3f}/{p.uvlm_mean_thrust_N:<7.3f} {100 * e['mean_thrust']:+6.1f}% "
                  f"{100 * e['lift_history']:6.1f}% {100 * e['thrust_history']:6.1f}%  {'pass' if p.passed else 'FAIL'}")
    tol = ", ".join(f"{k.replace('_', ' ')} {100 * v:g} %" for k, v in TOLERANCES.items())
    checked = results[args.aero_model]
    ok = all(p.passed for p in checked)
    print(f"tolerances: {tol}; {args.aero_model}: {'passes at every point' if ok else 'FAILS at some point'}")
    if args.json:
        write_json(args.json, {m: [dict(vars(p), passed=p.passed) for p in pts] for m, pts in results.items()})
    return 0 if ok else 1
