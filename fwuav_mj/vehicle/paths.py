"""Where the shipped vehicle models are.

``models/`` sits at the top of the repository and is installed into the
wheel as ``fwuav_mj/models`` (pyproject.toml, package-dir). An installed
package finds it beside its modules, a source checkout (editable install)
at the repository's top level.
"""
from __future__ import annotations

from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent.parent
DEFAULT_MODEL = "cleo11"


def models_dir() -> Path:
    """The folder of the shipped vehicle models (one subfolder per vehicle)."""
    for candidate in (_PACKAGE_DIR / "models", _PACKAGE_DIR.parent / "models"):
        if (candidate / DEFAULT_MODEL).is_dir():
            return candidate
    raise FileNotFoundError(f"the shipped models folder is missing (looked in {_PACKAGE_DIR}/models and "
                            f"{_PACKAGE_DIR.parent}/models); reinstall fwuav-mj")


def model_dir(name: str = DEFAULT_MODEL) -> Path:
    """The folder of one shipped vehicle: its MJCF, scene and vehicle file."""
    return models_dir() / name


def default_vehicle_path() -> Path:
    """The Cleo 1.1 vehicle file shipped in ``models/cleo11``."""
    return model_dir() / f"{DEFAULT_MODEL}.toml"
