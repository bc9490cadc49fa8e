"""Argument helpers shared by the subcommands."""
from __future__ import annotations

import argparse
import json
import math
import os
from collections.abc import Callable, Iterable
from pathlib import Path

from aero.errors import range_text
from fwuav_mj.errors import InputError, ParameterError, check_range
from fwuav_mj.studies.parallel import MAX_THREADS


def bounded(name: str, low: float, high: float, unit: str = "", low_open: bool = False,
            integer: bool = False) -> Callable[[str], float | int]:
    """An argparse type that accepts a finite number in [low, high] (or (low, high])."""
    def parse(text: str) -> float | int:
        try:
            value = check_range(name, text, low, high, unit, low_open=low_open)
            if integer and value != math.floor(value):
                raise InputError(f"{name}: must be an integer, got {text!r}")
        except ParameterError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return int(value) if integer else value
    parse.__name__ = name  # argparse names the type in its messages
    return parse


def threads_option(p: argparse.ArgumentParser, what: str, default: int | None = None, note: str = "") -> None:
    """--threads N in [1, MAX_THREADS]: ``what`` (the help's start), the
    default the core count unless ``default``; ``note`` ends the help."""
    shown = "the core count" if default is None else f"{default}"
    p.add_argument("--threads", type=bounded("threads", 1, MAX_THREADS, integer=True),
                   default=(os.cpu_count() or 1) if default is None else default, metavar="N",
                   help=f"{what}, [1, {MAX_THREADS}] (default {shown}{'; ' + note if note else ''})")


def vehicle_input(args: argparse.Namespace) -> Path:
    """The vehicle file a command reads (--vehicle, or the shipped one): an
    input that no output may be."""
    from fwuav_mj.vehicle import default_vehicle_path
    return Path(args.vehicle) if getattr(args, "vehicle", None) else default_vehicle_path()


def write_json(path: str | Path, data: object) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n")


# -- options generated from FlightConfig (fwuav_mj.sim.config) ---------------

def config_option(p: argparse.ArgumentParser, name: str, *, required: bool = False, default: object = None,
                  nargs: str | None = None, const: object = None, help_default: str | None = None,
                  dest: str | None = None, option: str | None = None, help: str | None = None) -> None:
    """Add the option of FlightConfig field ``name``: its unit, range and help
    come from the field (``option``, ``help`` override the name and text).
    The parsed value goes to ``args.<dest>`` (default: the field name); None
    means 'not given' (the case's or the vehicle file's value)."""
    from enum import Enum

    from fwuav_mj.sim.config import field_spec

    m = field_spec(name)
    option, text = option or m["option"], help or m["help"]
    dest = dest or name
    fd = field_default(name)
    if isinstance(fd, Enum):
        p.add_argument(option, dest=dest, choices=[e.value for e in type(fd)], default=default,
                       help=f"{text} (default {fd.value})")
        return
    if m["low"] is None:   # a switch: --no-X sets a True default to False, --X sets a False one to True
        p.add_argument(option, dest=dest, action="store_const", const=fd is not True, default=None, help=text)
        return
    shown = default if default is not None else fd
    numeric = isinstance(shown, (int, float)) and not isinstance(shown, bool)
    default_text = help_default or (f"default {shown:g}" if numeric else "")
    rng = range_text(m["low"], m["high"], m["unit"], m["low_open"])
    extra = dict(nargs=nargs, const=const) if nargs is not None else {}
    p.add_argument(option, dest=dest, metavar=m["metavar"], required=required, default=default, **extra,
                   type=bounded(option.lstrip("-"), m["low"], m["high"], m["unit"], low_open=m["low_open"],
                                integer=m["integer"]),
                   help=f"{text}, {rng}" + (f" ({default_text})" if default_text else ""))


def field_default(name: str) -> object:
    """The default value of a FlightConfig field."""
    from fwuav_mj.sim.config import FlightConfig
    return FlightConfig.__dataclass_fields__[name].default


def config_overrides(args: argparse.Namespace, names: Iterable[str]) -> dict:
    """FlightConfig overrides from parsed options (those not given are left out)."""
    return {n: getattr(args, n) for n in names if getattr(args, n, None) is not None}
