"""A logged run's recorder rows and strip samples, in memory that the log
writer process maps too.

The simulation records into these arrays and the writer process
(fwuav_mj.logs.sink) encodes straight from them: a batch command carries only
row ranges, so handing a run's ~20 MB to the writer costs the simulation
neither pickling nor pipe copies (they had cost it 10-30 % of its run time).

The memory (an "arena") is a file with no name: a memfd on Linux (unlike
/dev/shm, often a 64 MB tmpfs in containers, it is limited only by RAM), an
unlinked temporary file elsewhere (POSIX). Its descriptor goes to the writer
over a Unix socket (fwuav_mj.logs.sink), so that the writer gets the memory
even if this process dies before the writer has mapped it, and no file is
ever left behind. An arena is kept for the process's next logged run when it
is not too large: mapping fresh pages costs about 1.2 us a 4 KiB page here,
7-10 ms for a 20 s run.
"""
from __future__ import annotations

import errno
import itertools
import mmap
import os
import tempfile
import weakref

import numpy as np

_F8 = np.dtype(np.float64).itemsize
KEEP_MAX_BYTES = 256 << 20   # larger arenas are freed after their run, on both sides
_ids = itertools.count()


def _layout(shapes: tuple):
    """[(shape, byte offset)] of float64 arrays packed one after another, and the total size."""
    out, offset = [], 0
    for shape in shapes:
        out.append((shape, offset))
        offset += int(np.prod(shape)) * _F8
    return out, offset


def _anonymous_file(size: int) -> int:
    """Descriptor of a nameless file of ``size`` bytes, its space reserved
    where the system can (a full disk or RAM is then an error here, not a
    SIGBUS in the middle of the run)."""
    if hasattr(os, "memfd_create"):
        fd = os.memfd_create("fwuav-log-rows", os.MFD_CLOEXEC)
    else:
        fd, path = tempfile.mkstemp(prefix="fwuav-log-", suffix=".rows")
        os.unlink(path)
    try:
        os.ftruncate(fd, size)
        if hasattr(os, "posix_fallocate"):
            try:
                os.posix_fallocate(fd, 0, size)
            except OSError as exc:
                if exc.errno not in (errno.EOPNOTSUPP, errno.EINVAL):
                    raise
    except BaseException:
        os.close(fd)
        raise
    return fd


class _Arena:
    """One shared mapping and its descriptor (closed by close() or when the
    arena is garbage collected)."""

    def __init__(self, size: int):
        self.id = f"{os.getpid()}-{next(_ids)}"
        self.size = size
        self.fd = _anonymous_file(size)
        self.buf = mmap.mmap(self.fd, size)
        self._close_fd = weakref.finalize(self, os.close, self.fd)

    def close(self) -> None:
        """Close the descriptor; the mapping lives on while arrays refer to it."""
        self._close_fd()


_idle: _Arena | None = None        # the creating side's arena kept for the next run
_attached: tuple | None = None     # the writer side's (arena id, size, mapping)


class RunBuffers:
    """rows (n_rows, width): fwuav_mj.sim.recorder rows; strip_t_s (n_samples,) and
    strips (n_samples, strip_rows, n_stations): the /wings/strips samples (lift per
    span, alpha_e, Gamma, twist). Make with :meth:`create` (the simulation's
    side); the writer maps them with :meth:`attach` from :attr:`spec` and the
    descriptor :attr:`fd`. :meth:`release` after the writer has finished."""

    def __init__(self, buf: mmap.mmap, spec: tuple, arena: _Arena | None):
        self.spec = spec     # (arena id, size, shapes): picklable
        self._arena = arena
        layout, _ = _layout(spec[2])
        self.rows, self.strip_t_s, self.strips = (
            np.frombuffer(buf, np.float64, int(np.prod(shape)), offset).reshape(shape) for shape, offset in layout)

    @property
    def fd(self) -> int:
        return self._arena.fd

    @classmethod
    def create(cls, n_rows: int, width: int, n_samples: int, n_stations: int, strip_rows: int) -> RunBuffers:
        global _idle
        shapes = ((n_rows, width), (n_samples,), (n_samples, strip_rows, n_stations))
        size = _layout(shapes)[1]
        arena, _idle = _idle, None
        if arena is None or arena.size < size:
            if arena is not None:
                arena.close()
            arena = _Arena(size)
        return cls(arena.buf, (arena.id, arena.size, shapes), arena)

    @classmethod
    def attach(cls, spec: tuple, fd: int) -> RunBuffers:
        """The writer's side: map ``spec`` read-only from the received
        descriptor ``fd`` (closed here), or reuse the mapping of the same
        arena from the previous run."""
        global _attached
        arena_id, size, _shapes = spec
        try:
            if _attached is None or _attached[0] != arena_id:
                _attached = None
                _attached = (arena_id, size, mmap.mmap(fd, size, access=mmap.ACCESS_READ))
        finally:
            os.close(fd)
        return cls(_attached[2], spec, None)

    @staticmethod
    def forget_large() -> None:
        """The writer's side, at the end of a file: drop a mapping too large to keep."""
        global _attached
        if _attached is not None and _attached[1] > KEEP_MAX_BYTES:
            _attached = None

    def release(self, reuse: bool = True) -> None:
        """The simulation's side, once the writer has finished the file: keep
        the arena for the next run (reuse, and not too large) or free it.
        After a failed finish pass reuse=False: the writer may still read it."""
        global _idle
        arena, self._arena = self._arena, None
        if arena is None:
            return
        if not reuse or arena.size > KEEP_MAX_BYTES or (_idle is not None and _idle.size >= arena.size):
            arena.close()
        else:
            if _idle is not None:
                _idle.close()
            _idle = arena
