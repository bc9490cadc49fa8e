"""Errors that the command line turns into one-line messages."""


class InputError(ValueError):
    """Bad user input: a value out of range, a malformed file, a missing file.

    The message is one line that names the offending field and what is allowed.
    """


def check_range(name: str, value, low: float, high: float, unit: str = "",
                low_open: bool = False, high_open: bool = False) -> float:
    """Return ``value`` as a float if it is finite and inside [low, high].

    Raises InputError naming ``name`` and the allowed range otherwise. Open ends
    exclude the bound itself (``low_open=True`` means value > low).
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a number, got {value!r}") from None
    lo_ok = x > low if low_open else x >= low
    hi_ok = x < high if high_open else x <= high
    if not (x == x) or not lo_ok or not hi_ok:  # x != x is NaN
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        u = f" {unit}" if unit else ""
        raise InputError(f"{name}: must be in {lb}{low:g}, {high:g}{hb}{u}, got {value!r}")
    return x
