"""The progress of a flight on a terminal: simulated seconds and the
real-time factor, and a note while the aero kernel compiles (first run only)."""
from __future__ import annotations

import sys
import time

from fwuav_mj.sim import kernel


class FlightProgress:
    """A tqdm bar of simulated seconds with the real-time factor, updated
    every ``every`` steps, when enabled (None: when stderr is a terminal);
    the compile note unless progress is off (False)."""

    def __init__(self, duration_s: float, dt_s: float, label: str, enabled: bool | None, every: int = 200):
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.bar = None
        self.dt_s, self.every = dt_s, every
        self._shown = 0                 # the step last shown
        if enabled is not False and kernel.needs_compiling():   # also when stderr is not a terminal
            print("compiling the aerodynamics kernel (first run only, about 10 s)...", file=sys.stderr, flush=True)
        if not self.enabled:
            return
        from tqdm import tqdm
        self.bar = tqdm(total=round(duration_s, 6), desc=label, unit="s", leave=False, file=sys.stderr,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s simulated "
                                   "[{elapsed}<{remaining}, {postfix}]")
        self._wall0 = time.perf_counter()

    def step(self, i: int) -> None:
        """After step i (0-based) of the run (the loop calls it per chunk of steps)."""
        if self.bar is None or i - self._shown < self.every:
            return
        self._shown = i
        t = i * self.dt_s
        self.bar.n = round(min(t, self.bar.total), 6)
        wall = time.perf_counter() - self._wall0
        self.bar.set_postfix_str(f"{t / wall:.0f}x real time" if wall > 0 else "", refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
