"""Full-span quasi-steady lifting line (Glauert's method, local-speed form).

Both wings form one lifting line of span b = 2 * semi_span with 2N stations at
Glauert angles theta_k in (0, pi), y_k = (b/2) cos theta_k (eq 3.2). The
circulation is a full Fourier sine series with 2N terms (no symmetry assumed,
so roll, sideslip and gusts load the wings unevenly):

    Gamma(theta) = 2 b U sum_n A_n sin(n theta)
    w(theta)     = U sum_n n A_n sin(n theta) / sin(theta)      (downwash)

With the local section law Gamma = 0.5 a0 c (alpha_g V - w) at each station,
where V is the station's own airspeed, the monoplane equation becomes

    sum_n A_n sin(n theta_k) (4 b / (a0 c_k) + n / sin theta_k) = alpha_g,k V_k / U.

The matrix depends on geometry only. Inverting it once gives
Gamma = G (alpha_g * V) and w = W (alpha_g * V), independent of the reference
speed U. The section law itself gives w = alpha_g V - 2 Gamma / (a0 c), that
is W = I - diag(2 / (a0 c)) G, so the per-step kernels do one product (G)
and take w from ``downwash_per_circulation`` (2 / (a0 c)).

Station order: theta ascending, so y_m runs from the left tip (+b/2, body y is
left) to the right tip (-b/2). Indices 0..N-1 are the left wing (tip to root),
N..2N-1 the right wing (root to tip); ``left_root_to_tip`` and
``right_root_to_tip`` give each wing in root-to-tip order.
"""
from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from threadpoolctl import threadpool_limits

from aero.errors import check_range
from aero.weissinger import weissinger_matrices

if TYPE_CHECKING:
    from aero.geometry import StripGeometry

TWO_PI = 2.0 * np.pi
# The lifting lines a wing can be solved with: Prandtl's (Glauert's method,
# the thesis') and Weissinger's (aero.weissinger).
LIFTING_LINES = ("prandtl", "weissinger")
_NO_TILT = np.zeros((2, 0, 0))
_NO_TILT.flags.writeable = False


def mirror_halves(M: np.ndarray) -> np.ndarray:
    """Symmetric and antisymmetric blocks of a mirror-symmetric (2N, 2N) matrix.

    For two identical wings, M[P k, P j] = M[k, j] with P the mirror
    k -> 2N - 1 - k. On the left half L (first N stations), with
    A = M[L, L] and C = M[L, P L], and x split into s = x_L + x_P and
    a = x_L - x_P (x_P the mirror stations in L order):
        (M x)_L = S s + D a,   (M x)_P = S s - D a,
    S = (A + C) / 2, D = (A - C) / 2. Half the work of the full product,
    exact for any (also asymmetric) loading. Returns (2, N, N): S^T and D^T
    (transposed, the layout aero.loads.mirror_matvec streams through).
    """
    n2 = M.shape[0]
    n = n2 // 2
    mirror = np.arange(n2)[::-1]
    Ms = 0.5 * (M + M[np.ix_(mirror, mirror)])  # enforce the symmetry to rounding
    A = Ms[:n, :n]
    C = Ms[:n, mirror[:n]]
    return np.ascontiguousarray(np.stack([0.5 * (A + C).T, 0.5 * (A - C).T]))


def mirror_full(S: np.ndarray, D: np.ndarray) -> np.ndarray:
    """The (2N, 2N) mirror-symmetric matrix of blocks S and D (N, N), not
    transposed: the inverse of mirror_halves (A = S + D, C = S - D)."""
    n = S.shape[0]
    left, mirror = np.arange(n), np.arange(2 * n)[::-1][:n]
    M = np.empty((2 * n, 2 * n))
    M[np.ix_(left, left)] = M[np.ix_(mirror, mirror)] = S + D
    M[np.ix_(left, mirror)] = M[np.ix_(mirror, left)] = S - D
    return M


