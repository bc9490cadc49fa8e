"""The wing's shed and trailing wake in 3-D, reduced to two filter states per strip.

The ``vortex-wake`` lag of the unsteady model (docs/model.md). The wake is a
planar ring-vortex lattice with one chordwise panel per strip (Katz & Plotkin,
Low-Speed Aerodynamics, 2nd ed., sections 12.3 and 13.9): each strip's bound
ring runs from its quarter-chord line to WAKE_START_CHORDS of its chord behind
its trailing edge, the wake rings behind it carry the strip's circulation of
the moment they were shed and move aft with the flow. With the boundary
condition at the 3/4 chord this lattice is Wagner's problem in 2-D and the
lifting line for a steady load in 3-D; in between its shed vortices are only a
strip wide and have trailing ends, which is what a finite wing's wake lag is.

Where the wake starts is the lattice's one free choice, and it is made in 2-D,
against Theodorsen's plate: the one-panel lattice lumps the bound circulation
at the quarter chord and meets its near wake at one point, so no start gives
Theodorsen's C(k) everywhere. Katz and Plotkin's quarter chord behind the
trailing edge gives Wagner's phi(0) = 1/2 for a step, but a |C(k)| 3-11 %
too high over k = 0.1-0.4; at the trailing edge, phi(0) = 1/3 and too much lag
from k = 0.6 up. WAKE_START_CHORDS = 0.13 is the start whose 2-D C(k) is
nearest Theodorsen's over k = 0.05-0.8 (the largest |C / C_Theodorsen - 1|
there, 7.6 %, against 11 % for the quarter chord): the flap rate's
fundamental and second harmonic over the flights' reduced frequencies, 99 % of
its power with the thesis' flap law. Its step response starts at phi(0) = 0.43
(aero.wake_2d; tests/aero/test_vortex_wake.py).

Its effect on the wing is the upwash at each strip's 3/4-chord point,
relative to a wake frozen at today's circulation (that frozen wake is the
quasi-steady lifting line of aero.lifting_line):

    u_i(t) = sum_k integral_0^inf K_ik(xi) (Gamma_k(t - xi / U) - Gamma_k(t)) dxi,

xi the distance behind the wing, U the speed the wake moves at, K (1/m^2)
the lattice's influence per unit length of wake. Two exponential filters of
each strip's circulation represent it:

    dz_mk/dt = (U / l_m) (Gamma_k - z_mk),
    u = sum_m C_m (z_m - Gamma),

with filter lengths l_m (m) and matrices C_m (1/m) fitted to the lattice's
frequency response, u(kappa) / Gamma(kappa) for kappa = omega / U. Given the
states, Gamma = G (alpha V + u) (aero.lifting_line) solves to
Gamma = G' (alpha V + sum_m C_m z_m) with G' = (I + G sum_m C_m)^-1 G; at
rest (z_m = Gamma) that is G alpha V, the lifting line exactly.

The C_m are smooth across the span: their mirror blocks' singular values fall
by about half from one to the next, so each block is kept to WAKE_RANK terms
(relative size below 1e-2; the validation's numbers do not change in their
fourth digit from rank 6 on), which makes the per-step product a quarter of a
dense one's time.

Frames: the wing's plane at zero flap (x forward, y left, z up), both wings;
stations in the lifting line's order. Pure numpy/numba; SI units.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.optimize import minimize
from threadpoolctl import threadpool_limits

import aero.simd
from aero.lifting_line import mirror_full, mirror_halves
from aero.numba_cache import drop_stale_cache
from aero.simd import LANES, vlane, vload, vmuladd, vzero

# the modules whose kernels or constants these kernels compile in (aero.numba_cache)
drop_stale_cache(__file__, (aero.simd,))

N_FILTERS = 2          # wake_upwash is written for two
WAKE_RANK = 2 * LANES  # two four-lane registers per factor (aero.simd)
# The fit's frequencies, kappa = omega / U in 1/m, log-spaced, each weighted by
# the inverse of the lattice's response there (a relative fit): from a slow
# body mode (0.01 / semi-span) to past a flap law's third harmonic (3 x 5 Hz
# at 6 m/s is 16 1/m, 2.9 / mean chord on Cleo 1.1).
FIT_KAPPA_SPAN = (0.01, 4.0)        # x 1 / semi-span at the low end, x 1 / mean chord at the high
FIT_FREQUENCIES = 60
WAKE_LENGTH_SPANS = 10.0            # wake kept for 10 semi-spans, then a steady horseshoe to infinity
ROWS_PER_MIN_CHORD = 15
FAR_M = 1.0e3
ROWS_PER_BLOCK = 200
# each strip's wake starts this fraction of its chord behind its trailing edge (module docstring)
WAKE_START_CHORDS = 0.13


@njit(cache=True)
def _segment_w(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """z-velocity at (px, py, 0) of a unit vortex segment a -> b in the plane z = 0
    (Biot-Savart; zero on the segment's line)."""
    r1x, r1y, r2x, r2y = px - ax, py - ay, px - bx, py - by
    cz = r1x * r2y - r1y * r2x
    if abs(cz) < 1e-14:
        return 0.0
    n1 = math.sqrt(r1x * r1x + r1y * r1y)
    n2 = math.sqrt(r2x * r2x + r2y * r2y)
    dot = (bx - ax) * (r1x / n1 - r2x / n2) + (by - ay) * (r1y / n1 - r2y / n2)
    return dot / (4.0 * math.pi * cz)


@njit(cache=True, inline="always")
def ring_w(px: float, py: float, front_left_x: float, front_right_x: float, back_left_x: float,
           back_right_x: float, y_left: float, y_right: float) -> float:
    """z-velocity at (px, py, 0) of a unit ring vortex in the plane z = 0 with
    corners at those x on its left (y_left) and right (y_right) edges;
    circulation positive for lift (the front segment runs left to right)."""
    fl, fr, bl, br, yl, yr = front_left_x, front_right_x, back_left_x, back_right_x, y_left, y_right
    return (_segment_w(px, py, fl, yl, fr, yr) + _segment_w(px, py, fr, yr, br, yr)
            + _segment_w(px, py, br, yr, bl, yl) + _segment_w(px, py, bl, yl, fl, yl))


@njit(cache=True)
def ring_rows(px: np.ndarray, py: np.ndarray, x_left: np.ndarray, x_right: np.ndarray, y_left: np.ndarray,
              y_right: np.ndarray, dx: float, first: int, count: int, rows: int, far: float) -> np.ndarray:
    """(count, P, K) z-velocity at points (px, py) of unit ring vortices, rows
    first ... first + count - 1 of ``rows``: row r of strip k spans
    x_left/right - r dx to x_left/right - (r + 1) dx (the last row, rows - 1,
    to ``far`` behind), between its left and right edges (y_left > y_right);
    circulation positive for lift (the front segment runs left to right)."""
    n_p, n_k = px.shape[0], x_left.shape[0]
    out = np.empty((count, n_p, n_k))
    for i in range(count):
        r = first + i
        for k in range(n_k):
            fl, fr = x_left[k] - r * dx, x_right[k] - r * dx
            back = far if r == rows - 1 else dx
            bl, br = fl - back, fr - back
            yl, yr = y_left[k], y_right[k]
            for p in range(n_p):
                out[i, p, k] = ring_w(px[p], py[p], fl, fr, bl, br, yl, yr)
    return out


def _full_span(edge_values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per strip of the full span (the lifting line's order: left tip -> root,
    right root -> tip), the value at its left (+y) and right edges."""
    left = np.concatenate([edge_values[::-1][:-1], edge_values[:-1]])
    right = np.concatenate([edge_values[::-1][1:], edge_values[1:]])
    return left, right


@dataclass(frozen=True)
class WakeLattice:
    """The lattice of one wing pair: the stations' 3/4-chord points (px, py),
    each strip's wake start at its left and right edges (x_left, x_right:
    WAKE_START_CHORDS of the chord behind the trailing edge, where its bound
    ring ends) and
    those edges' y, the row length dx (m) and the number of rows."""
    px: np.ndarray
    py: np.ndarray
    x_left: np.ndarray
    x_right: np.ndarray
    y_left: np.ndarray
    y_right: np.ndarray
    dx_m: float
    rows: int

    @classmethod
    def of_wing(cls, edges_m: np.ndarray, edge_chord_m: np.ndarray, edge_qc_x_m: np.ndarray,
                station_y_m: np.ndarray, station_chord_m: np.ndarray, station_qc_x_m: np.ndarray) -> WakeLattice:
        """edges_m (N+1,): one wing's strip edges from the root; edge_chord_m,
        edge_qc_x_m: chord and quarter-chord x there; station_* (2N,): the
        lifting line's stations (y left positive), chords and quarter-chord x."""
        edges_m = np.asarray(edges_m, dtype=float)
        dx = float(np.min(edge_chord_m)) / ROWS_PER_MIN_CHORD
        n = edges_m.size - 1
        side = np.concatenate([np.ones(n), -np.ones(n)])       # body y of the left wing is +, of the right -
        y_l, y_r = (side * e for e in _full_span(edges_m))
        (c_l, c_r), (q_l, q_r) = _full_span(np.asarray(edge_chord_m)), _full_span(np.asarray(edge_qc_x_m))
        px = np.asarray(station_qc_x_m) - 0.5 * np.asarray(station_chord_m)
        back = 0.75 + WAKE_START_CHORDS       # from the quarter-chord line, chords
        return cls(px, np.asarray(station_y_m, dtype=float), q_l - back * c_l, q_r - back * c_r, y_l, y_r, dx,
                   int(math.ceil(WAKE_LENGTH_SPANS * float(edges_m[-1]) / dx)))

    def influence(self, first: int = 0, count: int | None = None) -> np.ndarray:
        """(count, 2N, 2N) upwash (z-velocity, 1/m) at the 3/4-chord points per
        unit circulation of each strip's ring in rows first ... (r = 0 right
        behind the bound ring; default all rows)."""
        count = self.rows - first if count is None else count
        return ring_rows(self.px, self.py, self.x_left, self.x_right, self.y_left, self.y_right, self.dx_m, first,
                         count, self.rows, FAR_M)

    def response(self, kappa_per_m: np.ndarray) -> np.ndarray:
        """wake_response of all rows, built ROWS_PER_BLOCK rows at a time (the
        rows of a whole wake would take (rows, 2N, 2N) floats at once)."""
        n2 = self.px.size
        out = np.zeros((kappa_per_m.size, n2, n2), dtype=complex)
        for first in range(0, self.rows, ROWS_PER_BLOCK):
            block = self.influence(first, min(ROWS_PER_BLOCK, self.rows - first))
            out += wake_response(block, self.dx_m, kappa_per_m, first)
        return out


def wake_response(rows_k: np.ndarray, dx_m: float, kappa_per_m: np.ndarray, first: int = 0) -> np.ndarray:
    """(n_kappa, 2N, 2N) complex: the upwash per circulation, relative to the
    frozen wake, of a circulation oscillating at kappa = omega / U (1/m), from
    rows first ... of the wake (rows_k, WakeLattice.influence): row r carries
    the circulation shed (r + 1/2) dx / U ago, its middle's age (the
    continuous wake's convolution by the midpoint rule)."""
    xi = (first + np.arange(rows_k.shape[0]) + 0.5) * dx_m
    phase = np.outer(kappa_per_m, xi)
    flat = rows_k.reshape(rows_k.shape[0], -1)
    with threadpool_limits(limits=1):
        re = (np.cos(phase) - 1.0) @ flat
        im = -np.sin(phase) @ flat
    return (re + 1j * im).reshape((kappa_per_m.size,) + rows_k.shape[1:])


def filter_response(kappa_per_m: np.ndarray, lengths_m: np.ndarray) -> np.ndarray:
    """(n_kappa, M): z_m / Gamma - 1 of the filters at kappa, -i kappa l / (1 + i kappa l)."""
    ikl = 1j * np.outer(kappa_per_m, lengths_m)
    return -ikl / (1.0 + ikl)


def _fit_matrices(response: np.ndarray, kappa: np.ndarray, weight: np.ndarray,
                  lengths_m: np.ndarray) -> tuple[np.ndarray, float]:
    """C_m (M, 2N, 2N) by weighted least squares for fixed lengths, and the
    relative residual."""
    basis = filter_response(kappa, lengths_m) * weight[:, None]
    a = np.vstack([basis.real, basis.imag])
    target = response * weight[:, None, None]
    b = np.concatenate([target.real, target.imag]).reshape(a.shape[0], -1)
    with threadpool_limits(limits=1):
        c, *_ = np.linalg.lstsq(a, b, rcond=None)
        residual = float(np.linalg.norm(a @ c - b) / np.linalg.norm(b))
    return c.reshape((lengths_m.size,) + response.shape[1:]), residual


def fit_filters(response: np.ndarray, kappa: np.ndarray, weight: np.ndarray,
                start_lengths_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Filter lengths (M,), ascending, and matrices that fit the response best
    (Nelder-Mead on log l, least squares for C inside), and the residual."""
    def cost(log_l: np.ndarray) -> float:
        return _fit_matrices(response, kappa, weight, np.exp(log_l))[1]
    best = minimize(cost, np.log(start_lengths_m), method="Nelder-Mead",
                    options=dict(maxiter=300, xatol=1e-4, fatol=1e-7))
    lengths = np.sort(np.exp(best.x))
    c, residual = _fit_matrices(response, kappa, weight, lengths)
    return lengths, c, residual


@functools.lru_cache(maxsize=8)
def _wake_fit(edges: tuple, edge_chord: tuple, edge_qc_x: tuple, station_y: tuple, station_chord: tuple,
              station_qc_x: tuple) -> tuple:
    """The filters of one geometry: lengths, factors, the kept sum of C_m and
    the fit's residual (the lattice depends on the geometry only, not on the
    section's lift slope, which an ensemble may vary)."""
    arr = np.array
    lattice = WakeLattice.of_wing(arr(edges), arr(edge_chord), arr(edge_qc_x), arr(station_y), arr(station_chord),
                                  arr(station_qc_x))
    semi, mean_chord = edges[-1], float(np.mean(station_chord))
    kappa = np.geomspace(FIT_KAPPA_SPAN[0] / semi, FIT_KAPPA_SPAN[1] / mean_chord, FIT_FREQUENCIES)
    response = lattice.response(kappa)
    weight = 1.0 / np.linalg.norm(response.reshape(FIT_FREQUENCIES, -1), axis=1)
    lengths, c, residual = fit_filters(response, kappa, weight, np.array([0.4 * mean_chord, 2.0 * mean_chord]))
    with threadpool_limits(limits=1):
        factors = [low_rank_factors(m) for m in c]
        c_kept = sum(kept_matrix(v, ut) for v, ut in factors)
    wake_v = np.ascontiguousarray(np.stack([v for v, _ in factors]))
    wake_ut = np.ascontiguousarray(np.stack([ut for _, ut in factors]))
    out = (lengths, wake_v, wake_ut, c_kept, residual)
    for x in out[:4]:
        x.flags.writeable = False
    return out


@functools.lru_cache(maxsize=32)
def _vortex_wake(edges: tuple, edge_chord: tuple, edge_qc_x: tuple, station_y: tuple, station_chord: tuple,
                 station_qc_x: tuple, G_bytes: bytes) -> tuple:
    lengths, wake_v, wake_ut, c_kept, residual = _wake_fit(edges, edge_chord, edge_qc_x, station_y, station_chord,
                                                           station_qc_x)
    n = len(station_y)
    G = np.frombuffer(G_bytes).reshape(n, n)
    with threadpool_limits(limits=1):
        G_wake = np.linalg.solve(np.eye(n) + G @ c_kept, G)
    halves = mirror_halves(G_wake)
    halves.flags.writeable = False
    return lengths, wake_v, wake_ut, halves, residual


def low_rank_factors(C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For the mirror blocks S and D of a mirror-symmetric C (2N, 2N)
    (aero.lifting_line.mirror_halves), their singular value decompositions
    kept to WAKE_RANK terms, block = (U Sigma) V^T: V (2, N, WAKE_RANK) and
    (U Sigma)^T (2, WAKE_RANK, N) (zero-padded if N < WAKE_RANK)."""
    halves = mirror_halves(C)
    n = C.shape[0] // 2
    r = min(WAKE_RANK, n)
    v, ut = np.zeros((2, n, WAKE_RANK)), np.zeros((2, WAKE_RANK, n))
    for b in range(2):
        u, sigma, vt = np.linalg.svd(halves[b].T)
        v[b, :, :r], ut[b, :r] = vt[:r].T, (u[:, :r] * sigma[:r]).T
    return v, ut


def kept_matrix(v: np.ndarray, ut: np.ndarray) -> np.ndarray:
    """The (2N, 2N) matrix of one filter's kept factors V (2, N, r) and
    (U Sigma)^T (2, r, N) (low_rank_factors)."""
    return mirror_full(ut[0].T @ v[0].T, ut[1].T @ v[1].T)


@njit(cache=True, inline="always")
def _project(v: np.ndarray, x: np.ndarray, n: int) -> tuple:
    """V^T x of one factor V (N, WAKE_RANK) as two four-lane registers."""
    lo, hi = vzero(), vzero()
    for j in range(n):
        lo = vmuladd(lo, vload(v, j, 0), x[j])
        hi = vmuladd(hi, vload(v, j, LANES), x[j])
    return lo, hi


@njit(cache=True, inline="always")
def _project_filter(v: np.ndarray, z: np.ndarray, sym: np.ndarray, anti: np.ndarray, n: int) -> tuple:
    """One filter's state z (2N,) split into its mirror sums z_L + z_P and
    differences z_L - z_P (into sym, anti (N,)), each projected on its block's
    V (v: (2, N, WAKE_RANK)): (S lo, S hi, D lo, D hi) four-lane registers."""
    n2 = 2 * n
    for j in range(n):
        sym[j], anti[j] = z[j] + z[n2 - 1 - j], z[j] - z[n2 - 1 - j]
    slo, shi = _project(v[0], sym, n)
    dlo, dhi = _project(v[1], anti, n)
    return slo, shi, dlo, dhi


@njit(cache=True, inline="always")
def _expand(acc: object, ut: np.ndarray, i0: int, lo: object, hi: object) -> object:
    """acc + ((U Sigma) p)[i0:i0 + 4] for p = (lo, hi), ut = (U Sigma)^T."""
    for q in range(LANES):
        acc = vmuladd(acc, vload(ut, q, i0), vlane(lo, q))
    for q in range(LANES):
        acc = vmuladd(acc, vload(ut, LANES + q, i0), vlane(hi, q))
    return acc


@njit(cache=True, inline="always")
def wake_upwash(wake_v: np.ndarray, wake_ut: np.ndarray, states: np.ndarray, out: np.ndarray,
                scratch: np.ndarray) -> None:
    """out (2N,) = sum_m C_m states[m] from the low-rank mirror factors of
    vortex_wake, wake_v (N_FILTERS, 2, N, WAKE_RANK) and wake_ut (N_FILTERS,
    2, WAKE_RANK, N); states (>= N_FILTERS, 2N) in the lifting line's
    station order; scratch (>= 2N,). Every sum in a fixed order, four rows at
    a time in registers (aero.simd; bit-reproducible); the last block of four
    may overlap the one before it, which writes the same values again."""
    n2 = out.shape[0]
    n = n2 // 2
    sym, anti = scratch[:n], scratch[n:n2]
    # the filters are the state array's first two rows (aero.unsteady X_LAG1, X_LAG2)
    s0lo, s0hi, d0lo, d0hi = _project_filter(wake_v[0], states[0], sym, anti, n)
    s1lo, s1hi, d1lo, d1hi = _project_filter(wake_v[1], states[1], sym, anti, n)
    k = 0
    while k < n:
        i0 = min(k, n - LANES)
        ys = _expand(_expand(vzero(), wake_ut[0, 0], i0, s0lo, s0hi), wake_ut[1, 0], i0, s1lo, s1hi)
        yd = _expand(_expand(vzero(), wake_ut[0, 1], i0, d0lo, d0hi), wake_ut[1, 1], i0, d1lo, d1hi)
        for lane in range(LANES):
            a, b = vlane(ys, lane), vlane(yd, lane)
            out[i0 + lane] = a + b
            out[n2 - 1 - i0 - lane] = a - b
        k += LANES


def vortex_wake(edges_m: np.ndarray, edge_chord_m: np.ndarray, edge_qc_x_m: np.ndarray, station_y_m: np.ndarray,
                station_chord_m: np.ndarray, station_qc_x_m: np.ndarray,
                G: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """The reduced wake of one geometry (module docstring), built once per
    geometry and process (read-only arrays): filter lengths l (N_FILTERS,) m;
    the filters' matrices as low-rank mirror factors V (N_FILTERS, 2, N,
    WAKE_RANK) and (U Sigma)^T (N_FILTERS, 2, WAKE_RANK, N), 1/m
    (low_rank_factors; wake_upwash multiplies by them); the lifting line's
    G' as mirror blocks (2, N, N), m; and the fit's relative residual.

    edges_m (N+1,): one wing's strip edges from the root; edge_chord_m,
    edge_qc_x_m: chord and quarter-chord x there; station_* (2N,): the
    lifting line's stations (y left positive), chords and quarter-chord x;
    G: the lifting line's (2N, 2N) matrix (aero.lifting_line)."""
    t = lambda a: tuple(np.asarray(a, dtype=float).tolist())  # noqa: E731
    return _vortex_wake(t(edges_m), t(edge_chord_m), t(edge_qc_x_m), t(station_y_m), t(station_chord_m),
                        t(station_qc_x_m), np.ascontiguousarray(G, dtype=float).tobytes())
