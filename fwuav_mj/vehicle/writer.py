"""Edit a vehicle file in place, keeping its layout and comments.

The one writer of vehicle files: calibration writes its values through
:func:`write_calibrated`, and everything else (tests making a bad file
included) through :func:`set_param`, :func:`set_fields`, :func:`delete_param`
and :func:`insert_line`. A parameter line is rewritten whole from its fields
(value, unit, source, bounds, estimate); every other line is kept as it is.
"""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fwuav_mj.vehicle.schema import Vehicle

FIELD_ORDER = ("value", "unit", "source", "bounds", "estimate")
_HEADER = re.compile(r"^\s*\[([^\]]+)\]\s*(#.*)?$")


@dataclass(frozen=True)
class Raw:
    """TOML text written as it is (for files that are meant to be wrong)."""
    text: str


def toml_value(value: object) -> str:
    """``value`` as TOML text: bool, int, finite float (exact repr), str, list."""
    if isinstance(value, Raw):
        return value.text
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"toml_value: {value!r} is not a finite number")
        return repr(value)
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"')
        return f'"{escaped}"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"toml_value: cannot write {type(value).__name__}")


def _key_line(lines: list[str], section: str, key: str) -> int:
    current = None
    for i, line in enumerate(lines):
        m = _HEADER.match(line)
        if m:
            current = m.group(1).strip()
        elif current == section and re.match(rf"\s*{re.escape(key)}\s*=", line):
            return i
    raise KeyError(f"[{section}] {key} is not in the vehicle file")


def _param_line(key: str, fields: dict) -> str:
    order = [f for f in FIELD_ORDER if f in fields] + [f for f in fields if f not in FIELD_ORDER]
    return f"{key} = {{ " + ", ".join(f"{f} = {toml_value(fields[f])}" for f in order) + " }"


def set_param(text: str, dotted: str, fields: dict | None) -> str:
    """``text`` with the line of parameter ``section.key`` written from
    ``fields`` (None deletes the line). Keys of ``cases.<name>`` tables are
    addressed as ``cases.<name>.key``."""
    section, _, key = dotted.rpartition(".")
    lines = text.splitlines(keepends=True)
    i = _key_line(lines, section, key)
    if fields is None:
        del lines[i]
    else:
        lines[i] = _param_line(key, fields) + "\n"
    return "".join(lines)


def current_fields(text: str, dotted: str) -> dict:
    """The fields of parameter ``dotted`` as the file has them."""
    table = tomllib.loads(text)
    for part in dotted.split("."):
        table = table[part]
    return dict(table)


def set_fields(text: str, dotted: str, **fields: object) -> str:
    """``text`` with some fields of one parameter changed (others kept)."""
    merged = current_fields(text, dotted)
    merged.update(fields)
    return set_param(text, dotted, merged)


def delete_param(text: str, dotted: str) -> str:
    """``text`` without the line of parameter ``dotted``."""
    return set_param(text, dotted, None)


def insert_line(text: str, section: str, line: str) -> str:
    """``text`` with ``line`` inserted right after the ``[section]`` header."""
    out, done = [], False
    for old in text.splitlines(keepends=True):
        out.append(old)
        m = _HEADER.match(old)
        if m and m.group(1).strip() == section and not done:
            out.append(line.rstrip("\n") + "\n")
            done = True
    if not done:
        raise KeyError(f"[{section}] is not in the vehicle file")
    return "".join(out)


def write_calibrated(path: str | Path, values: dict, vehicle: Vehicle, command: str) -> None:
    """Write calibrated ``{"section.key": value}`` into the vehicle file at path.

    Each parameter gets its new value and the source ``"calibrated:
    <command>; from <its reasoning>"``, keeps its bounds, and keeps the
    estimate calibration started from as ``estimate`` (also when written
    again), so that a calibration stays reproducible (docs/calibration.md).
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    for dotted, value in values.items():
        p = vehicle.params[dotted]
        reason = p.source
        if reason.startswith("calibrated:"):
            reason = reason.split("; from ", 1)[1] if "; from " in reason else reason
        estimate = p.estimate if p.estimate is not None else p.value
        text = set_fields(text, dotted, value=float(value), source=f"calibrated: {command}; from {reason}",
                          estimate=float(estimate))
    path.write_text(text, encoding="utf-8")


def write_model_calibrated(path: str | Path, aero_model: str, values: dict, bounds: dict, vehicle: Vehicle,
                           command: str) -> None:
    """Write an aerodynamic model's own calibrated ``{"section.key": value}``
    into its section of the vehicle file (schema.CALIBRATED_SECTION), each as
    ``"section.key" = { value, unit, source, bounds }``; the shared values
    the other model uses stay as they are."""
    from fwuav_mj.vehicle.schema import CALIBRATED_SECTION
    section = CALIBRATED_SECTION[aero_model]
    path = Path(path)
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    keys = {f'"{d}"' for d in values}
    text = "".join(ln for ln in lines if ln.split("=", 1)[0].strip() not in keys)
    for dotted in reversed(list(values)):
        p = vehicle.params[dotted]
        lo, hi = bounds[dotted]
        fields = dict(value=float(values[dotted]), unit=p.unit, source=f"calibrated: {command}",
                      bounds=[float(lo), float(hi)])
        text = insert_line(text, section, f'"{dotted}" = ' + "{ " + ", ".join(
            f"{k} = {toml_value(v)}" for k, v in fields.items()) + " }")
    path.write_text(text, encoding="utf-8")
