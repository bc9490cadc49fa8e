"""Load and validate a vehicle file (schema in :mod:`fwuav_mj.vehicle.schema`).

Any unknown or missing key, a wrong type, a wrong unit, a value outside its
physical range, or an estimate outside its calibration bounds is an
:class:`~fwuav_mj.errors.InputError` with a one-line message that names the key.
"""
from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import TypeVar

from aero.errors import ParameterError
from fwuav_mj.errors import InputError
from fwuav_mj.vehicle.paths import default_vehicle_path
from fwuav_mj.vehicle.schema import (
    CALIBRATED_SECTION,
    CASE_OPTIONAL,
    SECTIONS,
    SOURCE_PREFIXES,
    Case,
    Param,
    Vehicle,
    check_bounds,
    check_value,
)

_T = TypeVar("_T")


def _parse_param(name: str, raw: object, meta: dict) -> Param:
    if not isinstance(raw, dict):
        raise InputError(f"{name}: expected {{ value, unit, source }}, got {raw!r}")
    extra = set(raw) - {"value", "unit", "source", "bounds", "estimate"}
    if extra:
        raise InputError(f"{name}: unknown field {sorted(extra)[0]!r} (allowed: value, unit, source, bounds, estimate)")
    for req in ("value", "unit", "source"):
        if req not in raw:
            raise InputError(f"{name}: missing field {req!r}")
    if raw["unit"] != meta["unit"]:
        raise InputError(f"{name}: unit must be {meta['unit']!r}, got {raw['unit']!r}")
    source = raw["source"]
    if not isinstance(source, str) or not source.startswith(SOURCE_PREFIXES):
        raise InputError(f"{name}: source must start with one of {', '.join(SOURCE_PREFIXES)}")
    value = check_value(name, raw["value"], meta)
    bounds = raw.get("bounds")
    needs_bounds = source.startswith(("estimate:", "calibrated:")) and meta["kind"] is float \
        and meta["length"] is None
    if bounds is not None:
        if (not isinstance(bounds, list) or len(bounds) != 2
                or not all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds)
                or not bounds[0] <= bounds[1]):
            raise InputError(f"{name}: bounds must be [low, high] numbers, got {bounds!r}")
        bounds = (float(bounds[0]), float(bounds[1]))
        check_bounds(name, value, bounds, meta["unit"])
    elif needs_bounds and source.startswith("calibrated:"):
        raise InputError(f"{name}: a calibrated value needs its bounds")
    estimate = raw.get("estimate")
    if estimate is not None:
        estimate = check_value(f"{name}.estimate", estimate, meta)
        check_bounds(f"{name}.estimate", estimate, bounds, meta["unit"])
    return Param(value, raw["unit"], source, bounds, estimate)


def _parse_section(sec_name: str, raw: object, cls: type[_T], params: dict,
                   optional: set[str] = frozenset()) -> _T:
    if not isinstance(raw, dict):
        raise InputError(f"{sec_name}: expected a table")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in raw:
        if key not in fields:
            raise InputError(f"{sec_name}.{key}: unknown key (allowed: {', '.join(fields)})")
    values = {}
    for key, f in fields.items():
        name = f"{sec_name}.{key}"
        if key not in raw:
            if key in optional:
                values[key] = None
                continue
            raise InputError(f"{name}: missing key")
        p = _parse_param(name, raw[key], f.metadata)
        params[name] = p
        values[key] = p.value
    return cls(**values)


def load_vehicle(path: str | Path | None = None) -> Vehicle:
    """Load and validate a vehicle file (default: the shipped Cleo 1.1).

    Any problem with the file (missing, not a regular file, not UTF-8 TOML,
    or a value the schema refuses) is one InputError naming the file."""
    if path is not None and str(path) == "":
        raise InputError("vehicle file: an empty path")
    path = Path(path) if path is not None else default_vehicle_path()
    if not path.exists():
        raise InputError(f"vehicle file: no such file {str(path)!r}")
    if not path.is_file():
        raise InputError(f"vehicle file: {str(path)!r} is not a file")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"vehicle file {path.name}: cannot read ({exc.strerror})") from None
    if not data.strip():
        raise InputError(f"vehicle file {path.name}: the file is empty")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"vehicle file {path.name}: not UTF-8 text (byte {exc.start}); "
                         "a vehicle file is TOML in UTF-8") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"vehicle file {path.name}: not valid TOML ({exc})") from None
    try:
        return _build(path, raw)
    except ParameterError as exc:
        raise InputError(f"{path.name}: {exc}") from None


def _build(path: Path, raw: dict) -> Vehicle:
    calibrated = {v for v in CALIBRATED_SECTION.values() if v}
    allowed = set(SECTIONS) | {"cases"} | calibrated
    for key in raw:
        if key not in allowed:
            raise InputError(f"{key}: unknown section (allowed: {', '.join(sorted(allowed))})")
    params: dict[str, Param] = {}
    sections = {}
    for name, cls in SECTIONS.items():
        if name not in raw:
            raise InputError(f"{name}: missing section")
        sections[name] = _parse_section(name, raw[name], cls, params)
    cases = {}
    raw_cases = raw.get("cases", {})
    if not isinstance(raw_cases, dict):
        raise InputError("cases: expected a table of [cases.<name>] tables")
    for case_name, case_raw in raw_cases.items():
        cases[case_name] = _parse_section(f"cases.{case_name}", case_raw, Case, params, CASE_OPTIONAL)
    k = sections["kinematics"]
    if len(k.fourier_a_rad) != len(k.fourier_b_rad) + 1:
        raise InputError(f"kinematics.fourier_b_rad: needs one entry fewer than fourier_a_rad (a0 has no sine "
                         f"term), got {len(k.fourier_b_rad)} and {len(k.fourier_a_rad)}")
    tw = sections["twist"]
    if tw.source == "table" and not tw.table_csv:
        raise InputError("twist.table_csv: required when twist.source = 'table'")
    model_params = {m: _parse_model_values(sec, raw.get(sec, {}), params)
                    for m, sec in CALIBRATED_SECTION.items() if sec}
    return Vehicle(path=path, cases=cases, params=params, model_params=model_params, **sections)


def _parse_model_values(sec_name: str, raw: object, params: dict[str, Param]) -> dict[str, Param]:
    """A model's own calibrated values: ``"section.key" = { value, unit,
    source, bounds }`` for parameters the sections define."""
    if not isinstance(raw, dict):
        raise InputError(f"{sec_name}: expected a table")
    out = {}
    for dotted, entry in raw.items():
        sec, _, key = dotted.partition(".")
        cls = SECTIONS.get(sec)
        fields = {f.name: f for f in dataclasses.fields(cls)} if cls else {}
        if key not in fields or dotted not in params:
            raise InputError(f"{sec_name}.{dotted}: not a parameter of the vehicle file")
        out[dotted] = _parse_param(f"{sec_name}.{dotted}", entry, fields[key].metadata)
    return out
