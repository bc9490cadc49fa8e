"""Per-step recording of a run into a preallocated array (in segments for a long run).

Channels are named column ranges; a numba function writes a whole row per
step in one call, so recording costs about a microsecond a step.
"""
from __future__ import annotations

import mmap

import numpy as np
from numba import njit

from fwuav_mj.sim import layout as L
from fwuav_mj.sim.autopilot import TERMS as CONTROL_TERMS
from fwuav_mj.sim.index import ACTUATOR_ORDER

# name -> width. Order is the column order.
CHANNELS = {
    "t_s": 1,
    "com_w_m": 3,            # whole-vehicle centre of mass, world
    "com_vel_w_mps": 3,      # its velocity, world
    "fus_pos_w_m": 3,        # fuselage frame origin, world
    "quat_wxyz": 4,          # fuselage attitude
    "omega_b_radps": 3,      # fuselage angular velocity, body (free joint qvel[3:6])
    "flap_angle_rad": 2,     # hinge angles, left and right (phi_w up +)
    "flap_rate_radps": 2,
    "tail_joint_rad": 1,     # tail hinge angle (0 without a tail)
    "aero_scalars": L.N_SC,  # the kernel's scalars, columns C_* of fwuav_mj.sim.layout
    "wrench_w": L.WRENCH_SIZE,  # the kernel's wrench rows W_* (force, torque, point; world)
    "actuator_force": len(ACTUATOR_ORDER),  # N m, fwuav_mj.sim.index.ACTUATOR_ORDER (0 if absent)
    "control": len(CONTROL_TERMS),     # the autopilot's terms, fwuav_mj.sim.autopilot.TERMS
}


def _slices() -> tuple[dict[str, slice], int]:
    out, i = {}, 0
    for name, width in CHANNELS.items():
        out[name] = slice(i, i + width)
        i += width
    return out, i


SLICES, WIDTH = _slices()


@njit(cache=True)
def write_row(row: np.ndarray, t: float, com: np.ndarray, com_vel: np.ndarray, fus_pos: np.ndarray,
               quat: np.ndarray, omega: np.ndarray, flap: np.ndarray, flap_rate: np.ndarray, tail_q: float,
               scalars: np.ndarray, wrench: np.ndarray, act_force: np.ndarray, act_ids: np.ndarray,
               control: np.ndarray) -> None:
    """One row of CHANNELS into row (WIDTH,), in their order (the one writer
    of the layout: fwuav_mj.sim.flight_kernel calls it once a step)."""
    row[0] = t
    j = 1
    for src in (com, com_vel, fus_pos, quat, omega, flap, flap_rate):
        for k in range(src.shape[0]):
            row[j] = src[k]
            j += 1
    row[j] = tail_q
    j += 1
    for k in range(scalars.shape[0]):
        row[j] = scalars[k]
        j += 1
    for a in range(wrench.shape[0]):
        for b in range(wrench.shape[1]):
            row[j] = wrench[a, b]
            j += 1
    for k in range(act_ids.shape[0]):
        row[j] = act_force[act_ids[k]] if act_ids[k] >= 0 else 0.0
        j += 1
    for k in range(control.shape[0]):
        row[j] = control[k]
        j += 1


# A run longer than this many rows records in segments of at most this
# many (about 20 MB), and its result keeps at most HISTORY_ROWS rows of the
# earlier segments (every k-th): memory stays bounded however long the run.
SEGMENT_ROWS = 1 << 15
HISTORY_ROWS = 1 << 15


def segment_rows(n_rows: int) -> int:
    """Rows a run of n_rows records at a time: all of them, or SEGMENT_ROWS."""
    return min(n_rows, SEGMENT_ROWS)


def zeroed_rows(n_rows: int, width: int = 0) -> np.ndarray:
    """A zeroed float64 (n_rows, width or WIDTH) array in its own anonymous
    mapping of 4 KiB pages, paged in when mapped (where the OS can).

    numpy asks for transparent huge pages for an array this size, and a
    kernel that compacts memory to find them (Linux's default "madvise"
    defrag) stalls the first touch of each flight's rows, unevenly: on a
    2-core VM a batch of 16 flights spent a third of its time in the kernel
    and its wall time varied by 40 %. Paging the rows in at once, in
    one system call, is cheaper than a fault per page while the flight steps
    (docs/performance.md)."""
    width = width or WIDTH
    size = n_rows * width
    if not hasattr(mmap, "MAP_ANONYMOUS"):      # not a POSIX system
        return np.zeros((n_rows, width))
    flags = mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS | getattr(mmap, "MAP_POPULATE", 0)
    buffer = mmap.mmap(-1, max(1, size) * 8, flags=flags)
    return np.frombuffer(buffer, dtype=np.float64)[:size].reshape(n_rows, width)


