"""``fwuav bench``: speed of the aero callback and of a whole run."""
from __future__ import annotations

import argparse

from fwuav_mj.commands.common import bounded, config_option, vehicle_input, write_json

HELP = "benchmark: MuJoCo step time with and without aero, and the real-time factor"
DESCRIPTION = """\
Times, in one run on the same model at the same dt: one MuJoCo step with
ctrl held and no callback (bare_step_us) and with the native aero callbacks
(aero_step_us), their ratio (aero_step_ratio); the same step with the flap
servos driven from Python every step, without and with aero
(aero_off_step_us, aero_on_step_us) and their ratio
(driven_aero_step_ratio); the real-time factor of a whole trim-3hz run
(simulated s per wall s), its wall time per step (flight_step_us) over the
bare step (flight_overhead_ratio); and batch_speedup: 16 whole trim-3hz
flights on as many threads as there are cores against one thread (the
results must be identical). Each line shows its target for the
aerodynamic model timed (docs/performance.md lists them). Times
in microseconds: the best of 10 blocks each, the kinds alternating. --log
adds the logging overhead: over 9 alternating runs without and with the
MCAP log (whole trim-3hz runs, the logger's start and the wait for the
file's end included), the median of (logged / plain - 1)."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", metavar="PATH", help="vehicle file (default models/cleo11/cleo11.toml)")
    config_option(p, "dt_s", dest="dt", default=1e-3,
                   help="MuJoCo timestep")
    p.add_argument("--steps", type=bounded("steps", 100, 10 ** 7, integer=True), default=2000, metavar="N",
                   help="steps per timing block (default 2000)")
    config_option(p, "aero_model")
    config_option(p, "inertia", default="multibody",
                   help="model to time")
    p.add_argument("--log", action="store_true",
                   help="also time the trim-3hz run with its MCAP log: logging_overhead_fraction")
    p.add_argument("--memory", action="store_true",
                   help="also measure the peak memory of a 600 s flight against a 20 s one, each in its own "
                        "process (memory_growth_ratio; about 20 s)")
    p.add_argument("--json", metavar="PATH", help="write the results as JSON")


def run(args: argparse.Namespace) -> int:
    import sys
    import tempfile

    from fwuav_mj.outputs import check_output_file
    from fwuav_mj.studies.bench import BenchError, run_bench, target_text
    from fwuav_mj.vehicle import load_vehicle

    if args.json:
        check_output_file(args.json, "--json", [vehicle_input(args)])
    vehicle = load_vehicle(args.vehicle).for_model(args.aero_model or "thesis")
    with tempfile.TemporaryDirectory(prefix="fwuav-bench-") as tmp:
        try:
            res = run_bench(vehicle, dt_s=args.dt, steps=args.steps, log_dir=tmp if args.log else None,
                            inertia=args.inertia, batch=True)
        except BenchError as exc:
            print(f"fwuav bench: no timing: {exc}", file=sys.stderr)
            return 1
    print(f"MuJoCo {res['mujoco_version']}, {res['inertia']} model, {res['aero']} aerodynamics, dt {res['dt_s']:g} s, "
          f"{res['strips_per_wing']} strips per wing")
    print(f"bare step            {res['bare_step_us']:8.2f} us   (mj_step, ctrl held, no callback)")
    print(f"step with aero       {res['aero_step_us']:8.2f} us   (native callbacks)")
    model = res["aero"]
    print(f"aero_step_ratio      {res['aero_step_ratio']:8.2f}   ({target_text('aero_step_ratio', model)})")
    print(f"step, servos driven  {res['aero_off_step_us']:8.2f} us aero off, {res['aero_on_step_us']:.2f} us aero on")
    print(f"driven_aero_step_ratio {res['driven_aero_step_ratio']:6.2f}   "
          f"({target_text('driven_aero_step_ratio', model)})")
    print(f"aero kernel call     {res['aero_kernel_call_us']:8.2f} us")
    if "lifting_line_iterations_mean" in res:
        print(f"lifting-line iter.   {res['lifting_line_iterations_mean']:8.2f}   per evaluation (max "
              f"{res['lifting_line_iterations_max']}, tolerance |dc_l| <= {res['lifting_line_tolerance']:g})")
    print(f"realtime_factor      {res['realtime_factor']:8.1f}   (trim-3hz, {target_text('realtime_factor', model)})")
    print(f"flight step          {res['flight_step_us']:8.2f} us   (a whole flight's wall time per step, recording "
          f"included)")
    print(f"flight_overhead_ratio {res['flight_overhead_ratio']:7.2f}   ({target_text('flight_overhead_ratio', model)})")
    print(f"batch_speedup        {res['batch_speedup']:8.2f}   ({res['batch_flights']} flights: "
          f"{res['batch_serial_s']:.2f} s on 1 thread, {res['batch_threaded_s']:.2f} s on {res['batch_threads']}; "
          f"results {'identical' if res['batch_identical'] else 'DIFFERENT'}; {target_text('batch_speedup', model)})")
    if "logging_overhead_fraction" in res:
        print(f"logging_overhead     {res['logging_overhead_fraction']:8.3f}   (run {res['run_wall_s']:.3f} s, "
              f"logged {res['logged_run_wall_s']:.3f} s; {target_text('logging_overhead_fraction', model)})")
        pairs = [b / a - 1.0 for a, b in zip(res["plain_runs_wall_s"], res["logged_runs_wall_s"])]
        print(f"  {len(pairs)} run pairs: logged / plain - 1 from {min(pairs):.3f} to {max(pairs):.3f}")
    if args.memory:
        from fwuav_mj.studies.bench import memory_growth
        res.update(memory_growth())
        print(f"memory_growth_ratio  {res['memory_growth_ratio']:8.2f}   (peak RSS {res['long_peak_rss_mib']:.0f} MiB "
              f"for {res['long_flight_s']:g} s against {res['short_peak_rss_mib']:.0f} MiB for "
              f"{res['short_flight_s']:g} s; {target_text('memory_growth_ratio', model)})")
    if args.json:
        write_json(args.json, res)
    return 0
