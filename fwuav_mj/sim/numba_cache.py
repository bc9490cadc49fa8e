"""numba's on-disk cache, kept honest about the modules a cached kernel calls.

numba keys a cached function on its own source file only: a change in a
kernel it calls or inlines from another module, or in a constant it reads
from one (a buffer layout), would load stale machine code. A module that
caches its kernels calls :func:`drop_stale_cache` before defining them: it
keeps a hash of its own and its dependencies' sources beside the cache and
drops the module's cache files when the hash changes.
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
        for f in cache.glob(f"{own.stem}.*.nb[ic]"):
            f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        pass   # a read-only install: numba then does not cache either