class Recorder:
    """Rows of CHANNELS for up to ``capacity`` steps at a time; ``data``
    (capacity, WIDTH) float64 to record into given memory (a logger's shared
    buffer). ``first_row``: the run's index of data[0] (segments).
    ``counter``: an int64 (1,) array that holds ``count``, the rows in the
    segment (the native flight's buffer, whose control callback writes the
    rows: fwuav_mj.sim.flight_kernel); its own if None."""

    def __init__(self, capacity: int, data: np.ndarray | None = None, counter: np.ndarray | None = None) -> None:
        self.owns_data = data is None        # False: given memory (a logger's), which outlives the run
        if data is None:
            data = zeroed_rows(capacity)
        elif data.shape != (capacity, WIDTH) or data.dtype != np.float64:
            raise ValueError(f"recorder data must be float64 ({capacity}, {WIDTH}), got {data.dtype} {data.shape}")
        self.data = data
        self._counter = np.zeros(1, dtype=np.int64) if counter is None else counter
        self.count = 0
        self.first_row = 0

    @property
    def count(self) -> int:
        """Rows recorded in the segment."""
        return int(self._counter[0])

    @count.setter
    def count(self, rows: int) -> None:
        self._counter[0] = rows

    @property
    def capacity(self) -> int:
        return self.data.shape[0]

    @property
    def full(self) -> bool:
        return self.count == self.data.shape[0]

    def next_segment(self) -> None:
        """Start over at data[0]: the rows so far have been taken."""
        self.first_row += self.count
        self.count = 0

    def write(self, *values: np.ndarray | float) -> None:
        """One row (write_row's arguments after the row)."""
        write_row(self.data[self.count], *values)
        self.count += 1


class History:
    """What a long run's result keeps of its earlier segments: their last
    ``tail_rows`` rows in full (the summary's window), in a ring of that many
    rows, and every ``keep_every``-th row (absolute row index % keep_every ==
    0) of those before. Each segment's rows are copied once."""

    def __init__(self, n_rows: int, tail_rows: int) -> None:
        self.keep_every = max(1, -(-n_rows // HISTORY_ROWS))
        self.sparse: list[np.ndarray] = []
        self.ring = zeroed_rows(max(1, tail_rows))
        self.filled = 0          # rows in the ring
        self.start = 0           # ring index of its oldest row
        self.first = 0           # the run's row index of its oldest row

    def _evict(self, rows: np.ndarray, first: int) -> None:
        """Rows leaving the window (run index of rows[0] = first) go to the sparse past."""
        offset = -(-first // self.keep_every) * self.keep_every - first
        if offset < rows.shape[0]:
            self.sparse.append(rows[offset::self.keep_every].copy())

    def _ordered(self, n: int) -> np.ndarray:
        """The ring's oldest n rows, in order (a copy only where it wraps)."""
        idx = (self.start + np.arange(n)) % self.ring.shape[0]
        return self.ring[idx]

    def take(self, rec: Recorder) -> None:
        """Keep what the result needs of the recorder's full segment (before it starts over)."""
        size = self.ring.shape[0]
        rows = rec.data[:rec.count]
        m = rows.shape[0]
        out_of_ring = min(self.filled, max(0, self.filled + m - size))
        if out_of_ring:
            self._evict(self._ordered(out_of_ring), self.first)
            self.start = (self.start + out_of_ring) % size
            self.filled -= out_of_ring
            self.first += out_of_ring
        if m > size:               # a segment longer than the window: its head leaves at once
            self._evict(rows[:m - size], rec.first_row)
            rows = rows[m - size:]
            self.first = rec.first_row + m - size
        elif self.filled == 0:
            self.first = rec.first_row
        self.ring[(self.start + self.filled + np.arange(rows.shape[0])) % size] = rows
        self.filled += rows.shape[0]

    def rows(self) -> np.ndarray:
        """The kept rows in order (the current segment's are not among them)."""
        return np.concatenate([*self.sparse, self._ordered(self.filled)])
