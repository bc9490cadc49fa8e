"""``fwuav sweep``: periodic trims over flap frequency, in parallel."""
from __future__ import annotations

import argparse
import os

from fwuav_mj.commands.common import bounded, config_option, threads_option, vehicle_input

HELP = "trim sweep over flap frequency (tail setting, initial speed): CSV table and trim-map PNG"
DESCRIPTION = """\
Trim the vehicle (fwuav trim) at every flap frequency of --freqs (and every
--tail-pitch and --speed given), each point in its own process: a local
process pool by default (--workers, default the core count), or a Dask
distributed cluster (--scheduler ADDRESS, or --dask for a local one; needs
pip install 'fwuav-mj[cluster]'); each trim's finite-difference Jacobian on
--threads threads of its process. Results do not depend on how they ran.
Writes a CSV row per point and a trim map (V, pitch, climb rate, power and
the largest Floquet multiplier against frequency)."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    config_option(p, "freq_hz", dest="freqs", option="--freqs", nargs="+", default=[2.5, 3.0, 3.5, 4.0, 4.5, 5.0],
                  help="flap frequencies", help_default="default 2.5 ... 5")
    config_option(p, "tail_pitch_deg", dest="tail_pitch", nargs="+", help="tail settings (default the vehicle file's)")
    config_option(p, "speed_mps", dest="speed", nargs="+", help="initial guesses of V (default the thesis' 6 m/s)")
    p.add_argument("--vehicle", metavar="PATH", help="vehicle file")
    config_option(p, "inertia", default="multibody")
    config_option(p, "aero_model")
    p.add_argument("--workers", type=bounded("workers", 1, 256, integer=True), default=os.cpu_count() or 1,
                   metavar="N", help="parallel processes (default the core count)")
    threads_option(p, "threads of each trim's Jacobian", default=1)
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address, e.g. tcp://host:8786")
    p.add_argument("--dask", action="store_true", help="run on a local Dask cluster of --workers processes")
    p.add_argument("--csv", metavar="PATH", default="out/sweep/sweep.csv", help="CSV table (default out/sweep/sweep.csv)")
    p.add_argument("--plot", metavar="PATH", help="trim-map PNG (default beside the CSV)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from fwuav_mj.outputs import check_output_file
    from fwuav_mj.studies.sweep import run_sweep, sweep_points, trim_map, write_csv

    check_output_file(args.csv, "--csv", [vehicle_input(args)])
    check_output_file(args.plot or Path(args.csv).with_suffix(".png"), "--plot", [vehicle_input(args), args.csv])
    points = sweep_points(args.freqs, args.tail_pitch or [None], args.speed or [None])
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=len(points), desc="sweep", unit="trim", file=sys.stderr)
    rows = run_sweep(points, args.vehicle, args.inertia, aero_model=args.aero_model or "thesis",
                     workers=args.workers, threads=args.threads, scheduler=args.scheduler,
                     local_dask=args.dask, progress=(lambda done, total: bar.update(done - bar.n)) if bar else None)
    if bar:
        bar.close()
    csv_path = write_csv(rows, args.csv)
    plot = trim_map(rows, args.plot or Path(args.csv).with_suffix(".png"))
    print(f"{'f Hz':>5} {'tail':>6} {'V m/s':>7} {'pitch':>7} {'climb':>7} {'power W':>8} {'stable':>7}")
    for r in rows:
        if not r.get("converged"):
            print(f"{r['freq_hz']:>5g} {'':>6} not converged {r.get('error', '')}")
            continue
        tail = "" if r.get("tail_pitch_deg") is None else f"{r['tail_pitch_deg']:g}"
        print(f"{r['freq_hz']:>5g} {tail:>6} {r['mean_airspeed_mps']:7.3f} {r['mean_pitch_deg']:7.2f} "
              f"{r['mean_climb_rate_mps']:7.3f} {r['mean_power_W']:8.2f} {_verdict(r['stable']):>7}")
    print(f"wrote {csv_path} and {plot}")
    return 0 if all(r.get("converged") for r in rows) else 1


def _verdict(stable: bool | None) -> str:
    return "n/a" if stable is None else str(stable)
