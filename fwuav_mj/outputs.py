"""Output paths checked before any work is done, and created exclusively.

Every command checks its outputs (a log, a summary JSON, a plot or CSV
folder) before it flies or reads anything, so that a bad path is a one-line
:class:`~fwuav_mj.errors.InputError` at once and never a traceback after the
work; an output that is one of the command's inputs is refused, so nothing
already written is lost. Checking creates nothing (another process may be
watching the path); only create_exclusive makes a file.
"""
from __future__ import annotations

import errno
import os
from collections.abc import Iterable
from pathlib import Path

from fwuav_mj.errors import InputError


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def _refuse_inputs(path: Path, option: str, inputs: Iterable) -> None:
    for given in inputs:
        if given is not None and (_same_file(path, Path(given)) or path.resolve() == Path(given).resolve()):
            raise InputError(f"{option}: {str(path)!r} is also an input of this command; choose another path")


SYSTEM_DIRS = ("/proc", "/sys", "/dev")   # pseudo-files: never a place for outputs


def _refuse_system(path: Path, option: str) -> None:
    resolved = path.resolve()
    for d in map(Path, SYSTEM_DIRS):
        if resolved == d or d in resolved.parents:
            raise InputError(f"{option}: {str(path)!r} is a system path ({d}), not a place for outputs")


def _writable_folder(folder: Path, option: str, target: Path) -> None:
    """The nearest existing folder at or above ``folder`` is a folder we may write in."""
    for ancestor in (folder, *folder.parents):
        if ancestor.exists():
            if not ancestor.is_dir():
                raise InputError(f"{option}: {str(ancestor)!r} is not a directory (in {str(target)!r})")
            if not os.access(ancestor, os.W_OK | os.X_OK):
                raise InputError(f"{option}: cannot write in {str(ancestor)!r} (permission denied)")
            return


def _common(path: str | Path, option: str, inputs: Iterable) -> Path:
    if str(path) == "":
        raise InputError(f"{option}: an empty path")
    p = Path(path)
    _refuse_inputs(p, option, inputs)
    _refuse_system(p, option)
    return p


def check_output_file(path: str | Path, option: str, inputs: Iterable = (), overwrite: bool = True) -> Path:
    """``path`` as a file this command may write: not empty, not one of
    ``inputs``, not a system path, not a directory or device, writable where
    it is (its folders are made when it is written), and, unless ``overwrite``,
    not there yet. Nothing is created."""
    p = _common(path, option, inputs)
    if str(path).endswith(("/", os.sep)):
        raise InputError(f"{option}: {str(path)!r} names a directory, not a file")
    if p.exists():
        if p.is_dir():
            raise InputError(f"{option}: {str(p)!r} is a directory, not a file")
        if not p.is_file():
            raise InputError(f"{option}: {str(p)!r} is not a regular file")
        if not overwrite:
            raise InputError(f"{option}: {str(p)!r} exists; choose another path (or --force to overwrite)")
        if not os.access(p, os.W_OK):
            raise InputError(f"{option}: cannot write {str(p)!r} (permission denied)")
        return p
    _writable_folder(p.parent, option, p)
    return p


def check_output_dir(path: str | Path, option: str, inputs: Iterable = ()) -> Path:
    """``path`` as a folder this command may write files into (made when written)."""
    p = _common(path, option, inputs)
    if p.exists() and not p.is_dir():
        raise InputError(f"{option}: {str(p)!r} is a file, not a directory")
    _writable_folder(p, option, p)
    return p


def create_exclusive(path: str | Path, option: str, overwrite: bool = False, inputs: Iterable = ()) -> Path:
    """Create the file at ``path`` now (O_EXCL unless ``overwrite``), so that
    two runs can never write one file; InputError if it exists, is one of
    ``inputs`` or cannot be made."""
    p = check_output_file(path, option, inputs=inputs, overwrite=overwrite)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{option}: cannot create the directory {str(p.parent)!r} ({_reason(exc)})") from None
    flags = os.O_CREAT | os.O_WRONLY | (os.O_TRUNC if overwrite else os.O_EXCL)
    try:
        fd = os.open(p, flags, 0o644)
    except FileExistsError:
        raise InputError(f"{option}: {str(p)!r} exists; choose another path (or --force to overwrite)") from None
    except OSError as exc:
        if exc.errno == errno.EISDIR:
            raise InputError(f"{option}: {str(p)!r} is a directory, not a file") from None
        raise InputError(f"{option}: cannot create {str(p)!r} ({_reason(exc)})") from None
    os.close(fd)
    return p


def check_outputs(inputs: Iterable = (), files: dict | None = None, dirs: dict | None = None) -> None:
    """Check every output of a command at once: ``files`` and ``dirs`` map an
    option to its path (None: not asked for); ``inputs`` are the command's
    input paths (None entries ignored), which no output may be."""
    inputs = [i for i in inputs if i is not None]
    for option, path in (dirs or {}).items():
        if path is not None:
            check_output_dir(path, option, inputs)
    for option, path in (files or {}).items():
        if path is not None:
            check_output_file(path, option, inputs)


def save_figure(fig: object, path: str | Path, dpi: int = 100) -> Path:
    """Lay out a matplotlib figure, write it to ``path`` (its folders made)
    and close it; returns the path."""
    import matplotlib.pyplot as plt
    path = Path(path)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
