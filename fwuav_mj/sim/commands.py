"""Flight commands reached by a ramp rather than a step (the tail's; the
rudder's servo takes its command directly, its own dynamics smoothing it)."""
from __future__ import annotations

from dataclasses import dataclass

# A new command is reached over this time: 1/7 of a 3 Hz cycle, within which
# the servo then follows to a fraction of a degree (a servo does not step).
COMMAND_RAMP_S = 0.05


@dataclass
class Ramp:
    """A command moving linearly from ``start`` at t0_s to ``target`` over COMMAND_RAMP_S, then held."""
    start: float
    target: float
    t0_s: float = 0.0

    def at(self, t_s: float) -> float:
        """The command at t_s (its unit)."""
        if t_s - self.t0_s >= COMMAND_RAMP_S:
            return self.target
        return self.start + (self.target - self.start) * (t_s - self.t0_s) / COMMAND_RAMP_S

    def rate(self, t_s: float) -> float:
        """Its time derivative at t_s (unit/s)."""
        if t_s - self.t0_s >= COMMAND_RAMP_S:
            return 0.0
        return (self.target - self.start) / COMMAND_RAMP_S

    def retarget(self, t_s: float, target: float) -> None:
        """Move to ``target`` from the value at t_s."""
        self.start, self.t0_s, self.target = self.at(t_s), t_s, target

    def hold(self, value: float) -> None:
        """Stand at ``value`` (as if reached long ago)."""
        self.start = self.target = value
        self.t0_s = -COMMAND_RAMP_S
