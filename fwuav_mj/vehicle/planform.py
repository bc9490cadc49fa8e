"""A wing planform given as a table in a CSV file (columns y_m, chord_m).

y_m is the distance from the wing root (the hinge) along the span and chord_m
the chord there, both in m, from y = 0 to the tip; aero.geometry.TableChordLaw
turns the table into strips.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from fwuav_mj.errors import InputError

COLUMNS = ("y_m", "chord_m")


def read_planform_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(y_m (K,), chord_m (K,)) of a planform CSV; one-line InputError naming the file and line."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"wing.planform_csv: no such file {str(path)!r}")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"wing.planform_csv {path.name}: cannot read ({exc})") from None
    reader = csv.DictReader(text.splitlines())
    if tuple(c.strip() for c in (reader.fieldnames or ())) != COLUMNS:
        raise InputError(f"planform CSV {path.name}: columns must be {','.join(COLUMNS)}")
    rows = []
    for n, row in enumerate(reader, start=2):
        try:
            rows.append((float(row["y_m"]), float(row["chord_m"])))
        except (TypeError, ValueError):
            raise InputError(f"planform CSV {path.name}: line {n}: y_m and chord_m must be numbers") from None
    table = np.array(rows, dtype=float).reshape(-1, 2)
    return table[:, 0], table[:, 1]