@functools.lru_cache(maxsize=32)
def _influence(span: float, a0: float, theta: tuple[float, ...],
               chord: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """G, W and G's mirror blocks of one geometry (LiftingLine), read-only:
    every lifting line on the same stations, chords and slope shares them (a
    sweep, an ensemble or a batch builds the same wing many times)."""
    theta_k, chord_k = np.array(theta), np.array(chord)
    n = np.arange(1, theta_k.size + 1)
    S = np.sin(np.outer(theta_k, n))                      # (2N, 2N) sin(n theta_k)
    M = S * (4.0 * span / (a0 * chord_k)[:, None] + n[None, :] / np.sin(theta_k)[:, None])
    # One BLAS thread: a threaded inverse and product round differently,
    # and every process (serial, pool, Dask) must build the same matrices.
    with threadpool_limits(limits=1):
        Minv = np.linalg.inv(M)
        G = 2.0 * span * S @ Minv
        W = (S * n[None, :] / np.sin(theta_k)[:, None]) @ Minv
    out = (np.ascontiguousarray(G), np.ascontiguousarray(W))
    out = (*out, mirror_halves(out[0]))
    for a in out:
        a.flags.writeable = False
    return out


class LiftingLine:
    """Prepared full-span lifting-line solver.

    Attributes (all shape (2N,), full span, order as in the module docstring):
        y_m:      station positions across the span, m (left positive)
        chord_m:  chords at the stations, m
        width_m:  strip widths, m
        theta_rad: Glauert angles of the stations
        G: (2N, 2N) matrix, Gamma [m^2/s] = G @ (alpha_g [rad] * V [m/s])
        W: (2N, 2N) matrix, w [m/s] = W @ (alpha_g * V)
        G_halves: (2, N, N) mirror blocks of G (mirror_halves), used by the
            per-step kernels
        downwash_per_circulation: 2 / (a0 c), 1/m: w = alpha_g V - this * Gamma
    """

    def __init__(self, semi_span_m: float, edges_m: np.ndarray, chord_m: np.ndarray, lift_slope_per_rad: float = TWO_PI):
        semi = check_range("semi_span_m", semi_span_m, 0.0, 1e3, "m", low_open=True)
        a0 = check_range("lift_slope_per_rad", lift_slope_per_rad, 0.0, 100.0, "1/rad", low_open=True)
        edges = np.asarray(edges_m, dtype=float)
        chord_half = np.asarray(chord_m, dtype=float)
        n_half = edges.size - 1
        if n_half < 4:
            raise ValueError(f"strips_per_wing: must be >= 4, got {n_half}")
        if chord_half.shape != (n_half,) or np.any(chord_half <= 0.0):
            raise ValueError("chord_m: need one positive chord per strip")
        theta_e = np.arccos(np.clip(edges / semi, -1.0, 1.0))  # root pi/2 -> tip ~0
        theta_mid = 0.5 * (theta_e[:-1] + theta_e[1:])
        width = np.diff(edges)
        # Left wing tip -> root (theta ascending), then right wing root -> tip.
        theta = np.concatenate([theta_mid[::-1], np.pi - theta_mid])
        self.n_per_wing = n_half
        self.semi_span_m = semi
        self.lift_slope_per_rad = a0
        self.theta_rad = theta
        self.y_m = semi * np.cos(theta)
        self.chord_m = np.concatenate([chord_half[::-1], chord_half])
        self.width_m = np.concatenate([width[::-1], width])
        self.left_root_to_tip = np.arange(n_half)[::-1].copy()
        self.right_root_to_tip = np.arange(n_half, 2 * n_half)
        self.downwash_per_circulation = 2.0 / (a0 * self.chord_m)
        self.G, self.W, self.G_halves, self.tilt_halves = self._influence_matrices(edges)

    def _influence_matrices(self, edges_m: np.ndarray) -> tuple[np.ndarray, ...]:
        """G, W, G's mirror blocks and the tilt's (none: Prandtl's line turns
        its force by its own downwash; WeissingerLine) of this geometry."""
        return (*_influence(2.0 * self.semi_span_m, self.lift_slope_per_rad, tuple(self.theta_rad.tolist()),
                            tuple(self.chord_m.tolist())), _NO_TILT)

    @classmethod
    def from_chord(cls, semi_span_m: float, chord_of_y: Callable[[np.ndarray], np.ndarray], strips_per_wing: int = 50,
                   lift_slope_per_rad: float = TWO_PI) -> LiftingLine:
        """Lifting line with uniform Glauert spacing and chord from ``chord_of_y``.

        chord_of_y maps distance from the root (m, numpy array) to chord (m).
        """
        n = int(check_range("strips_per_wing", strips_per_wing, 4, 100000))
        theta_e = np.linspace(np.pi / 2.0, 0.0, n + 1)       # root -> tip
        edges = semi_span_m * np.cos(theta_e)
        edges[0] = 0.0
        y_mid = semi_span_m * np.cos(0.5 * (theta_e[:-1] + theta_e[1:]))
        chord = np.asarray(chord_of_y(y_mid), dtype=float)
        return cls(semi_span_m, edges, chord, lift_slope_per_rad)

    @classmethod
    def from_strips(cls, strips: StripGeometry, lift_slope_per_rad: float = TWO_PI) -> LiftingLine:
        """Lifting line on the strips of :class:`aero.geometry.StripGeometry`."""
        return cls(strips.semi_span_m, strips.edges_m, strips.chord_m, lift_slope_per_rad)

    def solve(self, alpha_geo_rad: float | np.ndarray,
              speed_mps: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Circulation and induced angle for geometric AoA and local speed.

        alpha_geo_rad, speed_mps: (2N,) arrays or scalars, rad and m/s, at the
        stations. Returns (gamma_m2_per_s, alpha_induced_rad), both (2N,).
        """
        n2 = self.y_m.size
        alpha = np.broadcast_to(np.asarray(alpha_geo_rad, dtype=float), (n2,))
        speed = np.broadcast_to(np.asarray(speed_mps, dtype=float), (n2,))
        rhs = alpha * speed
        gamma = self.G @ rhs
        w = self.W @ rhs
        with np.errstate(divide="ignore", invalid="ignore"):
            alpha_i = np.where(speed > 0.0, w / speed, 0.0)
        return gamma, alpha_i


@functools.lru_cache(maxsize=32)
def _weissinger_influence(a0: float, edges: tuple[float, ...], edge_qc_x: tuple[float, ...], y: tuple[float, ...],
                          chord: tuple[float, ...]) -> tuple[np.ndarray, ...]:
    """G, W, G's mirror blocks and the tilt's mirror blocks of one geometry
    (WeissingerLine), read-only and shared as _influence's."""
    chord_k = np.array(chord)
    A, T = weissinger_matrices(np.array(edges), np.array(edge_qc_x), np.array(y), chord_k)
    D = np.diag(2.0 / (a0 * chord_k))
    with threadpool_limits(limits=1):    # the same matrices in every process (_influence)
        G = np.linalg.inv(A)
    W = np.eye(chord_k.size) - D @ G
    out = (np.ascontiguousarray(G), np.ascontiguousarray(W), mirror_halves(G), mirror_halves(A - D - T))
    for a in out:
        a.flags.writeable = False
    return out


class WeissingerLine(LiftingLine):
    """Weissinger's lifting line (aero.weissinger) on the stations of
    LiftingLine, with the same attributes: G, W and G_halves from the
    tangency at 3/4 chord, so that w = alpha_g V - downwash_per_circulation
    Gamma is a section's induced wash there. tilt_halves: the mirror blocks
    of B (aero.weissinger), whose product with Gamma over V is the angle
    (rad) by which the section force turns back from that wash to the
    quarter-chord line's (the induced drag's)."""

    def __init__(self, semi_span_m: float, edges_m: np.ndarray, chord_m: np.ndarray,
                 edge_quarter_chord_x_m: np.ndarray, lift_slope_per_rad: float = TWO_PI):
        qc = np.asarray(edge_quarter_chord_x_m, dtype=float)
        if qc.shape != np.shape(edges_m) or not np.all(np.isfinite(qc)):
            raise ValueError("edge_quarter_chord_x_m: need one finite x per strip edge")
        self.edge_quarter_chord_x_m = qc
        super().__init__(semi_span_m, edges_m, chord_m, lift_slope_per_rad)

    def _influence_matrices(self, edges_m: np.ndarray) -> tuple[np.ndarray, ...]:
        return _weissinger_influence(self.lift_slope_per_rad, tuple(edges_m.tolist()),
                                     tuple(self.edge_quarter_chord_x_m.tolist()), tuple(self.y_m.tolist()),
                                     tuple(self.chord_m.tolist()))

    @classmethod
    def from_strips(cls, strips: StripGeometry, quarter_chord_x_of_y: Callable[[np.ndarray], np.ndarray],
                    lift_slope_per_rad: float = TWO_PI) -> WeissingerLine:
        """Weissinger's line on the strips of aero.geometry.StripGeometry, its
        bound legs through the quarter-chord line x(y) (m, y from the root)."""
        return cls(strips.semi_span_m, strips.edges_m, strips.chord_m, quarter_chord_x_of_y(strips.edges_m),
                   lift_slope_per_rad)
