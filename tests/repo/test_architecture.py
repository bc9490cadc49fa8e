"""Repository-wide rules of the layout (README, Architecture)."""
from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CODE_DIRS = ("aero", "fwuav_mj")
MAX_MODULE_LINES = 400


def _modules(*dirs):
    for d in dirs:
        yield from sorted((ROOT / d).rglob("*.py"))


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_aero_never_imports_fwuav_mj_or_mujoco():
    """Arrows point one way: aero/ is aerodynamics only (no MuJoCo, no
    fwuav_mj), checked on every import statement of every module."""
    for path in _modules("aero"):
        bad = {n for n in _imports(path) if n.split(".")[0] in ("fwuav_mj", "mujoco")}
        assert not bad, f"{path.relative_to(ROOT)} imports {sorted(bad)}"


def test_vehicle_package_is_mujoco_free():
    """fwuav_mj/vehicle/ (the vehicle file and mass properties) imports no
    MuJoCo, directly or through what it imports."""
    code = ("import sys, fwuav_mj.vehicle, fwuav_mj.vehicle.mass, fwuav_mj.vehicle.writer, "
            "fwuav_mj.vehicle.aero_model; fwuav_mj.vehicle.load_vehicle(); "
            "assert 'mujoco' not in sys.modules, sorted(m for m in sys.modules if m.startswith('fwuav'))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_no_module_is_over_400_lines():
    """Small modules, a concept each."""
    long = {str(p.relative_to(ROOT)): n for p in _modules(*CODE_DIRS)
            if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not long, long


def test_no_reference_outside_the_repository():
    """Code, tests, models and README cite the thesis or docs/, never a
    design file outside the repository or the issue tracker."""
    pattern = re.compile(r"DESIGN\.md|\bissue [0-9]|\.\./shared", re.IGNORECASE)
    hits = []
    for d in ("aero", "fwuav_mj", "models", "tests", "docs"):
        for p in sorted((ROOT / d).rglob("*")):
            if p.suffix in (".py", ".md", ".toml", ".xml") and p != Path(__file__):
                hits += [f"{p.relative_to(ROOT)}:{i}" for i, line in enumerate(p.read_text().splitlines(), 1)
                         if pattern.search(line)]
    readme = (ROOT / "README.md").read_text().splitlines()
    hits += [f"README.md:{i}" for i, line in enumerate(readme, 1) if pattern.search(line)]
    assert not hits, hits


def test_ruff_is_clean():
    """`ruff check .` with the configuration in pyproject.toml."""
    ruff = shutil.which("ruff")
    if ruff is None:
        pytest.skip("ruff is not installed (it is in the test extra)")
    r = subprocess.run([ruff, "check", "--no-cache", "."], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-3000:]
