"""How much memory a run needs, checked before anything is allocated.

A run records one row per step (fwuav_mj.sim.recorder.WIDTH float64) and its
FlightResult keeps a copy with the derived series; a logged run also keeps a
strip sample (N_STRIP_LOG x 2N float64) every strip period. Long runs record in
bounded segments, but many strips or a small budget can still exceed it, so
the estimate is compared with a budget
(by default half of the memory the system has available) and a run that
would exceed it is refused with a one-line InputError that names the size
and the options that set it, before a byte is reserved.
"""
from __future__ import annotations

import os

from fwuav_mj.errors import InputError
from fwuav_mj.sim.layout import N_STRIP_LOG
from fwuav_mj.sim.recorder import HISTORY_ROWS, SEGMENT_ROWS, WIDTH

DEFAULT_BUDGET_FRACTION = 0.5     # of the memory available when the run starts
BUDGET_ENV = "FWUAV_MEMORY_BUDGET_GIB"
# Bytes per recorded step: the recorder's row, the result's copy of it and
# about 30 derived float64 series (attitude, air data, rotations).
BYTES_PER_ROW = (2 * WIDTH + 30) * 8
GIB = 1024 ** 3


def available_bytes() -> int:
    """Memory the system can give without swapping (Linux MemAvailable), bytes."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 8 * GIB


def budget_bytes(budget_gib: float | None = None) -> int:
    """The budget: ``budget_gib`` if given, else $FWUAV_MEMORY_BUDGET_GIB, else
    DEFAULT_BUDGET_FRACTION of the available memory."""
    if budget_gib is None and os.environ.get(BUDGET_ENV):
        try:
            budget_gib = float(os.environ[BUDGET_ENV])
        except ValueError:
            raise InputError(f"{BUDGET_ENV}: expected a number of GiB, got {os.environ[BUDGET_ENV]!r}") from None
    if budget_gib is not None:
        return int(budget_gib * GIB)
    return int(DEFAULT_BUDGET_FRACTION * available_bytes())


def run_bytes(n_rows: int, strip_samples: int = 0, n_stations: int = 0, window_rows: int = 0) -> int:
    """Estimated memory of a run of ``n_rows`` recorded steps and
    ``strip_samples`` logged strip samples of ``n_stations`` stations, bytes.
    A long run records in segments (fwuav_mj.sim.recorder.SEGMENT_ROWS) and
    keeps a bounded history plus the summary's window of ``window_rows``
    rows, so this stops growing with the run's length."""
    # the segment and the result's copy of it, the sparse past, the window's ring and its copy
    kept_rows = min(n_rows, 2 * SEGMENT_ROWS + HISTORY_ROWS + 2 * window_rows)
    kept_samples = min(strip_samples, SEGMENT_ROWS)
    return kept_rows * BYTES_PER_ROW + kept_samples * (N_STRIP_LOG * n_stations + 1) * 8


def _size(n: float) -> str:
    for unit, scale in (("TiB", 1024 ** 4), ("GiB", GIB), ("MiB", 1024 ** 2)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n / 1024:.0f} KiB"


def check_run_memory(needed_bytes: int, budget: int | None = None) -> None:
    """InputError if a run needs more than the budget (see module docstring)."""
    budget = budget_bytes() if budget is None else budget
    if needed_bytes > budget:
        raise InputError(
            f"memory: this run would need about {_size(needed_bytes)}, more than its budget of {_size(budget)} "
            f"(set by --duration, --dt and --freq, and --strip-rate when logging); fly shorter, with a larger --dt, "
            f"or raise the budget with --memory-budget GIB")
