"""The ranges of a flight's inputs, defined once (no MuJoCo).

They are what the simulator flies: 20 Hz, 40 m/s and dt 5 ms still fly the
cases; 40 Hz, dt 7 ms and 100 m/s (past the divergence limits) do not.
FlightConfig (fwuav_mj.sim.config) checks a run against them, and the
vehicle file's case tables (fwuav_mj.vehicle.schema) use the same ranges.
Each is (low, high); frequency and duration exclude their low end.
"""
from __future__ import annotations

FREQ_HZ = (0.0, 20.0)
SPEED_MPS = (0.0, 40.0)
ANGLE_DEG = (-90.0, 90.0)       # initial AoA and pitch
DURATION_S = (0.0, 3600.0)

# Harmonics of the eq 3.1 flap law a vehicle file may give (the kernel's
# parameter vector has room for this many).
MAX_FLAP_HARMONICS = 8
