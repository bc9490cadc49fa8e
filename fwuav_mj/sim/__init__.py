"""The MuJoCo side of a flight: the model built with MjSpec, the names
resolved to ids once, the aero kernel and its buffer layout, the passive
callback, the Simulation and its recorder, the altitude hold, the frame
conversions, and the flight result with its derived physics."""
from __future__ import annotations
