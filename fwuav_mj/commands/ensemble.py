"""``fwuav ensemble``: a case flown with its estimated parameters drawn inside their bounds."""
from __future__ import annotations

import argparse

from fwuav_mj.commands.common import bounded, config_option, threads_option, vehicle_input, write_json

HELP = "ensemble: fly a case n times with estimated parameters drawn inside their bounds; percentile bands"
DESCRIPTION = """\
Fly --case n times, each time with the varied parameters drawn uniformly
inside their vehicle-file bounds (--vary section.key ..., or
--vary-estimates: every bounded parameter whose source is an estimate, of
the sections the aerodynamic model uses), seeded (--seed: the same seed, the
same flights), on --threads threads (MuJoCo steps the flights natively, in
parallel) of --workers processes each, or on a Dask cluster (--scheduler
ADDRESS, or --dask for a local one of --workers processes; needs pip
install 'fwuav-mj[cluster]'), a task per chunk of members on --threads
threads of its worker. Prints, for the mean airspeed
(m/s), pitch, AoA and tail angle (deg) and climb rate (m/s) over the last
5 flap cycles, the 5/50/95 percentiles beside the nominal flight, and the
parameters each depends on most (Spearman rank correlation). Writes a plot
(--plot), a CSV row per member (--csv) and the statistics as JSON (--json)."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--case", default="trim-3hz", metavar="NAME", help="flight case of the vehicle file (default trim-3hz)")
    p.add_argument("--vehicle", metavar="PATH", help="vehicle file (default models/cleo11/cleo11.toml)")
    p.add_argument("--n", type=bounded("n", 1, 100000, integer=True), default=200, metavar="N",
                   help="members, [1, 100000] (default 200)")
    p.add_argument("--vary", nargs="+", metavar="PARAM", help="parameters to vary (section.key, with bounds)")
    p.add_argument("--vary-estimates", action="store_true", help="vary every bounded estimated parameter")
    config_option(p, "seed", help="seed of the parameter draws (the same seed, the same members)")
    config_option(p, "aero_model")
    config_option(p, "duration_s", help_default="default the case's")
    threads_option(p, "flights at once on threads of a process")
    p.add_argument("--workers", type=bounded("workers", 1, 256, integer=True), default=1,
                   metavar="N", help="processes, each with --threads threads, [1, 256] (default 1)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address, e.g. tcp://host:8786")
    p.add_argument("--dask", action="store_true", help="run on a local Dask cluster of --workers processes")
    p.add_argument("--plot", metavar="PATH", default="out/ensemble/ensemble.png",
                   help="PNG of the bands and rank correlations (default out/ensemble/ensemble.png)")
    p.add_argument("--csv", metavar="PATH", help="CSV row per member")
    p.add_argument("--json", metavar="PATH", help="the statistics as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    import sys

    from fwuav_mj.errors import InputError
    from fwuav_mj.outputs import check_output_file
    from fwuav_mj.studies.ensemble import OUTPUTS, estimate_names, plot, run_ensemble, write_csv
    from fwuav_mj.vehicle import load_vehicle

    if bool(args.vary) == bool(args.vary_estimates):
        raise InputError("vary: give either --vary PARAM ... or --vary-estimates")
    inputs = [vehicle_input(args)]
    for option, path in (("--plot", args.plot), ("--csv", args.csv), ("--json", args.json)):
        if path:
            check_output_file(path, option, inputs)
    aero = args.aero_model or "thesis"
    vehicle = load_vehicle(args.vehicle)
    if args.case not in vehicle.cases or args.case == "forces":
        raise InputError(f"case: unknown flight case {args.case!r}")
    names = estimate_names(vehicle.for_model(aero), aero) if args.vary_estimates else args.vary
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=args.n + 1, desc="ensemble", unit="flight", file=sys.stderr)
    res = run_ensemble(vehicle, args.case, args.n, names, seed=args.seed or 0, workers=args.workers,
                       threads=args.threads, scheduler=args.scheduler, local_dask=args.dask,
                       aero_model=aero, duration_s=args.duration_s,
                       progress=(lambda done, total: bar.update(done - bar.n)) if bar else None)
    if bar:
        bar.close()
    d = res.to_dict()
    print(f"{args.case}, {aero} aerodynamics: {d['flown']} of {d['members']} members flew "
          f"({', '.join(f'{k} {v}' for k, v in d['statuses'].items())}); {len(res.names)} parameters uniform "
          f"within bounds on physical vehicles ({d['acceptance']:.0%} of draws accepted), seed {res.seed}")
    print(f"{'output':22} {'nominal':>9} {'5 %':>9} {'50 %':>9} {'95 %':>9}   depends most on (rank correlation)")
    for k in OUTPUTS:
        p = res.percentiles[k]
        nominal = res.nominal.get(k)
        top = ", ".join(f"{n} {r:+.2f}" for n, r in list(res.rank_correlation[k].items())[:3])
        cells = " ".join(f"{v:9.3f}" for v in p) if p else f"{'n/a':>29}"
        print(f"{k:22} {nominal if nominal is not None else float('nan'):9.3f} {cells}   {top}")
    outputs = [plot(res, args.plot)]
    if args.csv:
        outputs.append(write_csv(res, args.csv))
    if args.json:
        write_json(args.json, d)
        outputs.append(args.json)
    print("wrote " + ", ".join(map(str, outputs)))
    return 0 if d["flown"] > 0 else 1
