"""The ``fwuav`` command line. Each subcommand lives in its own module under
fwuav_mj.commands; this module only wires them up and turns bad input into a
one-line error with a non-zero exit status."""
from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
from collections.abc import Sequence
from typing import NoReturn

from fwuav_mj import __version__
from fwuav_mj.errors import InputError, ParameterError

# subcommand -> module in fwuav_mj.commands (imported lazily: MuJoCo and
# matplotlib load only for the commands that need them)
COMMANDS = {
    "forces": "forces",
    "fly": "fly",
    "calibrate": "calibrate",
    "bench": "bench",
    "replay": "replay",
    "compare": "compare",
    "recover": "recover",
    "verify-rigid": "verify_rigid",
    "inertia": "inertia",
    "trim": "trim",
    "sweep": "sweep",
    "ensemble": "ensemble",
    "validate": "validate",
}


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is a single line on stderr (exit 2), and a
    negative number in exponent form (``-1e6``) is a value, not an option."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$", re.IGNORECASE)


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="fwuav", description=(
        "Free-flight simulation of the flapping-wing UAV Cleo 1.1 in MuJoCo. "
        "Units: SI, angles in degrees, frequencies in Hz."))
    parser.add_argument("--version", action="version", version=f"fwuav-mj {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    sub.required = True
    for name, module in COMMANDS.items():
        mod = importlib.import_module(f"fwuav_mj.commands.{module}")
        p = sub.add_parser(name, help=mod.HELP, description=mod.DESCRIPTION,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


# The positional arguments of the commands that have them (dest -> metavar).
POSITIONAL = {"replay": {"log": "LOG"}, "compare": {"a": "A.mcap", "b": "B.mcap"}, "recover": {"src": "IN", "dst": "OUT"}}


def _refuse_empty(args: argparse.Namespace) -> None:
    """An option or argument given as "" is an error, not 'not given'."""
    positional = POSITIONAL.get(args.command, {})
    for name, value in vars(args).items():
        if value == "" or (isinstance(value, list) and "" in value):
            option = positional.get(name, "--" + name.replace("_", "-"))
            raise InputError(f"{option}: an empty value")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        _refuse_empty(args)
        return int(args._run(args) or 0)
    except ParameterError as exc:
        print(f"fwuav {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"fwuav {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (``fwuav replay LOG | head``): nothing more to say.
        # Point stdout at /dev/null so that Python's exit flush does not fail again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except OSError as exc:   # a file that could be opened but not written (a full disk): one line, not a trace
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        print(f"fwuav {args.command}: error:{where} {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
