"""Geometric twist theta_gt(phi_w, y, stroke) of the wing (thesis section 3.1.4).

Two sources, one representation: a table per stroke on a (phi_w, y) grid,
interpolated bilinearly (as MATLAB's interp2 in the thesis).

1. Prescribed sectional AoA (thesis section 3.4.1): per stroke, the desired
   sectional AoA is linear in y from root to tip. The twist is built once at a
   design point (V_d, alpha_d, f_d):
       theta_gt = alpha_des - alpha_d - kappa (inflow_d - alpha_d)
   with inflow_d the strip inflow angle at the design condition. kappa = 1
   gives exactly the prescribed AoA at the design point; kappa = 0 is a flat
   (untwisted) wing set at alpha_des - alpha_d.
2. A measured CSV table with columns stroke (down/up), phi_w_rad, y_m,
   theta_gt_rad, forming a full grid per stroke.

Strokes: 0 = downstroke (phi_w_dot < 0), 1 = upstroke. Near each reversal the
two strokes blend linearly over ``blend_fraction`` of the cycle so the loads
have no jump. A query outside a table is an error, never an extrapolation.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from aero.errors import ParameterError
from aero.flow import held_fixed_strip_air_velocity, inflow_angle_rad

if TYPE_CHECKING:
    from aero.kinematics import FlapKinematics

DOWN, UP = 0, 1
STROKE_NAMES = ("down", "up")


@njit(cache=True, inline="always")
def downstroke_weight(phase: float, top_phase: float, bottom_phase: float, blend_fraction: float) -> float:
    """Weight of the downstroke table at cycle phase t/T (scalar), in [0, 1].

    1 inside the downstroke (top -> bottom reversal), 0 inside the upstroke,
    linear ramps of width blend_fraction centred on the two reversals.
    """
    w = 1.0 if ((phase - top_phase) % 1.0) < ((bottom_phase - top_phase) % 1.0) else 0.0
    if blend_fraction > 0.0:
        d_top = (phase - top_phase + 0.5) % 1.0 - 0.5
        d_bot = (phase - bottom_phase + 0.5) % 1.0 - 0.5
        if abs(d_top) < 0.5 * blend_fraction:
            w = 0.5 + d_top / blend_fraction
        elif abs(d_bot) < 0.5 * blend_fraction:
            w = 0.5 - d_bot / blend_fraction
    return w


@njit(cache=True)
def downstroke_weight_rate(phase: float, top_phase: float, bottom_phase: float, blend_fraction: float) -> float:
    """d(downstroke_weight)/d(phase): +1/blend in the window at the top
    reversal, -1/blend in the one at the bottom, 0 elsewhere."""
    if blend_fraction <= 0.0:
        return 0.0
    d_top = (phase - top_phase + 0.5) % 1.0 - 0.5
    d_bot = (phase - bottom_phase + 0.5) % 1.0 - 0.5
    if abs(d_top) < 0.5 * blend_fraction:
        return 1.0 / blend_fraction
    if abs(d_bot) < 0.5 * blend_fraction:
        return -1.0 / blend_fraction
    return 0.0


@dataclass(frozen=True)
class StrokeTable:
    """Twist of one stroke on a grid. phi_rad (nphi,), y_m (ny,) ascending;
    theta_rad (nphi, ny)."""
    phi_rad: np.ndarray
    y_m: np.ndarray
    theta_rad: np.ndarray


def _bilinear_weights(grid: np.ndarray, x: np.ndarray, name: str) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=float)
    tol = 1e-12 * max(1.0, float(np.max(np.abs(grid))))
    if np.any(x < grid[0] - tol) or np.any(x > grid[-1] + tol) or np.any(~np.isfinite(x)):
        bad = x[(x < grid[0] - tol) | (x > grid[-1] + tol) | ~np.isfinite(x)].ravel()[0]
        raise ParameterError(f"twist table: {name} = {bad:g} is outside the table [{grid[0]:g}, {grid[-1]:g}]")
    i = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, grid.size - 2)
    t = np.clip((x - grid[i]) / (grid[i + 1] - grid[i]), 0.0, 1.0)
    return i, t


class TwistTable:
    """Per-stroke twist tables with the stroke-reversal blend."""

    def __init__(self, down: StrokeTable, up: StrokeTable, reversal_phases: tuple[float, float] = (0.0, 0.5),
                 blend_fraction: float = 0.0):
        self.strokes = (down, up)
        self.top_phase, self.bottom_phase = (float(p) for p in reversal_phases)
        self.blend_fraction = float(blend_fraction)
        down_len = (self.bottom_phase - self.top_phase) % 1.0
        shortest = min(down_len, 1.0 - down_len)
        if not 0.0 <= self.blend_fraction < shortest:
            # Two reversal windows would overlap inside the shorter stroke.
            raise ParameterError(f"twist.blend_fraction: must be in [0, {shortest:.3f}) (the shorter stroke's "
                             f"share of the cycle), got {self.blend_fraction:g}")

    def query(self, stroke: int, phi_rad: float | np.ndarray, y_m: float | np.ndarray) -> np.ndarray:
        """Bilinear theta_gt of one stroke at (phi_rad, y_m) (broadcast), rad."""
        tab = self.strokes[stroke]
        phi, y = np.broadcast_arrays(np.asarray(phi_rad, float), np.asarray(y_m, float))
        i, ti = _bilinear_weights(tab.phi_rad, phi, f"phi_w ({STROKE_NAMES[stroke]}stroke)")
        j, tj = _bilinear_weights(tab.y_m, y, "y")
        th = tab.theta_rad
        return ((1 - ti) * (1 - tj) * th[i, j] + ti * (1 - tj) * th[i + 1, j]
                + (1 - ti) * tj * th[i, j + 1] + ti * tj * th[i + 1, j + 1])

    def downstroke_weight(self, phase: float | np.ndarray) -> float | np.ndarray:
        """Weight of the downstroke table at cycle phase t/T, in [0, 1].

        1 inside the downstroke, 0 inside the upstroke, linear ramps of width
        blend_fraction centred on the reversals.
        """
        p = np.asarray(phase, dtype=float)
        w = [downstroke_weight(float(x), self.top_phase, self.bottom_phase, self.blend_fraction)
             for x in p.ravel()]
        return np.asarray(w).reshape(p.shape) if p.ndim else w[0]

    def blended(self, phase: float | np.ndarray, phi_rad: float | np.ndarray,
                y_m: float | np.ndarray) -> float | np.ndarray:
        """theta_gt at phase, phi_w and y with the reversal blend, rad."""
        w = self.downstroke_weight(phase)
        return w * self.query(DOWN, phi_rad, y_m) + (1 - w) * self.query(UP, phi_rad, y_m)

    def check_covers(self, phi_min: float, phi_max: float, y_max: float) -> None:
        """Raise InputError unless both tables cover phi in [min, max] and y in [0, y_max]."""
        for s, tab in enumerate(self.strokes):
            name = STROKE_NAMES[s]
            if tab.phi_rad[0] > phi_min + 1e-12 or tab.phi_rad[-1] < phi_max - 1e-12:
                raise ParameterError(
                    f"twist table: {name}stroke phi_w range [{tab.phi_rad[0]:.4f}, {tab.phi_rad[-1]:.4f}] rad "
                    f"does not cover the flap range [{phi_min:.4f}, {phi_max:.4f}] rad")
            if tab.y_m[0] > 1e-12 or tab.y_m[-1] < y_max - 1e-12:
                raise ParameterError(f"twist table: {name}stroke y range [{tab.y_m[0]:g}, {tab.y_m[-1]:g}] m "
                                 f"does not cover the wing [0, {y_max:g}] m")

    def at_stations(self, station_y_m: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Each stroke's table resampled to stations: (phi grids, (nphi, n) tables).

        Linear in y at the station positions, so that interpolating the
        result linearly in phi at run time is the bilinear interpolation.
        """
        y = np.abs(np.asarray(station_y_m, dtype=float))
        out = []
        for s, tab in enumerate(self.strokes):
            rows = self.query(s, tab.phi_rad[:, None], y[None, :])    # (nphi, n), each element as one query
            out.append((np.ascontiguousarray(tab.phi_rad), np.ascontiguousarray(rows)))
        return out


