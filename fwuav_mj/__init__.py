"""fwuav-mj: free flight of the ornithopter Cleo 1.1 in MuJoCo.

The aerodynamics live in the package ``aero`` (no MuJoCo); this package is the
MuJoCo side: model building, the passive-force callback, the runner, logs and
the ``fwuav`` command line.
"""
__version__ = "0.1.0"
