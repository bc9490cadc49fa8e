"""Independent jobs on threads, on a local process pool, on Dask, or serially; results in order.

A flight steps in native code with Python's GIL released (MuJoCo's
mj_step(m, d, n) with the numba callbacks: fwuav_mj.sim.flight_loop), and
the native callbacks serve each MjData from its own buffers, so flights in
threads of one process run in parallel. A job's Python work (building the
model, the result's statistics) holds the GIL, so long jobs gain most.
Processes (spawned: a fresh interpreter per worker) take any job; with both,
each process flies its share of the jobs on its threads. A Dask cluster
(:func:`dask_map`) takes the jobs as tasks, or with threads a task per
chunk of jobs flown on its worker's threads. Every job is deterministic, so
the results do not depend on the number of workers or threads.
"""
from __future__ import annotations

import re
from collections.abc import Callable, Sequence

from fwuav_mj.errors import InputError

MAX_THREADS = 256         # the most threads a map (or a flight batch) takes
SCHEDULER_TIMEOUT_S = 10.0
_ADDRESS = re.compile(r"^(tcp|tls|inproc|ucx|ws|wss)://[^\s/:]+(:\d{1,5})?/?$")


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


def ahead_of_time(fn: Callable, points: Sequence, threads: int) -> Callable:
    """fn of one point (a numpy array), with ``points`` evaluated ahead on
    ``threads`` threads (thread_map): a call at exactly one of them (bit
    for bit) returns its value, once; any other point is evaluated then.
    For a search whose first points are known, as Nelder-Mead's initial
    simplex: the values and their order are what calling fn one at a time
    gives. On one thread nothing is evaluated ahead. An exception in a point
    evaluated ahead is raised here, once the others have finished."""
    import numpy as np
    if threads <= 1:
        return fn
    keys = [np.asarray(p, dtype=float).tobytes() for p in points]
    ahead = dict(zip(keys, thread_map(fn, [(np.asarray(p, dtype=float),) for p in points], threads)))

    def at(z: object) -> object:
        key = np.asarray(z, dtype=float).tobytes()
        return ahead.pop(key) if key in ahead else fn(z)
    return at


def _chunks(jobs: Sequence[tuple], parts: int) -> list[list[tuple]]:
    """The jobs in order, in chunks for about ``parts`` parts (a few per
    process, for the balance)."""
    per = max(1, -(-len(jobs) // parts))
    return [list(jobs[i:i + per]) for i in range(0, len(jobs), per)]


def _map_on(pool: object, fn: Callable, jobs: Sequence[tuple], workers: int, threads: int,
            progress: Callable[[int, int], object] | None) -> list:
    """[fn(*job) for job in jobs] on an executor of ``workers`` processes
    (a local pool or a Dask cluster's): a task per job, or with threads > 1
    a task per chunk of jobs flown on that many threads of its process."""
    if threads <= 1:
        return _on_pool(pool, fn, jobs, progress)
    chunks = _chunks(jobs, max(1, workers) * 4)
    parts = _on_pool(pool, thread_map, [(fn, c, threads) for c in chunks], progress, sizes=[len(c) for c in chunks])
    return [r for part in parts for r in part]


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
        return _map_on(pool, fn, jobs, workers, threads, progress)


def connect(client_cls: type, address: str) -> object:
    """A Dask client on the scheduler at address, or one InputError: a
    malformed address at once, an unreachable one after SCHEDULER_TIMEOUT_S."""
    if not _ADDRESS.match(address):
        raise InputError(f"--scheduler: {address!r} is not a scheduler address (expected e.g. tcp://host:8786)")
    try:
        return client_cls(address, timeout=SCHEDULER_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        raise InputError(f"--scheduler: no Dask scheduler answered at {address} within "
                         f"{SCHEDULER_TIMEOUT_S:g} s ({type(exc).__name__})") from None


def dask_map(fn: Callable, jobs: Sequence[tuple], scheduler: str | None = None, workers: int = 1,
             progress: Callable[[int, int], object] | None = None, threads: int = 1) -> list:
    """[fn(*job) for job in jobs] on a Dask cluster: the scheduler at
    ``scheduler``, or a local cluster of ``workers`` processes. threads > 1:
    a task per chunk of jobs, flown on that many threads of its worker.
    Needs the ``cluster`` extra."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise InputError("--dask/--scheduler: needs the optional extra: pip install 'fwuav-mj[cluster]'") from None
    cluster = None
    if scheduler:
        client = connect(Client, scheduler)
    else:
        cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        return _map_on(client.get_executor(pure=False), fn, jobs, workers, threads, progress)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
