"""aero.numba_cache.drop_stale_cache: a cached kernel's cache goes when a
module it compiles in changes, and stays while none does."""
from pathlib import Path

from aero.numba_cache import drop_stale_cache


def _files(tmp_path: Path) -> tuple[Path, Path, list[Path]]:
    own, dep = tmp_path / "kern.py", tmp_path / "dep.py"
    own.write_text("x = 1\n")
    dep.write_text("y = 2\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    return own, dep, [cache / "kern.f-1.py311.nbi", cache / "kern.f-1.py311.1.nbc", cache / "dep.g-2.py311.nbi"]


def _write(files: list[Path]) -> None:
    for f in files:
        f.write_bytes(b"cached")


def test_cache_stays_while_the_sources_do_and_goes_when_a_dependency_changes(tmp_path):
    own, dep, cached = _files(tmp_path)
    drop_stale_cache(str(own), [dep])          # first call: no stamp yet, nothing cached to trust
    _write(cached)
    drop_stale_cache(str(own), [dep])          # unchanged sources: the cache is kept
    assert all(f.exists() for f in cached)
    dep.write_text("y = 3\n")
    drop_stale_cache(str(own), [dep])          # a dependency changed: its and the module's cache go
    assert not any(f.exists() for f in cached)
    _write(cached)
    drop_stale_cache(str(own), [dep])
    assert all(f.exists() for f in cached)
    own.write_text("x = 2\n")                  # the module itself changed
    drop_stale_cache(str(own), [dep])
    assert not any(f.exists() for f in cached)
