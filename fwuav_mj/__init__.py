"""fwuav-mj: free flight of the ornithopter Cleo 1.1 in MuJoCo.

The library API (docs/README.md):

- ``fwuav_mj.fly(case="trim-3hz", vehicle=None, log=None, **overrides)``
  flies a case and returns a FlightResult (fwuav_mj.flight);
- ``fwuav_mj.fly_many(configs, vehicle=None, threads=N)`` flies many
  FlightConfigs at once on threads, results in order;
- ``fwuav_mj.load_vehicle(path=None)`` loads and validates a vehicle file;
- ``fwuav_mj.logs.load(path)`` reads a flight's MCAP log into numpy arrays.

The aerodynamics live in the package ``aero`` (no MuJoCo); this package is
the MuJoCo side: the vehicle file (``vehicle``), the simulation (``sim``),
the logs (``logs``), the studies (``studies``), an independent rigid-body
reference (``reference``) and the ``fwuav`` command line (``cli``,
``commands``). Names are imported on first use, so that ``fwuav --help``
does not load MuJoCo.
"""
from __future__ import annotations

import importlib

__version__ = "0.1.0"

_LAZY = {
    "fly": ("fwuav_mj.flight", "fly"),
    "fly_many": ("fwuav_mj.flight", "fly_many"),
    "LogOptions": ("fwuav_mj.flight", "LogOptions"),
    "FlightConfig": ("fwuav_mj.sim.config", "FlightConfig"),
    "FlightResult": ("fwuav_mj.sim.result", "FlightResult"),
    "FlightSummary": ("fwuav_mj.sim.result", "FlightSummary"),
    "Simulation": ("fwuav_mj.sim.simulation", "Simulation"),
    "load_vehicle": ("fwuav_mj.vehicle", "load_vehicle"),
    "Vehicle": ("fwuav_mj.vehicle", "Vehicle"),
    "InputError": ("fwuav_mj.errors", "InputError"),
}
_SUBPACKAGES = ("logs", "sim", "studies", "vehicle", "reference")

__all__ = ["__version__", *_LAZY, *_SUBPACKAGES]


def __getattr__(name: str) -> object:
    if name in _LAZY:
        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
    elif name in _SUBPACKAGES:
        value = importlib.import_module(f"fwuav_mj.{name}")
    else:
        raise AttributeError(f"module 'fwuav_mj' has no attribute {name!r}")
    globals()[name] = value
    return value
