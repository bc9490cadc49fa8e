"""Speed measurements, all in one run on one model (``fwuav bench``).

bare_step_us / aero_step_us: mean wall time of one MuJoCo step of the same
model at the same dt, ctrl held, stepped by mj_step(m, d, nstep) with no
callback and with the native aero callbacks (fwuav_mj.sim.native);
aero_step_ratio is their ratio. aero_off_step_us / aero_on_step_us: the same
with the flap servos' targets set from Python every step (a step of the
Python flight loop before native stepping), driven_aero_step_ratio their ratio. Best of ``repeats`` blocks
each, the four kinds alternating. With the unsteady model,
lifting_line_iterations_mean / _max: the nonlinear lifting line's iterations
per evaluation over a block of steps (a separate block, so that reading them
does not slow the timed ones). realtime_factor: simulated seconds per wall second of a whole
``fwuav fly --case trim-3hz`` run (recording and the result included, no
log; the best of FLIGHT_REPEATS); flight_step_us its wall time per step and
flight_overhead_ratio that over bare_step_us.
batch_speedup: the wall time of BATCH_FLIGHTS whole flights of the case
flown by fwuav_mj.fly_many on one thread against on as many threads as the
machine has cores (batch_identical: their results equal bit for bit).
TARGETS: each measure's target, per aerodynamic model (docs/performance.md).
"""
from __future__ import annotations

import dataclasses
import os
import sys
import time
from pathlib import Path
from statistics import median

import mujoco

from fwuav_mj.flight import fly_simulation
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.result import STATUS_OK
from fwuav_mj.sim.simulation import Simulation
from fwuav_mj.vehicle import Vehicle

# The speed targets: measure -> (comparison, {aerodynamic model: value}); a
# model without a value has no target for that measure (the unsteady model's
# flight is bounded by its own aero step).
TARGETS = {
    "aero_step_ratio": ("<=", {"thesis": 1.8, "unsteady": 3.5}),
    "driven_aero_step_ratio": ("<=", {"thesis": 3.0, "unsteady": 3.5}),
    "realtime_factor": (">=", {"thesis": 10.0, "unsteady": 10.0}),
    "flight_overhead_ratio": ("<=", {"thesis": 2.5}),
    "batch_speedup": (">=", {"thesis": 1.8, "unsteady": 1.8}),
    "logging_overhead_fraction": ("<=", {"thesis": 0.15, "unsteady": 0.15}),
    "memory_growth_ratio": ("<=", {"thesis": 1.5, "unsteady": 1.5}),
}


def target_text(measure: str, aero_model: str) -> str:
    """'target <= 1.8' for a measure and model, or 'no target' (TARGETS)."""
    op, values = TARGETS[measure]
    value = values.get(aero_model)
    return "no target" if value is None else f"target {op} {value:g}"


def _block_us(sim: Simulation, steps: int, with_aero: bool, driven: bool = True) -> float:
    """Mean wall time of one step over a block of ``steps`` steps from the
    initial state; driven: the servo targets set from Python each step (else
    ctrl held and MuJoCo steps the block in one call)."""
    m, d = sim.model, sim.data
    sim.reset()
    if with_aero:
        sim.callback.install()
    try:
        t0 = time.perf_counter()
        if driven:
            for _ in range(steps):
                sim.set_controls(d.time)   # flap servos (multibody) or posed wings (rigid)
                mujoco.mj_step(m, d)
        else:
            mujoco.mj_step(m, d, steps)
        return (time.perf_counter() - t0) / steps * 1e6
    finally:
        if with_aero:
            sim.callback.remove()


def lifting_line_iterations(sim: Simulation, steps: int) -> dict:
    """Mean and largest lifting-line iterations per evaluation over ``steps``
    steps from the initial state (unsteady model)."""
    from fwuav_mj.sim import layout as L
    m, d = sim.model, sim.data
    sim.reset()
    counts = []
    with sim.callback:
        for _ in range(steps):
            sim.set_controls(d.time)
            mujoco.mj_step(m, d)
            counts.append(sim.callback.scalars[L.C_LL_ITER])
    return dict(lifting_line_iterations_mean=float(sum(counts) / len(counts)),
                lifting_line_iterations_max=int(max(counts)),
                lifting_line_tolerance=float(sim.vehicle.unsteady.lifting_line_tolerance))


