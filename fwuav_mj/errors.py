"""Errors that the command line shows as one line with exit status 2.

:class:`InputError` is bad user input (an option, a file, a path). It is an
:class:`aero.errors.ParameterError`, the error of a parameter the
aerodynamics cannot use, so that one ``except ParameterError`` catches both.
"""
from __future__ import annotations

from aero.errors import ParameterError, check_range

__all__ = ["InputError", "ParameterError", "check_range"]


class InputError(ParameterError):
    """Bad user input; the message is one line naming the field and what is allowed."""
