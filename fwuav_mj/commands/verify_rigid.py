"""``fwuav verify-rigid``: the MuJoCo rigid model against an independent reference."""
from __future__ import annotations

import argparse

from fwuav_mj.commands.common import bounded, config_option, vehicle_input, write_json

HELP = "check the MuJoCo rigid model against an independent numpy RK4 of thesis eqs 4.1, 4.2, 4.8, 4.12"
DESCRIPTION = """\
Fly the case with the rigid (thesis) MuJoCo model and with an independent
fixed-step RK4 integration in numpy of thesis eqs 4.1, 4.2, 4.8 and 4.12
(same aero functions, NED frames, no MuJoCo), both RK4 at the same dt, and
report the largest deviations: max_rel_dev_airspeed, max_abs_dev_pitch_deg,
max_abs_dev_q_radps, and speed_ratio (reference wall time / MuJoCo wall time).
Targets over 2 s of trim-3hz: 1e-3, 0.05 deg, 0.01 rad/s."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--case", default="trim-3hz", metavar="NAME", help="flight case (default trim-3hz)")
    p.add_argument("--vehicle", metavar="PATH", help="vehicle file")
    p.add_argument("--duration", type=bounded("duration", 0.0, 600.0, "s", low_open=True), default=2.0,
                   metavar="S", help="simulated time, s (default 2)")
    config_option(p, "dt_s", dest="dt", default=1e-3,
                   help="timestep of both integrations")
    p.add_argument("--json", metavar="PATH", help="write the results as JSON")


def run(args: argparse.Namespace) -> int:
    from fwuav_mj.outputs import check_output_file
    from fwuav_mj.studies.verify_rigid import verify_rigid
    from fwuav_mj.vehicle import load_vehicle

    if args.json:
        check_output_file(args.json, "--json", [vehicle_input(args)])

    res = verify_rigid(load_vehicle(args.vehicle), args.case, args.duration, args.dt)
    print(f"{args.case}, {args.duration:g} s at dt {args.dt:g} s, both RK4")
    print(f"max_rel_dev_airspeed   {res['max_rel_dev_airspeed']:.3e}   (target < 1e-3)")
    print(f"max_attitude_dev_deg   {res['max_attitude_dev_deg']:.3e}   (target < 0.05; rotation angle)")
    print(f"max_abs_dev_pitch_deg  {res['max_abs_dev_pitch_deg']:.3e}   (Euler pitch; wraps past +-90 deg)")
    print(f"max_abs_dev_q_radps    {res['max_abs_dev_q_radps']:.3e}   (target < 0.01)")
    print(f"speed_ratio            {res['speed_ratio']:.1f}   (reference wall / MuJoCo wall)")
    if args.json:
        write_json(args.json, res)
    ok = (res["max_rel_dev_airspeed"] < 1e-3 and res["max_attitude_dev_deg"] < 0.05
          and res["max_abs_dev_q_radps"] < 0.01)
    return 0 if ok else 1