STEP_KINDS = {"bare_step_us": (False, False), "aero_step_us": (True, False),
              "aero_off_step_us": (False, True), "aero_on_step_us": (True, True)}   # (with_aero, driven)


def _stepping_us(sim: Simulation, steps: int, repeats: int) -> dict:
    """Best block time (us a step) of each STEP_KINDS. The blocks alternate,
    so that a slow spell of the machine (this VM's speed wanders by +-30 %)
    falls on all alike."""
    best = dict.fromkeys(STEP_KINDS, float("inf"))
    for _ in range(repeats):
        for key, (with_aero, driven) in STEP_KINDS.items():
            best[key] = min(best[key], _block_us(sim, steps, with_aero, driven))
    return best


# Peak resident memory of a flight in its own process, KiB (a fresh helper
# process, so that RUSAGE_CHILDREN's maximum is this flight's alone).
_PEAK_RSS = """
import resource, subprocess, sys
r = subprocess.run([sys.executable, "-m", "fwuav_mj.cli", "fly", *sys.argv[1:]], stdout=subprocess.DEVNULL)
print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
"""


def peak_rss_mib(fly_args: list[str]) -> float:
    """Peak resident memory of ``fwuav fly *fly_args`` in a process of its own, MiB."""
    import subprocess
    out = subprocess.run([sys.executable, "-c", _PEAK_RSS, *fly_args], capture_output=True, text=True, check=True)
    rc, kib = out.stdout.split()
    if int(rc) != 0:
        raise BenchError(f"fwuav fly {' '.join(fly_args)} exited {rc}")
    return int(kib) / 1024.0


def memory_growth(short_s: float = 20.0, long_s: float = 600.0) -> dict:
    """Peak memory of a long flight against a short one (flapping in place:
    no gravity, no airspeed, so that it lasts). Long runs record in bounded
    segments, so the ratio stays near 1 (target <= 1.5)."""
    args = ["--no-gravity", "--speed", "0", "--no-log", "--quiet", "--duration"]
    short, long_ = peak_rss_mib([*args, f"{short_s:g}"]), peak_rss_mib([*args, f"{long_s:g}"])
    return dict(short_flight_s=short_s, long_flight_s=long_s, short_peak_rss_mib=short, long_peak_rss_mib=long_,
                memory_growth_ratio=long_ / short)


class BenchError(RuntimeError):
    """The benchmark's flight did not complete, so its times mean nothing."""


def overhead_fraction(plain_s: list[float], logged_s: list[float]) -> float:
    """Median over run pairs of (logged / plain - 1): a slow drift of the
    machine's speed affects both runs of a pair alike, so it does not bias
    the median."""
    if len(plain_s) != len(logged_s) or not plain_s:
        raise ValueError("overhead_fraction: need as many logged as plain runs, at least one")
    return median(b / a - 1.0 for a, b in zip(plain_s, logged_s))


def logging_overhead(sim: Simulation, log_dir: str | Path, pairs: int = 9) -> dict:
    """Wall time of the whole run with its MCAP log against without.

    Both go through fwuav_mj.flight.fly_simulation and compute the run's
    summary, as ``fwuav fly`` does (the logger writes it into the file, so
    a logged run computes it inside fly_simulation, a plain one after);
    the logged time counts everything logging adds: the logger's start
    (metadata, attachments), the run, and waiting for the writer to finish
    the file. Runs alternate plain / logged (overhead_fraction).
    """
    from fwuav_mj.flight import LogOptions, fly_simulation
    from fwuav_mj.logs.sink import prestart

    prestart()   # as fwuav fly does, before the model is built
    plain, logged = [], []
    bar = None
    if sys.stderr.isatty():
        from tqdm import tqdm
        bar = tqdm(total=pairs, desc="logging overhead", unit="pair", leave=False, file=sys.stderr)
    for k in range(pairs):
        for runs, log in ((plain, None), (logged, LogOptions(path=Path(log_dir) / f"bench-{k}.mcap"))):
            sim.reset()
            t0 = time.perf_counter()
            _ = fly_simulation(sim, log).summary   # fwuav fly prints it; the logger also writes it (both pay once)
            runs.append(time.perf_counter() - t0)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return dict(run_wall_s=median(plain), logged_run_wall_s=median(logged),
                logging_overhead_fraction=overhead_fraction(plain, logged),
                plain_runs_wall_s=plain, logged_runs_wall_s=logged)


