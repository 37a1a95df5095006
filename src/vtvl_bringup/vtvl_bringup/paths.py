"""Where the shipped configuration lives and where runs are written."""

from __future__ import annotations

import os
import time
from pathlib import Path


def config_dir() -> Path:
    """The package's config folder: ``src/vtvl_bringup/config`` (editable install) or its colcon share."""
    here = Path(__file__).resolve().parent.parent / "config"
    if here.is_dir():
        return here
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("vtvl_bringup")) / "config"
    except Exception as exc:  # pragma: no cover - only without either layout
        raise FileNotFoundError("vtvl_bringup config folder not found (reinstall with scripts/bootstrap)") from exc


def default_vehicle_config() -> Path:
    """The reference vehicle parameter file."""
    return config_dir() / "vehicle.yaml"


def runs_root() -> Path:
    """Folder of run outputs: ``$VTVL_RUNS_DIR`` or ``./runs``."""
    return Path(os.environ.get("VTVL_RUNS_DIR", "runs"))


def new_run_dir(seed: int) -> Path:
    """A fresh run folder ``runs/<date>-<time>-seed<N>[-i]``."""
    base = runs_root() / time.strftime(f"%Y%m%d-%H%M%S-seed{seed}")
    path, i = base, 1
    while path.exists():
        path = Path(f"{base}-{i}")
        i += 1
    return path
