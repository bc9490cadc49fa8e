"""``fwuav inertia``: the rigid-body assumption against the multibody model."""
from __future__ import annotations

import argparse

from fwuav_mj.commands.common import config_option, vehicle_input, write_json

HELP = "multibody vs rigid-body inertia: inertia and CG over a flap cycle, and the case flown both ways"
DESCRIPTION = """\
Over one flap cycle of the multibody model: the whole-vehicle inertia about
its instantaneous CG against phi_w (thesis Fig 1.3) and the vertical CG shift
against phi_w beside the thesis line of eq 5.7 (Fig 5.3). Then the case is
flown in both modes (--inertia multibody and rigid) and their summaries are
printed side by side with the differences (rigid - multibody)."""

KEYS = ("mean_airspeed_mps", "mean_pitch_deg", "mean_aoa_deg", "mean_tail_angle_deg", "mean_climb_rate_mps",
        "mean_pitch_rate_degps", "altitude_change_m")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--case", default="trim-3hz", metavar="NAME", help="flight case (default trim-3hz)")
    p.add_argument("--vehicle", metavar="PATH", help="vehicle file")
    config_option(p, "aero_model")
    config_option(p, "duration_s", dest="duration",
                   help="flight duration", help_default="default: the case's")
    p.add_argument("--out", metavar="DIR", default="out/inertia", help="plot directory (default out/inertia)")
    p.add_argument("--json", metavar="PATH", help="write the results as JSON")


def run(args: argparse.Namespace) -> int:
    from fwuav_mj.outputs import check_outputs
    from fwuav_mj.sim.config import FlightConfig
    from fwuav_mj.studies.inertia import fly_both, inertia_over_cycle, plots
    from fwuav_mj.vehicle import load_vehicle

    check_outputs([vehicle_input(args)], files={"--json": args.json}, dirs={"--out": args.out})

    vehicle = load_vehicle(args.vehicle).for_model(args.aero_model or "thesis")
    cfg = FlightConfig.from_case(vehicle, args.case)
    cycle = inertia_over_cycle(vehicle, cfg.freq_hz)
    flights = fly_both(vehicle, args.case, args.duration)
    summaries = {mode: res.summary.to_dict() for mode, res in flights.items()}
    v = cycle["inertia_variation_percent"]
    fit = cycle["cg_shift_fit"]
    print(f"inertia over a flap cycle at {cfg.freq_hz:g} Hz: (max - min) / mean = "
          f"xx {v['xx']:.1f} %, yy {v['yy']:.1f} %, zz {v['zz']:.1f} %")
    print(f"CG height vs phi_w: {fit['slope_cm_per_deg']:.4f} cm/deg, offset {fit['offset_cm']:.3f} cm "
          f"(thesis eq 5.7: {vehicle.rigid.cg_shift_slope_cm_per_deg} cm/deg, {vehicle.rigid.cg_shift_offset_cm} cm)")
    print(f"\n{args.case:<24} {'multibody':>10} {'rigid':>10} {'rigid-mb':>10}")
    for k in KEYS:
        a, b = summaries["multibody"].get(k), summaries["rigid"].get(k)
        d = None if a is None or b is None else b - a
        f = lambda x: "n/a" if x is None else f"{x:.3f}"
        print(f"{k:<24} {f(a):>10} {f(b):>10} {f(d):>10}")
    paths = plots(cycle, flights, vehicle, args.out)
    print(f"\nwrote {len(paths)} plots in {args.out}")
    if args.json:
        write_json(args.json, dict(
            case=args.case, inertia_variation_percent=v, cg_shift_fit=fit,
            thesis_cg_line=[vehicle.rigid.cg_shift_slope_cm_per_deg, vehicle.rigid.cg_shift_offset_cm],
            modes=summaries,
            differences={k: (None if summaries["rigid"].get(k) is None or summaries["multibody"].get(k) is None
                             else summaries["rigid"][k] - summaries["multibody"][k]) for k in KEYS}))
    return 0
