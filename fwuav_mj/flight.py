"""The library call for a free flight: fly a case, optionally log it.

``fwuav_mj.fly(case="trim-3hz", duration_s=2)`` does what ``fwuav fly``
does: build the model from the vehicle file, fly it headless, and write the
MCAP log (docs/logs.md) if asked, ending the file with the run's status also
when the run fails or is interrupted. The command line is a thin layer over
this module.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from fwuav_mj.errors import InputError
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.result import FlightResult
from fwuav_mj.sim.simulation import Simulation
from fwuav_mj.vehicle import Vehicle, default_vehicle_path, load_vehicle

DEFAULT_CASE = "trim-3hz"


@dataclass(frozen=True)
class LogOptions:
    """Where and how densely a flight is logged.

    path: the MCAP file (None: ``logs/<case>-<UTC time>.mcap`` under the
    working directory). rate_hz: /state, /wings, /tail and /control, Hz;
    strip_rate_hz: /wings/strips, Hz; tf_rate_hz: /tf (3D view), Hz (each
    rounded to a whole number of steps). extra_config: stored in the log's
    run_start metadata (the command line puts its options there).
    overwrite: replace an existing file at ``path`` (else it is refused).
    """
    path: str | Path | None = None
    rate_hz: float = 500.0
    strip_rate_hz: float = 100.0
    tf_rate_hz: float = 60.0
    extra_config: dict = field(default_factory=dict)
    overwrite: bool = False


def _log_options(log: bool | str | Path | LogOptions | None) -> LogOptions | None:
    if log is None or log is False:
        return None
    if log is True:
        return LogOptions()
    if isinstance(log, LogOptions):
        return log
    if isinstance(log, (str, Path)):
        return LogOptions(path=log)
    raise InputError(f"log: expected None, True, a path or LogOptions, got {type(log).__name__}")


def fly(case: str = DEFAULT_CASE, vehicle: str | Path | Vehicle | None = None,
        log: bool | str | Path | LogOptions | None = None, progress: bool | None = False,
        memory_budget_gib: float | None = None, **overrides: object) -> FlightResult:
    """Fly a case of the vehicle file headless and return its FlightResult.

    case: a flight case of the vehicle file (``tailless``, ``trim-3hz``,
    ``climb-3.5hz``, ``freeflight-4.7hz`` for Cleo 1.1). vehicle: a vehicle
    file path or a loaded Vehicle (default: the shipped Cleo 1.1). log: None
    (no log), True (the default path), a path, or LogOptions. progress: a
    progress bar on stderr (None: when stderr is a terminal).
    memory_budget_gib: refuse a run that would need more memory (default:
    half of the available memory, fwuav_mj.sim.memory). overrides:
    FlightConfig fields, SI units and degrees as named (``freq_hz``,
    ``speed_mps``, ``aoa_deg``, ``duration_s``, ``dt_s``, ``inertia``,
    ``integrator``, ...); bad values raise InputError naming the field.

    The result's ``summary`` is a FlightSummary; ``log_path`` is the log's
    file and ``log_error`` says why the log could not be finished (None if
    it was, or if there was no log).
    """
    options = _log_options(log)
    if options is not None and options.path is not None:
        from fwuav_mj.outputs import check_output_file
        source = vehicle.path if isinstance(vehicle, Vehicle) else (vehicle or default_vehicle_path())
        check_output_file(options.path, "log", inputs=[source], overwrite=options.overwrite)
    if options is not None:
        from fwuav_mj.logs.sink import prestart
        prestart()   # the writer process starts while the model is built
    if not isinstance(vehicle, Vehicle):
        vehicle = load_vehicle(vehicle)
    sim = _simulation(vehicle, FlightConfig.from_case(vehicle, case, **overrides))
    if memory_budget_gib is not None:
        sim.memory_budget_bytes = int(memory_budget_gib * 1024 ** 3)
    return fly_simulation(sim, options, progress)


def _simulation(vehicle: Vehicle, config: FlightConfig) -> Simulation:
    """The Simulation of a config, with its autopilot's design if it flies one."""
    design = None
    if config.autopilot:   # its gains from the trim at the flight's flap frequency (a few seconds)
        from fwuav_mj.studies.autopilot_design import design_autopilot
        design = design_autopilot(vehicle, config)
    return Simulation(vehicle, config, autopilot=design)


def _fly_config(vehicle: Vehicle, config: FlightConfig) -> FlightResult:
    return _simulation(vehicle, config).run(progress=False)


def fly_many(configs: Sequence[FlightConfig], vehicle: str | Path | Vehicle | Sequence[Vehicle] | None = None,
             threads: int = 1, progress: Callable[[int, int], object] | None = None) -> list[FlightResult]:
    """Fly each FlightConfig (no logs) and return their FlightResults in order.

    vehicle: one vehicle (a path, a loaded Vehicle, None for Cleo 1.1) for
    all, or one loaded Vehicle per config (an ensemble's). threads: flights
    at once on that many threads of this process. MuJoCo steps them in
    native code with the GIL released (fwuav_mj.sim.flight_loop), so they
    run in parallel; building each model is Python and runs one at a time.
    The results are the same for any number of threads (each flight's
    arithmetic is its own). progress(done, total) as flights finish.
    """
    from fwuav_mj.studies.parallel import MAX_THREADS, thread_map
    if isinstance(threads, bool) or not isinstance(threads, int) or not 1 <= threads <= MAX_THREADS:
        raise InputError(f"threads: a whole number in [1, {MAX_THREADS}], got {threads!r}")
    if isinstance(vehicle, Sequence) and not isinstance(vehicle, str):
        vehicles = list(vehicle)
        if len(vehicles) != len(configs):
            raise InputError(f"vehicle: one per config ({len(configs)}), got {len(vehicles)}")
    else:
        one = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
        vehicles = [one] * len(configs)
    return thread_map(_fly_config, list(zip(vehicles, configs)), threads, progress)


def fly_simulation(sim: Simulation, log: LogOptions | None = None, progress: bool | None = False) -> FlightResult:
    """Fly a built Simulation from its current state, logging it if ``log``
    is given (see fly). A run that raises still ends its log, with status
    'error' and the exception's message, before the exception propagates."""
    if log is None:
        return sim.run(progress=progress)
    from fwuav_mj.logs.sink import LogWriteError
    from fwuav_mj.logs.writer import FlightLogger

    # Memory first: a refused run leaves no log file behind.
    sim.check_memory(FlightLogger.memory_for(sim, log.strip_rate_hz))
    logger = FlightLogger(sim, log.path, rate_hz=log.rate_hz, strip_rate_hz=log.strip_rate_hz,
                          rate_3d_hz=log.tf_rate_hz, extra_config=log.extra_config, overwrite=log.overwrite)
    try:
        result = sim.run(progress=progress, observer=logger)
    except BaseException as exc:
        try:
            logger.abort(f"run failed: {type(exc).__name__}: {exc}")
        except LogWriteError as log_exc:   # the run's own error is the one raised
            exc.add_note(str(log_exc))
        raise
    result.log_path = logger.path
    try:
        logger.finish(result)
    except LogWriteError as exc:
        result.log_error = str(exc)
    return result
