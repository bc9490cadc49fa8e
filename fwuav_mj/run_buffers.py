"""A logged run's recorder rows and strip samples, in memory that the log
writer process maps too.

The simulation records into these arrays and the writer process
(fwuav_mj.log_sink) encodes straight from them: a batch command carries only
row ranges, so handing a run's ~20 MB to the writer costs the simulation
neither pickling nor pipe copies (they had cost it 10-30 % of its run time).

The memory (an "arena") is kept for the process's next logged run when it is
large enough: mapping fresh pages costs about 1.2 us a 4 KiB page here,
7-10 ms for a 20 s run. Linux: the arena is a memfd, which the writer opens
through /proc/<pid>/fd/<fd>; unlike /dev/shm (often a 64 MB tmpfs in
containers) it is limited only by RAM. Elsewhere it is a temporary file that
the writer unlinks once it has mapped it.
"""
from __future__ import annotations

import itertools
import mmap
import os
import tempfile

import numpy as np

_F8 = np.dtype(np.float64).itemsize
_KEEP_MAX_BYTES = 256 << 20   # larger arenas are freed after their run
_ids = itertools.count()


def _layout(shapes: tuple):
    """[(shape, byte offset)] of float64 arrays packed one after another, and the total size."""
    out, offset = [], 0
    for shape in shapes:
        out.append((shape, offset))
        offset += int(np.prod(shape)) * _F8
    return out, offset


class _Arena:
    """One shared mapping: the creating side keeps its descriptor open so
    that the writer can open it by number."""

    def __init__(self, size: int):
        self.id = f"{os.getpid()}-{next(_ids)}"
        self.size = size
        if hasattr(os, "memfd_create") and os.path.isdir(f"/proc/{os.getpid()}/fd"):
            self.fd = os.memfd_create("fwuav-log-rows", os.MFD_CLOEXEC)
            self.path, self.temporary = f"/proc/{os.getpid()}/fd/{self.fd}", False
        else:
            self.fd, self.path = tempfile.mkstemp(prefix="fwuav-log-", suffix=".rows")
            self.temporary = True
        os.ftruncate(self.fd, size)
        self.buf = mmap.mmap(self.fd, size)

    def close(self) -> None:
        """Close the descriptor; the mapping lives on while arrays refer to it."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
            if self.temporary:
                try:
                    os.unlink(self.path)
                except FileNotFoundError:
                    pass


_idle: _Arena | None = None        # the creating side's arena kept for the next run
_attached: tuple | None = None     # the writer side's (arena id, mapping)


class RunBuffers:
    """rows (n_rows, width): fwuav_mj.recorder rows; strip_t_s (n_samples,) and
    strips (n_samples, 4, n_stations): the /wings/strips samples (lift per
    span, alpha_e, Gamma, twist). Make with :meth:`create` (the simulation's
    side), map in another process with :meth:`attach` of its :attr:`spec`,
    and :meth:`release` once the writer has finished with it."""

    def __init__(self, buf, spec: tuple, arena: _Arena | None):
        self.spec = spec     # (arena id, path, size, shapes, temporary): picklable
        self._arena = arena
        layout, _ = _layout(spec[3])
        self.rows, self.strip_t_s, self.strips = (
            np.frombuffer(buf, np.float64, int(np.prod(shape)), offset).reshape(shape) for shape, offset in layout)

    @classmethod
    def create(cls, n_rows: int, width: int, n_samples: int, n_stations: int) -> "RunBuffers":
        global _idle
        shapes = ((n_rows, width), (n_samples,), (n_samples, 4, n_stations))
        size = _layout(shapes)[1]
        arena, _idle = _idle, None
        if arena is None or arena.size < size:
            if arena is not None:
                arena.close()
            arena = _Arena(size)
        return cls(arena.buf, (arena.id, arena.path, arena.size, shapes, arena.temporary), arena)

    @classmethod
    def attach(cls, spec: tuple) -> "RunBuffers":
        """Map the buffers of ``spec`` read-only (the writer's side); the
        mapping of the previous run's arena is reused when it is the same."""
        global _attached
        arena_id, path, size, _shapes, temporary = spec
        if _attached is None or _attached[0] != arena_id:
            fd = os.open(path, os.O_RDONLY)
            try:
                _attached = (arena_id, mmap.mmap(fd, size, access=mmap.ACCESS_READ))
            finally:
                os.close(fd)
            if temporary:
                os.unlink(path)
        return cls(_attached[1], spec, None)

    def release(self) -> None:
        """The writer is done with this run: keep the arena for the next one
        (or free it when it is very large)."""
        global _idle
        arena, self._arena = self._arena, None
        if arena is None:
            return
        if arena.size > _KEEP_MAX_BYTES or (_idle is not None and _idle.size >= arena.size):
            arena.close()
        else:
            if _idle is not None:
                _idle.close()
            _idle = arena
