"""Aerodynamics of the flapping wing, pure numpy/numba, no MuJoCo: flap
kinematics, strip geometry, lifting line, twist, strip/tail/fuselage loads,
flow, the wing pair and its held-fixed evaluation (docs/model.md)."""