def _stroke_samples(kin: FlapKinematics, stroke: int, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """phi and phi_dot over one stroke of ``kin``, sorted by phi ascending."""
    top, bot = kin.reversal_phases()
    start, end = (top, bot) if stroke == DOWN else (bot, top)
    length = (end - start) % 1.0
    ph = (start + length * np.linspace(0.0, 1.0, samples)) % 1.0
    t = ph * kin.period_s
    phi, phi_dot = kin.angle_rad(t), kin.rate_radps(t)
    order = np.argsort(phi)
    return phi[order], phi_dot[order]


def prescribed_twist(kin_design: FlapKinematics, station_y_m: np.ndarray, design_speed_mps: float,
                     design_aoa_rad: float,
                     root_tip_aoa_rad: tuple[tuple[float, float], tuple[float, float]],
                     compliance: float, semi_span_m: float, phi_points: int = 41,
                     blend_fraction: float = 0.0) -> TwistTable:
    """Twist table from a prescribed sectional AoA (thesis section 3.4.1).

    kin_design: FlapKinematics at the design frequency.
    station_y_m: (N,) strip stations from the root, m; the y grid is these plus
        root and tip, so the stations are reproduced exactly.
    root_tip_aoa_rad: ((down_root, down_tip), (up_root, up_tip)), rad.
    compliance: kappa in [0, 1].
    """
    y = np.unique(np.concatenate([[0.0], np.asarray(station_y_m, float), [semi_span_m]]))
    tables = []
    for stroke in (DOWN, UP):
        # Nodes uniform in phase: dense near the reversals, where phi_dot
        # changes fastest with phi, so the table stays close to the law there.
        phi_grid, phi_dot = _stroke_samples(kin_design, stroke, int(phi_points))
        root, tip = root_tip_aoa_rad[stroke]
        alpha_des = root + (tip - root) * y / semi_span_m
        u_x, u_z = held_fixed_strip_air_velocity(design_speed_mps, design_aoa_rad,
                                                 phi_grid[:, None], phi_dot[:, None], y[None, :])
        inflow = inflow_angle_rad(u_x, u_z)
        theta = alpha_des[None, :] - design_aoa_rad - compliance * (inflow - design_aoa_rad)
        tables.append(StrokeTable(phi_grid, y, theta))
    return TwistTable(tables[0], tables[1], kin_design.reversal_phases(), blend_fraction)


CSV_COLUMNS = ("stroke", "phi_w_rad", "y_m", "theta_gt_rad")


def read_twist_csv(path: str | Path, reversal_phases: tuple[float, float],
                   blend_fraction: float = 0.0) -> TwistTable:
    """A measured twist table from CSV (columns: stroke, phi_w_rad, y_m, theta_gt_rad).

    stroke is 'down' or 'up'; each stroke must fill a full (phi_w, y) grid.
    """
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"twist.table_csv: no such file {str(path)!r}")
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        cols = tuple(c.strip() for c in (reader.fieldnames or ()))
        if cols != CSV_COLUMNS:
            raise ParameterError(f"twist CSV {path.name}: columns must be {','.join(CSV_COLUMNS)}, "
                                 f"got {','.join(cols) or 'none'}")
        rows = {DOWN: [], UP: []}
        for n, row in enumerate(reader, start=2):
            stroke = row["stroke"].strip().lower()
            if stroke not in STROKE_NAMES:
                raise ParameterError(f"twist CSV {path.name}: line {n}: stroke must be 'down' or 'up', got {row['stroke']!r}")
            try:
                vals = [float(row[c]) for c in CSV_COLUMNS[1:]]
            except (TypeError, ValueError):
                raise ParameterError(f"twist CSV {path.name}: line {n}: phi_w_rad, y_m, theta_gt_rad must be numbers") from None
            if not all(np.isfinite(vals)):
                raise ParameterError(f"twist CSV {path.name}: line {n}: values must be finite")
            rows[STROKE_NAMES.index(stroke)].append(vals)
    tables = []
    for s in (DOWN, UP):
        data = np.array(rows[s], dtype=float).reshape(-1, 3)
        phis, ys = np.unique(data[:, 0]), np.unique(data[:, 1])
        if phis.size < 2 or ys.size < 2 or data.shape[0] != phis.size * ys.size:
            raise ParameterError(f"twist CSV {path.name}: the {STROKE_NAMES[s]}stroke rows must fill a full "
                             f"(phi_w, y) grid of at least 2 x 2 points")
        theta = np.full((phis.size, ys.size), np.nan)
        theta[np.searchsorted(phis, data[:, 0]), np.searchsorted(ys, data[:, 1])] = data[:, 2]
        if np.isnan(theta).any():
            raise ParameterError(f"twist CSV {path.name}: the {STROKE_NAMES[s]}stroke grid has repeated or missing points")
        tables.append(StrokeTable(phis, ys, theta))
    return TwistTable(tables[0], tables[1], reversal_phases, blend_fraction)


def write_twist_csv(table: TwistTable, path: str | Path) -> None:
    """Write a TwistTable in the CSV layout read by :func:`read_twist_csv`."""
    with Path(path).open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for s, tab in enumerate(table.strokes):
            for i, p in enumerate(tab.phi_rad):
                for j, y in enumerate(tab.y_m):
                    w.writerow([STROKE_NAMES[s], repr(float(p)), repr(float(y)), repr(float(tab.theta_rad[i, j]))])
