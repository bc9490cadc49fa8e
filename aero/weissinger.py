"""Weissinger's lifting line: one horseshoe vortex per strip, its bound leg on
the quarter-chord line, the flow tangent at the three-quarter-chord points.

Prandtl's lifting line (aero.lifting_line) takes each strip's downwash on the
lifting line itself. At the aspect ratios of flapping wings (Cleo 1.1: 5)
that over-predicts the lift slope: on the flat test wing (AR 6) by 5 %
against a vortex-lattice solution. Weissinger's "L-method" (Weissinger
1947; Katz & Plotkin, Low-Speed Aerodynamics, §12.2) puts the control point
at 3/4 chord, where a 2-D flat plate's own bound vortex at 1/4 chord gives
exactly the downwash a V: the other strips' bound legs and every trailing
leg then carry the wing's finite-span effect, including the chordwise
distance that Prandtl's line ignores. It also takes any planform: a swept or
curved quarter-chord line is where the bound legs lie.

Frames: body axes of the flat wing pair, x forward, y left (the air comes
from +x), the two wings in one plane. Station order as aero.lifting_line
(left tip -> root, then right root -> tip). Circulation positive for lift.

Per unit circulation of each horseshoe:
    A (2N, 2N): the downwash at each 3/4-chord point [1/m];
    T (2N, 2N): the downwash at each strip's point on its own bound leg, from
        the others' bound legs and all trailing legs [1/m]: what turns the
        Kutta-Joukowski force (the induced drag).
Tangency at 3/4 chord is A Gamma = alpha V. With D = diag(2 / (a0 c)) (the
2-D section's own bound vortex, a0 its lift slope), a section's induced
wash is w = (A - D) Gamma = alpha V - D Gamma: the form Prandtl's line has
(aero.lifting_line), so the kernels take either. The force is turned by
w_T = T Gamma, not by w; their difference is the tilt B = A - D - T.
"""
from __future__ import annotations

import numpy as np

# The trailing legs end this far behind the wing (m): at 1e4 spans' order
# their end's influence is below round-off.
TRAILING_LENGTH_M = 1.0e4


def segment_velocity(points: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Biot-Savart velocity (n, m, 3) [1/m per unit circulation] at points
    (n, 3) of m straight vortex segments start -> end (m, 3). A point on a
    segment's line gets nothing from it (its own bound leg)."""
    r1 = points[:, None, :] - start[None, :, :]
    r2 = points[:, None, :] - end[None, :, :]
    r0 = end - start
    cross = np.cross(r1, r2)
    cross2 = np.sum(cross * cross, axis=-1)
    n1, n2 = np.linalg.norm(r1, axis=-1), np.linalg.norm(r2, axis=-1)
    on_line = cross2 <= 1e-24 * (np.sum(r0 * r0, axis=-1)[None, :] * np.maximum(n1, n2) ** 2 + 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = (np.sum(r0[None] * r1, axis=-1) / n1 - np.sum(r0[None] * r2, axis=-1) / n2) / (4.0 * np.pi * cross2)
    return cross * np.where(on_line, 0.0, k)[..., None]


def horseshoe_downwash(points: np.ndarray, bound_start: np.ndarray, bound_end: np.ndarray) -> np.ndarray:
    """Downwash (-z velocity) (n, m) at points (n, 3) of m unit horseshoes:
    a trailing leg from far behind (-x) to bound_start, the bound leg to
    bound_end, a trailing leg back (all (m, 3)). Bound legs run from +y to -y,
    so a positive circulation lifts in air from +x."""
    behind = np.array([TRAILING_LENGTH_M, 0.0, 0.0])
    v = (segment_velocity(points, bound_start - behind, bound_start) + segment_velocity(points, bound_start, bound_end)
         + segment_velocity(points, bound_end, bound_end - behind))
    return -v[..., 2]


def weissinger_matrices(edges_m: np.ndarray, edge_quarter_chord_x_m: np.ndarray, y_m: np.ndarray,
                        chord_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A and T of the module docstring for a wing pair.

    edges_m, edge_quarter_chord_x_m (N+1,): one wing's strip edges from root
    to tip (distance from the root, m) and the quarter-chord line's x there
    (m, forward +); y_m, chord_m (2N,): the stations (aero.lifting_line order,
    y left +) and their chords (m). The bound legs join the edges' quarter-
    chord points; a station's points lie on its leg at y_m and 3/4 chord
    (c/2) behind it."""
    e, xe = np.asarray(edges_m, float), np.asarray(edge_quarter_chord_x_m, float)
    y_edges = np.concatenate([e[::-1], -e[1:]])          # +tip -> root -> -tip: the stations' order
    x_edges = np.concatenate([xe[::-1], xe[1:]])
    zeros = np.zeros(y_edges.size - 1)
    start = np.column_stack([x_edges[:-1], y_edges[:-1], zeros])
    end = np.column_stack([x_edges[1:], y_edges[1:], zeros])
    along = (y_m - y_edges[:-1]) / (y_edges[1:] - y_edges[:-1])
    on_bound = start + along[:, None] * (end - start)
    three_quarter = on_bound - np.column_stack([0.5 * chord_m, zeros, zeros])
    return horseshoe_downwash(three_quarter, start, end), horseshoe_downwash(on_bound, start, end)
