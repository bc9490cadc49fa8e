"""Argument helpers shared by the subcommands."""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from fwuav_mj.errors import InputError, ParameterError, check_range


def bounded(name: str, low: float, high: float, unit: str = "", low_open=False, integer=False):
    """An argparse type that accepts a finite number in [low, high] (or (low, high])."""
    def parse(text: str):
        try:
            value = check_range(name, text, low, high, unit, low_open=low_open)
            if integer and value != math.floor(value):
                raise InputError(f"{name}: must be an integer, got {text!r}")
        except ParameterError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return int(value) if integer else value
    parse.__name__ = name  # argparse names the type in its messages
    return parse


def write_json(path, data) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n")
