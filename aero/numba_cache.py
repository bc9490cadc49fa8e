"""numba's on-disk cache, kept honest about the modules a cached kernel calls.

numba keys a cached function on its own source file only, and a cached
function holds the machine code of what it calls: a change in a kernel it
calls or inlines from another module, or in a constant it reads from one (a
buffer layout), would load stale code, in it or in a dependency calling
another. A module that caches its kernels calls :func:`drop_stale_cache`
before defining them: it keeps a hash of its own and its dependencies'
sources beside its cache and drops all their cache files when it changes.
It lives in aero so that aero's own kernels (aero.loads, aero.unsteady,
aero.wagner) are guarded too; fwuav_mj's kernels import it from here.
"""
from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType


def drop_stale_cache(module_file: str, dependencies: Sequence[ModuleType | Path]) -> None:
    """Drop the numba cache of the module at module_file if its source or a
    dependency's (a module or a source file) changed since the cache was
    written (module docstring)."""
    own = Path(module_file)
    sources = [Path(m) if isinstance(m, Path) else Path(m.__file__) for m in dependencies] + [own]
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()
    cache = own.parent / "__pycache__"
    stamp = cache / f"{own.stem}.deps-sha256"
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            return
        for source in sources:
            for f in (source.parent / "__pycache__").glob(f"{source.stem}.*.nb[ic]"):
                f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        pass   # a read-only install: numba then does not cache either
