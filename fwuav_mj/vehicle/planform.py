"""A wing planform given as a table in a CSV file (columns y_m, chord_m[, le_x_m]).

y_m is the distance from the wing root (the hinge) along the span and chord_m
the chord there, both in m, from y = 0 to the tip; le_x_m, optional, is the
leading edge's x (forward) from the hinge axis, m (without it: c/4, the
quarter-chord line on the hinge line). aero.geometry.TableChordLaw turns the
table into strips.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from fwuav_mj.errors import InputError

COLUMNS = ("y_m", "chord_m")
OPTIONAL_COLUMNS = ("le_x_m",)


def read_planform_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(y_m (K,), chord_m (K,), le_x_m (K,) or None) of a planform CSV;
    one-line InputError naming the file and line."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"wing.planform_csv: no such file {str(path)!r}")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"wing.planform_csv {path.name}: cannot read ({exc})") from None
    reader = csv.DictReader(text.splitlines())
    names = tuple(c.strip() for c in (reader.fieldnames or ()))
    if names not in (COLUMNS, COLUMNS + OPTIONAL_COLUMNS):
        raise InputError(f"planform CSV {path.name}: columns must be {','.join(COLUMNS)} "
                         f"or {','.join(COLUMNS + OPTIONAL_COLUMNS)}")
    reader.fieldnames = list(names)
    rows = []
    for n, row in enumerate(reader, start=2):
        try:
            rows.append(tuple(float(row[k]) for k in names))
        except (TypeError, ValueError):
            raise InputError(f"planform CSV {path.name}: line {n}: {', '.join(names)} must be numbers") from None
    table = np.array(rows, dtype=float).reshape(-1, len(names))
    return table[:, 0], table[:, 1], (table[:, 2] if len(names) == 3 else None)
