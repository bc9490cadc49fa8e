"""What Simulation.run calls while it flies: the StepObserver protocol
(a logger is one) and EveryStep, an observer made of a plain function."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

# the most steps the flight loop lets MuJoCo take between two returns to Python
# (1 s of flight at 1 ms; fwuav_mj.sim.flight_loop); an observer is called at
# the first such boundary at or after every multiple of its stride
CHUNK_STEPS = 1000

if TYPE_CHECKING:
    from fwuav_mj.sim.simulation import Simulation


@runtime_checkable
class StepObserver(Protocol):
    """What Simulation.run calls while it flies (a logger, for example).

    stride: on_step is called every this many steps, after the step's forward
    pass and its row in ``sim.recorder``; the flight steps natively in between. recorder_rows(n_rows): float64
    memory (n_rows, recorder.WIDTH) to record into, or None for the run's own.
    memory_bytes(n_rows): what it will allocate for a run of n_rows, bytes.
    recorder_rows may give fewer rows than asked: a long run then records in
    segments of that many rows, and segment_end(sim) is called when one is
    full, before the recorder starts over at row 0.

    strip_buffers(): after recorder_rows, memory (samples, N_STRIP_LOG, 2N)
    and (samples,) for a /wings/strips sample (fwuav_mj.sim.section_kernel)
    and its time every ``strip_every`` rows, which the flight's native
    callback takes (from index 0 again in each segment); None for none.
    on_step reads the samples taken so far in the segment from
    ``sim.flight.strip_samples``.
    """
    stride: int
    strip_every: int

    def recorder_rows(self, n_rows: int) -> np.ndarray | None: ...

    def strip_buffers(self) -> tuple[np.ndarray, np.ndarray] | None: ...

    def memory_bytes(self, n_rows: int) -> int: ...

    def segment_end(self, sim: Simulation) -> None: ...

    def on_step(self, sim: Simulation) -> None: ...


@dataclass
class EveryStep:
    """A StepObserver that calls ``fn(sim)`` every ``stride`` steps."""
    fn: Callable[[Simulation], None]
    stride: int = 1
    strip_every: int = 1        # unused: no strip samples

    def recorder_rows(self, n_rows: int) -> None:
        return None

    def strip_buffers(self) -> None:
        return None

    def memory_bytes(self, n_rows: int) -> int:
        return 0

    def segment_end(self, sim: Simulation) -> None:
        pass

    def on_step(self, sim: Simulation) -> None:
        self.fn(sim)
