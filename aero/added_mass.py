"""The 3-D added mass of a flat wing pair, against strip theory's.

Strip theory gives every strip the 2-D flat plate's added mass, (pi/4) rho
c^2 per unit span. A finite wing has less, since the flow escapes round its
tips, and a flapping wing's added mass lives mostly near the tips, where the
strips move most. The unsteady model scales its strips' added mass by the
ratio for the flap mode (docs/model.md):

    kappa = M_3D / M_2D,   M = rho integral mu(x, y) w(y) dA,
    M_2D = rho integral (pi/4) c(y)^2 w(y)^2 dy,   w(y) = |y|,

the wing pair's added moment of inertia about the hinge line (both wings
up together, at zero flap) over strip theory's. mu is the jump of the
velocity potential across the plate for a unit normal velocity w (the
plate's acceleration potential divided by the acceleration): the solution
of the no-wake, no-Kutta potential problem (the infinite-frequency limit of
the lifting surface, which has no wake effect). In 2-D mu = 2 w
sqrt((c/2)^2 - x^2) and M_2D follows.

Method: a doublet lattice, i.e. ring vortices on panels of the planform
(both wings, flat, y left +), cosine-spaced along the chord and sine-spaced
along the span (fine at the tips and the edges, where mu has its square-root
edges), the normal velocity met at the panel centres; no wake. The lattice
converges at first order in the panel size, so two meshes (n and 2n panels
each way) are extrapolated, kappa = 2 kappa_2n - kappa_n. On an elliptic
plate in heave (w = 1) this gives the exact 1 / E(e) (Kochin; Lamb,
Hydrodynamics, section 108) within 0.1 % (tests/aero/test_added_mass.py).
Frames: the wing frame at zero flap (x forward, y left, z up); SI units.
"""
from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
from numba import njit
from threadpoolctl import threadpool_limits

import aero.wake
from aero.numba_cache import drop_stale_cache
from aero.wake import ring_w

# the module whose kernel ring_influence compiles in (aero.numba_cache)
drop_stale_cache(__file__, (aero.wake,))

MODES = ("flap", "heave")
# panels per half wing (spanwise, chordwise) of the coarser mesh; the finer has twice each.
# (16, 6) with (32, 12): within 0.3 % of (32, 12) with (64, 24) on both vehicles' wings, 0.1 s
DEFAULT_MESH = (16, 6)


@njit(cache=True)
def ring_influence(px: np.ndarray, py: np.ndarray, ring_x: np.ndarray, ring_y: np.ndarray) -> np.ndarray:
    """(P, R) z-velocity at points (px, py, 0) of unit ring vortices in the
    plane z = 0, ring r from x = ring_x[r, 0] (front) to ring_x[r, 1] (back)
    between y = ring_y[r, 0] (left) and ring_y[r, 1] (right)."""
    n_p, n_r = px.shape[0], ring_x.shape[0]
    out = np.empty((n_p, n_r))
    for j in range(n_r):
        xf, xb, yl, yr = ring_x[j, 0], ring_x[j, 1], ring_y[j, 0], ring_y[j, 1]
        for i in range(n_p):
            out[i, j] = ring_w(px[i], py[i], xf, xf, xb, xb, yl, yr)
    return out


def _mode(name: str, y_m: np.ndarray) -> np.ndarray:
    return np.abs(y_m) if name == "flap" else np.ones_like(y_m)


def _lattice_edges(semi_span_m: float, spanwise: int) -> np.ndarray:
    """Strip edges of the lattice, left tip -> right tip (sine spacing), m."""
    half = semi_span_m * np.sin(np.linspace(0.0, 0.5 * math.pi, spanwise + 1))
    return np.concatenate([half[::-1], -half[1:]])


@functools.lru_cache(maxsize=32)
def _ratio(edges: tuple, chord: tuple, lead: tuple, mode: str, chordwise: int) -> float:
    edges, chord, lead = np.array(edges), np.array(chord), np.array(lead)
    frac = 0.5 * (1.0 - np.cos(np.linspace(0.0, math.pi, chordwise + 1)))   # from the leading edge
    y_mid = 0.5 * (edges[:-1] + edges[1:])
    front = lead[:, None] - frac[None, :-1] * chord[:, None]           # (strips, chordwise)
    back = lead[:, None] - frac[None, 1:] * chord[:, None]
    ring_x = np.column_stack([front.ravel(), back.ravel()])
    ring_y = np.column_stack([np.repeat(edges[:-1], chordwise), np.repeat(edges[1:], chordwise)])
    px, py = 0.5 * (ring_x[:, 0] + ring_x[:, 1]), np.repeat(y_mid, chordwise)
    area = (ring_x[:, 0] - ring_x[:, 1]) * (ring_y[:, 0] - ring_y[:, 1])
    w = _mode(mode, py)
    with threadpool_limits(limits=1):
        # a ring whose circulation induces +w at its centre carries a potential jump of -circulation
        mu = -np.linalg.solve(ring_influence(px, py, ring_x, ring_y), w)
    m_3d = float(np.sum(mu * area * w))
    m_2d = float(np.sum(0.25 * math.pi * chord ** 2 * _mode(mode, y_mid) ** 2 * np.abs(np.diff(edges))))
    return m_3d / m_2d


def lattice_ratio(chord_of_y: Callable[[np.ndarray], np.ndarray], qc_x_of_y: Callable[[np.ndarray], np.ndarray],
                  semi_span_m: float, mode: str, spanwise: int, chordwise: int) -> float:
    """M_3D / M_2D of one lattice (module docstring) with ``spanwise`` x
    ``chordwise`` panels per half wing. chord_of_y, qc_x_of_y: the chord and
    the quarter-chord line's x (m) at distances y (m) from the root (arrays).
    Cached per geometry (the laws' values at the lattice's strips)."""
    if mode not in MODES:
        raise ValueError(f"mode: one of {', '.join(MODES)}, got {mode!r}")
    edges = _lattice_edges(semi_span_m, spanwise)
    y = np.abs(0.5 * (edges[:-1] + edges[1:]))
    chord = np.asarray(chord_of_y(y), dtype=float) * np.ones(y.size)
    lead = np.asarray(qc_x_of_y(y), dtype=float) + 0.25 * chord
    t = lambda a: tuple(np.asarray(a, dtype=float).tolist())  # noqa: E731
    return _ratio(t(edges), t(chord), t(lead), mode, chordwise)


def added_mass_ratio(chord_of_y: Callable[[np.ndarray], np.ndarray], qc_x_of_y: Callable[[np.ndarray], np.ndarray],
                     semi_span_m: float, mode: str = "flap", mesh: tuple[int, int] = DEFAULT_MESH) -> float:
    """kappa = M_3D / M_2D of the wing pair (module docstring), extrapolated
    from ``mesh`` (spanwise, chordwise panels per half wing) and twice it."""
    coarse = lattice_ratio(chord_of_y, qc_x_of_y, semi_span_m, mode, mesh[0], mesh[1])
    fine = lattice_ratio(chord_of_y, qc_x_of_y, semi_span_m, mode, 2 * mesh[0], 2 * mesh[1])
    return 2.0 * fine - coarse
