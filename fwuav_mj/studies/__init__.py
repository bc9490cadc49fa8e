"""Studies built on flights: periodic trim and Floquet modes, held-fixed
loads, sweeps, calibration, the rigid-body against multibody comparison, the
rigid model's verification, the benchmark and the held-fixed force reports."""
from __future__ import annotations