BATCH_FLIGHTS = 16
BATCH_REPEATS = 5         # best of this many runs of each leg
FLIGHT_REPEATS = 5


def batch_speedup(vehicle: Vehicle, config: FlightConfig, threads: int | None = None,
                  flights: int = BATCH_FLIGHTS, repeats: int = BATCH_REPEATS) -> dict:
    """fly_many of ``flights`` flights of config (initial airspeeds 1 cm/s
    apart, so that no two are alike) on 1 thread and on ``threads`` (default:
    the cores), best of ``repeats`` each, alternating; and whether both gave
    the same results. Only a digest of each result's rows is kept between
    runs: the memory a batch used is free for the next, since first touches
    of fresh memory are slow and uneven on a virtual machine."""
    import hashlib

    from fwuav_mj.flight import fly_many
    threads = threads or os.cpu_count() or 1
    configs = [dataclasses.replace(config, speed_mps=config.speed_mps + 0.01 * k) for k in range(flights)]
    best, digests = {1: float("inf"), threads: float("inf")}, {}
    for _ in range(repeats):
        for n in (1, threads):
            t0 = time.perf_counter()
            results = fly_many(configs, vehicle, threads=n)
            best[n] = min(best[n], time.perf_counter() - t0)
            digests[n] = [hashlib.sha256(r.raw.tobytes()).hexdigest() for r in results]
            del results
    return dict(batch_flights=flights, batch_threads=threads, batch_serial_s=best[1], batch_threaded_s=best[threads],
                batch_speedup=best[1] / best[threads], batch_identical=digests[1] == digests[threads])


def run_bench(vehicle: Vehicle, case: str = "trim-3hz", dt_s: float = 1e-3, steps: int = 2000, repeats: int = 10,
              log_dir: str | Path | None = None, inertia: str = "multibody", batch: bool = False) -> dict:
    """Every speed measurement of the module docstring, in one run on one
    model; batch_speedup (about 15 s) only with ``batch``."""
    cfg = FlightConfig.from_case(vehicle, case, dt_s=dt_s, inertia=inertia)
    sim = Simulation(vehicle, cfg)
    warm = sim.run(progress=False)          # warm-up: numba compilation and caches
    if warm.status != STATUS_OK:   # timing a diverged model would measure nothing
        raise BenchError(f"the {case} run at dt {dt_s:g} s ended '{warm.status}': {warm.message}")
    times = _stepping_us(sim, steps, repeats)
    wall = float("inf")
    for _ in range(FLIGHT_REPEATS):      # best of a few whole flights, as the step blocks
        sim.reset()
        t0 = time.perf_counter()
        res = fly_simulation(sim)
        wall = min(wall, time.perf_counter() - t0)
    sim.reset()
    kernel_t0 = time.perf_counter()
    for _ in range(steps):
        sim.callback.compute()
    kernel = (time.perf_counter() - kernel_t0) / steps * 1e6
    out = dict(case=case, inertia=inertia, aero=cfg.aero_model.value, dt_s=dt_s, strips_per_wing=sim.wing.n_per_wing,
               **times, aero_step_ratio=times["aero_step_us"] / times["bare_step_us"],
               driven_aero_step_ratio=times["aero_on_step_us"] / times["aero_off_step_us"],
               aero_kernel_call_us=kernel,
               realtime_factor=cfg.duration_s / wall, run_wall_s=wall, run_status=res.status,
               flight_step_us=wall / sim.steps() * 1e6,
               flight_overhead_ratio=wall / sim.steps() * 1e6 / times["bare_step_us"],
               mujoco_version=mujoco.__version__)
    if sim.callback.unsteady:
        out.update(lifting_line_iterations(sim, steps))
    if batch:
        out.update(batch_speedup(vehicle, cfg))
    if log_dir is not None:
        out.update(logging_overhead(sim, log_dir))
    return out
