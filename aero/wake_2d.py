"""The one-panel wake lattice of aero.wake in 2-D, against Theodorsen's plate.

A strip 10^4 chords wide stands for the 2-D section: its lattice's
circulation response C(k) and the start of its step response phi(0), for any
start of the wake behind the trailing edge. aero.wake.WAKE_START_CHORDS is
chosen with them (aero.wake's docstring, docs/model.md,
tests/aero/test_vortex_wake.py). Reduced frequency k = omega c / (2U); SI
units.
"""
from __future__ import annotations

import math

import numpy as np

from aero.wake import FAR_M, ROWS_PER_MIN_CHORD, WAKE_START_CHORDS, ring_rows, wake_response

TWO_D_HALF_WIDTH_CHORDS = 1.0e4      # the 2-D strip: this many chords to either side


def _two_dimensional_rows(chord_m: float, rows_per_chord: int, wake_start_chords: float) -> tuple[np.ndarray, float]:
    """The wake rows' upwash at the 3/4-chord point of one strip 10^4
    chords wide (2-D), 100 chords of them, then steady; and the row length."""
    dx = chord_m / rows_per_chord
    rows = int(math.ceil(100.0 * chord_m / dx))
    half = TWO_D_HALF_WIDTH_CHORDS * chord_m
    start = -(0.75 + wake_start_chords) * chord_m
    block = ring_rows(np.array([-0.5 * chord_m]), np.array([0.0]), np.array([start]), np.array([start]),
                      np.array([half]), np.array([-half]), dx, 0, rows, rows, FAR_M)
    return block, dx


def two_dimensional_response(k: np.ndarray, chord_m: float = 0.15, rows_per_chord: int = ROWS_PER_MIN_CHORD,
                             wake_start_chords: float = WAKE_START_CHORDS) -> np.ndarray:
    """(n,) complex: the lattice's circulation in 2-D relative to the
    quasi-steady one at reduced frequencies k = omega c / (2U), its C(k):
    1 / (1 - pi c H(kappa)), H the wake response of one strip 10^4 chords
    wide (Gamma = pi c (alpha V + u) is the 2-D plate's lifting line)."""
    block, dx = _two_dimensional_rows(chord_m, rows_per_chord, wake_start_chords)
    kappa = 2.0 * np.asarray(k, dtype=float) / chord_m
    return 1.0 / (1.0 - math.pi * chord_m * wake_response(block, dx, kappa)[:, 0, 0])


def two_dimensional_step_start(chord_m: float = 0.15, rows_per_chord: int = ROWS_PER_MIN_CHORD,
                               wake_start_chords: float = WAKE_START_CHORDS) -> float:
    """phi(0) of the lattice in 2-D: the circulation a step in angle gives at
    once over the steady one, 1 / (1 + pi c sum_r K_r), when the whole wake
    still carries the old circulation."""
    block, _ = _two_dimensional_rows(chord_m, rows_per_chord, wake_start_chords)
    return float(1.0 / (1.0 + math.pi * chord_m * block.sum()))
