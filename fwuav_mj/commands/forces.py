"""``fwuav forces``: wing forces with the body held fixed (thesis section 3.4)."""
from __future__ import annotations

import argparse

import numpy as np

from fwuav_mj.commands.common import bounded, config_option, vehicle_input, write_json

HELP = "wing forces over flap cycles at fixed airspeed, AoA and frequency (thesis 3.4)"
DESCRIPTION = """\
Evaluate the flapping wings with the body held at a fixed airspeed and angle of
attack (thesis section 3.4): the lifting line per strip (quasi-steady with
--aero thesis; with --aero unsteady its wake lag, stall and dynamic-stall states
integrated in time), added mass (eq 3.17) and wing inertia (eq 3.18). Prints
each cycle's mean lift, thrust and flapping power; writes forces.csv and PNG
plots matching thesis Figs 3.11-3.18.

Lift is the wing force normal to the flight direction, thrust the force along
it (wind axes), both wings, N. Power is the drive's flapping power, W.
Defaults are the thesis validation case (2.8 Hz, 7 m/s, 4 deg)."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", metavar="PATH", help="vehicle file (default: models/cleo11/cleo11.toml)")
    config_option(p, "freq_hz", dest="freq",
                   help="flapping frequency", help_default="default: the vehicle's 'forces' case")
    p.add_argument("--speed", type=bounded("speed", 0.0, 100.0, "m/s", low_open=True), metavar="MPS",
                   help="airspeed V, m/s (0 < V <= 100)")
    p.add_argument("--aoa", type=bounded("aoa", -30.0, 30.0, "deg"), metavar="DEG",
                   help="body angle of attack, deg (-30 ... 30)")
    p.add_argument("--cycles", type=bounded("cycles", 1, 1000, integer=True), metavar="N",
                   help="flap cycles to evaluate (1 ... 1000; default 1 for the thesis model, 4 for the unsteady "
                        "one, whose states start at rest and take a few cycles to become periodic)")
    config_option(p, "aero_model")
    config_option(p, "strips", dest="strips",
                   help="strips per wing", help_default="default: the vehicle file's")
    p.add_argument("--samples", type=bounded("samples", 20, 10000, integer=True), default=200, metavar="N",
                   help="time samples per cycle (default 200)")
    p.add_argument("--out", metavar="DIR", default="out/forces", help="directory for forces.csv and plots (default out/forces)")
    p.add_argument("--json", metavar="PATH", help="write the per-cycle means as JSON")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from aero.held_fixed import held_fixed_forces
    from fwuav_mj.errors import InputError
    from fwuav_mj.outputs import check_outputs
    from fwuav_mj.studies.reports import forces_plots, write_forces_csv
    from fwuav_mj.studies.validation import CYCLES
    from fwuav_mj.vehicle import load_vehicle
    from fwuav_mj.vehicle.aero_model import wing_pair

    check_outputs([vehicle_input(args)], files={"--json": args.json}, dirs={"--out": args.out})

    vehicle = load_vehicle(args.vehicle).for_model(args.aero_model or "thesis")
    case = vehicle.cases.get("forces")
    if case is None and None in (args.freq, args.speed, args.aoa):
        raise InputError("--freq, --speed, --aoa: required, the vehicle file has no [cases.forces] defaults")
    freq = args.freq if args.freq is not None else case.freq_hz
    speed = args.speed if args.speed is not None else case.speed_mps
    aoa = args.aoa if args.aoa is not None else case.aoa_deg
    wing = wing_pair(vehicle, freq, args.strips)
    n_cycles = args.cycles or CYCLES[vehicle.aero_model]
    res = held_fixed_forces(wing, speed, np.radians(aoa), n_cycles, args.samples)
    cycles = res.cycle_means()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_forces_csv(res, out / "forces.csv")
    pngs = [] if args.no_plots else forces_plots(res, out)
    print(f"held fixed: f = {freq:g} Hz, V = {speed:g} m/s, alpha = {aoa:g} deg, "
          f"{wing.n_per_wing} strips per wing, {n_cycles} cycle(s)")
    print(f"{'cycle':>5} {'lift N':>9} {'thrust N':>9} {'power W':>9}")
    for c in cycles:
        print(f"{c['cycle']:>5} {c['mean_lift_N']:9.4f} {c['mean_thrust_N']:9.4f} {c['mean_power_W']:9.4f}")
    weight = vehicle.total_mass_kg * vehicle.environment.gravity_mps2
    print(f"weight {weight:.3f} N; mean lift / weight = {cycles[-1]['mean_lift_N'] / weight:.3f}")
    extremes = res.section_extremes()
    print(f"sections: max |c_l| {extremes['max_section_cl']:.2f}, max |effective AoA| "
          f"{extremes['max_effective_aoa_deg']:.1f} deg ("
          + ("the thesis model has no stall)" if vehicle.aero_model == "thesis"
             else f"static c_l,max {vehicle.unsteady.cl_max:g})"))
    print(f"wrote {out / 'forces.csv'}" + (f" and {len(pngs)} plots in {out}" if pngs else ""))
    if args.json:
        write_json(args.json, dict(aero=vehicle.aero_model, freq_hz=freq, speed_mps=speed, aoa_deg=aoa,
                                   strips_per_wing=wing.n_per_wing, cycles=cycles, **extremes))
    return 0
