"""Independent jobs on threads, on a local process pool, or serially; results in order.

A flight steps in native code with Python's GIL released (MuJoCo's
mj_step(m, d, n) with the numba callbacks: fwuav_mj.sim.flight_loop), and
the native callbacks serve each MjData from its own buffers, so flights in
threads of one process run in parallel. A job's Python work (building the
model, the result's statistics) holds the GIL, so long jobs gain most.
Processes (spawned: a fresh interpreter per worker) take any job; with both,
each process flies its share of the jobs on its threads. Every job is
deterministic, so the results do not depend on the number of workers or
threads.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence


def _serial(fn: Callable, jobs: Sequence[tuple], progress: Callable[[int, int], object] | None) -> list:
    out = []
    for job in jobs:
        out.append(fn(*job))
        if progress:
            progress(len(out), len(jobs))
    return out


def _on_pool(pool: object, fn: Callable, jobs: Sequence[tuple], progress: Callable[[int, int], object] | None,
             sizes: Sequence[int] | None = None) -> list:
    """Each job's fn(*job) submitted to an executor, results in job order;
    progress counts sizes[i] (default 1) when job i is done."""
    from concurrent.futures import as_completed
    out = [None] * len(jobs)
    done, total = 0, sum(sizes) if sizes else len(jobs)
    futures = {pool.submit(fn, *job): i for i, job in enumerate(jobs)}
    for f in as_completed(futures):
        i = futures[f]
        out[i] = f.result()
        done += sizes[i] if sizes else 1
        if progress:
            progress(done, total)
    return out


def thread_map(fn: Callable, jobs: Sequence[tuple], threads: int,
               progress: Callable[[int, int], object] | None = None) -> list:
    """[fn(*job) for job in jobs] on ``threads`` threads of this process (serially for threads <= 1)."""
    if threads <= 1 or len(jobs) <= 1:
        return _serial(fn, jobs, progress)
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(max_workers=threads) as pool:
        return _on_pool(pool, fn, jobs, progress)


def _chunk_on_threads(fn: Callable, jobs: Sequence[tuple], threads: int) -> list:
    """One process's share of the jobs, on its threads."""
    return thread_map(fn, jobs, threads)


def parallel_map(fn: Callable, jobs: Sequence[tuple], workers: int = 1,
                 progress: Callable[[int, int], object] | None = None, threads: int = 1) -> list:
    """[fn(*job) for job in jobs] on ``workers`` processes (fn must be
    importable) of ``threads`` threads each; serially for 1 and 1.
    progress(done, total) as jobs finish."""
    if workers <= 1:
        return thread_map(fn, jobs, threads, progress)
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        if threads <= 1:
            return _on_pool(pool, fn, jobs, progress)
        per = max(1, -(-len(jobs) // (workers * 4)))      # a few chunks per process, for the balance
        chunks = [list(jobs[i:i + per]) for i in range(0, len(jobs), per)]
        parts = _on_pool(pool, _chunk_on_threads, [(fn, c, threads) for c in chunks], progress,
                         sizes=[len(c) for c in chunks])
    return [r for part in parts for r in part]
