"""Wing strip geometry of thesis eqs 3.2-3.4.

Sections s = 1 ... M+1 from root to tip, with M = fit_strip_count (50 in the
thesis). Eq 3.3 places section s at y(s) = A sin(B s + C) from the root; eq 3.4
gives its chord c(s) as a fifth-order polynomial. A wing of N strips uses the
normalised section coordinate s = 1 + M k / N, k = 0 ... N, so that N = M is
exactly the thesis and any N >= 4 is the same wing, finer or coarser.

Lengths in m; y is the distance from the wing root (hinge) along the span.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from aero.errors import ParameterError, check_range


@dataclass(frozen=True)
class StripGeometry:
    """One wing cut into strips.

    edges_m:  (N+1,) section positions from root to tip, m (eq 3.3).
    y_m:      (N,) strip stations (midpoint in the Glauert angle), m.
    width_m:  (N,) strip widths, m.
    chord_m:  (N,) chords at the stations, m (eq 3.4).
    semi_span_m: the eq 3.3 amplitude A, the half span along the wing, m.
    """
    edges_m: np.ndarray
    y_m: np.ndarray
    width_m: np.ndarray
    chord_m: np.ndarray
    semi_span_m: float

    @property
    def area_m2(self) -> float:
        """One wing's planform area, m^2 (strip sum)."""
        return float(np.sum(self.chord_m * self.width_m))

    @property
    def mean_chord_m(self) -> float:
        return self.area_m2 / float(self.edges_m[-1] - self.edges_m[0])

    @property
    def centroid_m(self) -> float:
        """Spanwise area centroid from the root, m."""
        return float(np.sum(self.chord_m * self.width_m * self.y_m)) / self.area_m2


class ChordLaw:
    """Eqs 3.3 and 3.4 of one wing: section <-> y, and chord as a function of y."""

    def __init__(self, span_fit_A_m: float, span_fit_B: float, span_fit_C: float,
                 chord_poly_m: Sequence[float] | np.ndarray, fit_strip_count: int):
        self.A = float(span_fit_A_m)
        self.B = float(span_fit_B)
        self.C = float(span_fit_C)
        self.poly = np.asarray(chord_poly_m, dtype=float)  # highest power first
        self.fit_strip_count = int(fit_strip_count)

    @property
    def semi_span_m(self) -> float:
        return self.A

    def y_of_section(self, s: float | np.ndarray) -> float | np.ndarray:
        """Eq 3.3: distance from the root of section s, m."""
        return self.A * np.sin(self.B * np.asarray(s, dtype=float) + self.C)

    def section_of_y(self, y_m: float | np.ndarray) -> float | np.ndarray:
        """Inverse of eq 3.3 on [0, A]."""
        ratio = np.clip(np.asarray(y_m, dtype=float) / self.A, 0.0, 1.0)
        return (np.arcsin(ratio) - self.C) / self.B

    def chord_of_section(self, s: float | np.ndarray) -> float | np.ndarray:
        """Eq 3.4: chord of section s, m."""
        return np.polyval(self.poly, np.asarray(s, dtype=float))

    def chord_of_y(self, y_m: float | np.ndarray) -> float | np.ndarray:
        """Chord at distance y_m from the root, m (eqs 3.3 and 3.4 combined)."""
        return self.chord_of_section(self.section_of_y(y_m))

    def quarter_chord_x_of_y(self, y_m: float | np.ndarray) -> np.ndarray:
        """Where the quarter-chord point lies along the wing's x (forward) from
        the hinge axis at y_m, m: 0 for the thesis wing (its quarter-chord
        line is the hinge line)."""
        return np.zeros(np.shape(y_m))

    def section_edges(self, strips: int) -> np.ndarray:
        """Normalised section coordinates of the N+1 strip edges."""
        strips = int(check_range("strips", strips, 4, 100000))
        return 1.0 + self.fit_strip_count * np.arange(strips + 1) / strips

    def strips(self, strips: int) -> StripGeometry:
        """The wing cut into ``strips`` strips along the eq 3.3 sections.

        Stations sit at the midpoint of each strip in the Glauert angle
        theta = arccos(y / A), so that they are the collocation points of the
        lifting line (eq 3.2).
        """
        s = self.section_edges(strips)
        edges = self.y_of_section(s)
        theta_e = np.arccos(np.clip(edges / self.A, -1.0, 1.0))
        theta_mid = 0.5 * (theta_e[:-1] + theta_e[1:])
        y = self.A * np.cos(theta_mid)
        return StripGeometry(edges_m=edges, y_m=y, width_m=np.diff(edges),
                             chord_m=self.chord_of_y(y), semi_span_m=self.A)


class TableChordLaw(ChordLaw):
    """A wing given by a table of chord against span, y_m (K,) from 0 (the
    root) to the tip, strictly increasing, and chord_m (K,) > 0, m; and,
    optionally, the leading edge's x (forward) from the hinge axis, le_x_m
    (K,), m (default c/4: the quarter-chord line on the hinge line).

    Sections are cosine-spaced like eq 3.3 (its form with A the table's last
    y, B = pi / (2 M), C = -B), so that the strips are the lifting line's
    Glauert stations as for the thesis wing; chord and leading edge are
    interpolated linearly in y. The strips sit at their quarter-chord points
    (le_x - c/4), which their velocities and moment arms use; the lifting
    line's trailing vortices stay on the span axis (a swept or curved
    quarter-chord line does not change the induced angles).
    """

    def __init__(self, y_m: Sequence[float] | np.ndarray, chord_m: Sequence[float] | np.ndarray,
                 fit_strip_count: int = 50, le_x_m: Sequence[float] | np.ndarray | None = None):
        y, c = np.asarray(y_m, dtype=float), np.asarray(chord_m, dtype=float)
        if y.ndim != 1 or y.shape != c.shape or y.size < 2:
            raise ParameterError("planform table: needs at least two (y, chord) rows")
        if y[0] != 0.0 or not np.all(np.diff(y) > 0.0):
            raise ParameterError("planform table: y must start at 0 (the root) and increase strictly")
        if not (np.all(np.isfinite(c)) and np.all(c > 0.0)):
            raise ParameterError("planform table: every chord must be a positive number")
        le = 0.25 * c if le_x_m is None else np.asarray(le_x_m, dtype=float)
        if le.shape != y.shape or not np.all(np.isfinite(le)) or np.any(np.abs(le) > 10.0 * c.max()):
            raise ParameterError("planform table: le_x_m needs one finite leading-edge x per row, within 10 chords")
        b = np.pi / (2.0 * int(fit_strip_count))
        super().__init__(float(y[-1]), b, -b, [0.0], fit_strip_count)
        self.table_y_m, self.table_chord_m, self.table_le_x_m = y, c, le

    def chord_of_section(self, s: float | np.ndarray) -> float | np.ndarray:
        return self.chord_of_y(self.y_of_section(s))

    def chord_of_y(self, y_m: float | np.ndarray) -> float | np.ndarray:
        return np.interp(np.asarray(y_m, dtype=float), self.table_y_m, self.table_chord_m)

    def quarter_chord_x_of_y(self, y_m: float | np.ndarray) -> np.ndarray:
        y = np.asarray(y_m, dtype=float)
        return np.interp(y, self.table_y_m, self.table_le_x_m) - 0.25 * self.chord_of_y(y)
