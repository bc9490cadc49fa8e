"""The error the aerodynamics raise for a parameter they cannot use.

Its message is one line that names the parameter and what is allowed, so that
a caller can show it as it is (the ``fwuav`` command line does).
"""
from __future__ import annotations


class ParameterError(ValueError):
    """A parameter or table outside what the aerodynamic model can use."""


def range_text(low: float, high: float, unit: str = "", low_open: bool = False, high_open: bool = False) -> str:
    """An interval as the messages and --help show it: "(0, 20] Hz"."""
    u = f" {unit}" if unit else ""
    return f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{u}"


def check_range(name: str, value: object, low: float, high: float, unit: str = "",
                low_open: bool = False, high_open: bool = False) -> float:
    """Return ``value`` as a float if it is finite and inside [low, high].

    Raises ParameterError naming ``name`` and the allowed range otherwise. Open
    ends exclude the bound itself (``low_open=True`` means value > low). This is
    the one range check of the code base; run inputs and the vehicle file use it.
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}: expected a number, got {value!r}") from None
    lo_ok = x > low if low_open else x >= low
    hi_ok = x < high if high_open else x <= high
    if not (x == x) or not lo_ok or not hi_ok:  # x != x is NaN
        raise ParameterError(f"{name}: must be in {range_text(low, high, unit, low_open, high_open)}, got {value!r}")
    return x
