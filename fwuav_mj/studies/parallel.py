"""Independent jobs on a local process pool (or serially), results in order.

A flight's aero callbacks serve only the MjData they are registered for, but
a job also holds Python state for its whole run, so independent flights and
trims go to processes (spawned: a fresh interpreter per worker). Every job is
deterministic, so the results do not depend on the number of workers.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence


def parallel_map(fn: Callable, jobs: Sequence[tuple], workers: int = 1,
                 progress: Callable[[int, int], object] | None = None) -> list:
    """[fn(*job) for job in jobs]: serially for workers <= 1, else on a pool
    of ``workers`` processes (fn must be importable). progress(done, total)
    after each job."""
    n = len(jobs)
    if workers <= 1:
        out = []
        for job in jobs:
            out.append(fn(*job))
            if progress:
                progress(len(out), n)
        return out
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    out = [None] * n
    done = 0
    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(fn, *job): i for i, job in enumerate(jobs)}
        for f in as_completed(futures):
            out[futures[f]] = f.result()
            done += 1
            if progress:
                progress(done, n)
    return out
