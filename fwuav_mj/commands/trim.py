"""``fwuav trim``: periodic trim and Floquet stability at a flap frequency."""
from __future__ import annotations

import argparse

from fwuav_mj.commands.common import config_option, threads_option, vehicle_input, write_json

SHOWN_LAG_MODES = 4   # the slowest aerodynamic lag modes printed (the unsteady model has 3 x 2N)
HELP = "periodic trim (shooting over one flap cycle) and Floquet multipliers"
DESCRIPTION = """\
Find the periodic trim at a flap frequency: the state at the top of the
stroke (airspeed V, AoA alpha, pitch rate q, pitch theta; position and
altitude free) that the free-flight model returns to after one flap cycle,
by Newton's method from the thesis' initial conditions. Prints the cycle
means at the trim and the fixed-point residual.

How to read the Floquet multipliers: they are the eigenvalues of the
one-cycle map's Jacobian at the trim (the monodromy matrix). |mu| < 1 for all
means the trim is stable (a perturbation shrinks by |mu| every cycle); a
complex pair is an oscillation with period 2 pi T / arg(mu); the time
constant is -T / ln|mu| (T the flap period). The slow pair (|mu| near 1) is
the phugoid, exchanging speed and height over seconds; the fast pair is the
short period (pitch and AoA), damped within a cycle or two."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    config_option(p, "freq_hz", dest="freq", required=True)
    p.add_argument("--vehicle", metavar="PATH", help="vehicle file")
    config_option(p, "tail_pitch_deg", dest="tail_pitch")
    config_option(p, "speed_mps", dest="speed", help="initial guess of V (default the thesis' 6 m/s)")
    config_option(p, "inertia", default="multibody")
    config_option(p, "aero_model")
    config_option(p, "with_fin")
    p.add_argument("--longitudinal", action="store_true",
                   help="the longitudinal states only (V, alpha, q, theta), as the thesis; default: all states")
    threads_option(p, "the finite-difference Jacobian's cycles on N threads", note="the same trim for any N")
    p.add_argument("--json", metavar="PATH", help="write the result as JSON")


def run(args: argparse.Namespace) -> int:
    import math

    import numpy as np

    from fwuav_mj.outputs import check_output_file
    from fwuav_mj.studies.trim import find_trim
    from fwuav_mj.vehicle import load_vehicle

    if args.json:
        check_output_file(args.json, "--json", [vehicle_input(args)])

    vehicle = load_vehicle(args.vehicle).for_model(args.aero_model or "thesis")
    x0 = None
    if args.speed is not None:
        c = vehicle.cases["trim-3hz"]
        x0 = np.array([args.speed, math.radians(c.aoa_deg), 0.0, math.radians(c.aoa_deg)])
    res = find_trim(vehicle, args.freq, args.tail_pitch, args.inertia, x0=x0, lateral=not args.longitudinal,
                    with_fin=args.with_fin is not False, threads=args.threads)
    d = res.to_dict()
    print(f"trim at {args.freq:g} Hz ({args.inertia}): {'converged' if res.converged else 'NOT converged'} in "
          f"{res.iterations} Newton steps, residual {res.residual:.2e}")
    print(f"cycle means: V {d['mean_airspeed_mps']:.3f} m/s, pitch {d['mean_pitch_deg']:.2f} deg, AoA "
          f"{d['mean_aoa_deg']:.2f} deg, flight path {d['mean_flight_path_deg']:.2f} deg, climb "
          f"{d['mean_climb_rate_mps']:.3f} m/s, tail {d['mean_tail_angle_deg']:.2f} deg, power {d['mean_power_W']:.2f} W")
    verdict = {True: "stable", False: "UNSTABLE", None: "no verdict: the trim did not converge"}[res.stable]
    print(f"Floquet multipliers ({verdict}):")
    lag = [m for m in res.modes if m["label"] == "aero lag"]
    shown = [m for m in res.modes if m["label"] != "aero lag"] + lag[:SHOWN_LAG_MODES]
    for m in shown:
        mu = complex(*m["multiplier"])
        extra = f", period {m['period_s']:.2f} s" if m["period_s"] else ""
        tc = f"{m['time_constant_s']:.3f} s" if m["time_constant_s"] is not None else "n/a"
        print(f"  {m['label']:<18} mu = {mu.real:+.4f} {mu.imag:+.4f}j  |mu| {m['modulus']:.4f}  "
              f"time constant {tc}{extra}")
    if len(lag) > SHOWN_LAG_MODES:
        print(f"  ... and {len(lag) - SHOWN_LAG_MODES} faster aero lag modes (all in --json)")
    if args.json:
        write_json(args.json, d)
    return 0 if res.converged else 1
