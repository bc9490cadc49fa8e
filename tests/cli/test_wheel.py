"""The model ships in the wheel: a non-editable install flies from any directory."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _run(cmd, cwd, timeout=300):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    return subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


def test_wheel_installs_and_flies_from_any_directory(tmp_path):
    """A wheel built from the checkout holds models/cleo11 (MJCF, scene,
    vehicle file, README). Installed into a fresh virtual environment (its
    dependencies seen from this one, --system-site-packages; the wheel
    itself with --no-deps) it is the fwuav_mj that imports, not the
    checkout's, and from an empty temporary directory both
    `fwuav fly --case trim-3hz --duration 1 --no-log` and the library call
    fwuav_mj.fly(case='trim-3hz', duration_s=2) fly to status ok, the latter
    to the same mean airspeed, bit for bit, as the checkout's."""
    wheels = tmp_path / "wheels"
    # Build from a copy: setuptools leaves a build/ folder beside the sources.
    src = tmp_path / "src"
    skip_top = {".git", "build", "logs", "out", ".pytest_cache"}
    shutil.copytree(ROOT, src, ignore=lambda d, names: [n for n in names if (Path(d) == ROOT and n in skip_top)
                                                        or n == "__pycache__" or n.endswith(".egg-info")])
    r = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", wheels, src], cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    (wheel,) = wheels.glob("fwuav_mj-*.whl")
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(system_site_packages=True, with_pip=True).create(env_dir)
    py = env_dir / "bin" / "python"
    r = _run([py, "-m", "pip", "install", "-q", "--no-deps", "--no-index", wheel], cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    r = _run([py, "-c", "import fwuav_mj.vehicle.paths as p, fwuav_mj; print(fwuav_mj.__file__); "
                        "print(p.default_vehicle_path())"], cwd=elsewhere)
    assert r.returncode == 0, r.stderr
    module_file, vehicle_file = r.stdout.split()
    assert Path(module_file).is_relative_to(env_dir), module_file
    assert Path(vehicle_file).is_relative_to(env_dir) and Path(vehicle_file).is_file(), vehicle_file
    r = _run([env_dir / "bin" / "fwuav", "fly", "--case", "trim-3hz", "--duration", "1", "--no-log", "--quiet",
              "--summary-json", "s.json"], cwd=elsewhere)
    assert r.returncode == 0, r.stderr
    assert '"status": "ok"' in (elsewhere / "s.json").read_text()
    r = _run([py, "-c", "import fwuav_mj; r = fwuav_mj.fly(case='trim-3hz', duration_s=2); "
                        "print(r.summary.status, repr(r.summary.to_dict()['mean_airspeed_mps']))"], cwd=elsewhere)
    assert r.returncode == 0, r.stderr
    status, airspeed = r.stdout.split()
    # the installed package flies the very same numbers as the checkout (bit-reproducible)
    import fwuav_mj
    assert status == "ok"
    assert float(airspeed) == fwuav_mj.fly(case="trim-3hz", duration_s=2).summary.mean_airspeed_mps
    assert not any(elsewhere.glob("logs/*")), "no log unless asked"
