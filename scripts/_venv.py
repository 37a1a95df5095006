"""Make a user-facing script run inside the project's .venv, bootstrapping it first when needed."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VENV = ROOT / ".venv"


def ensure() -> None:
    """Bootstrap ``.venv`` (fast when already set up) and re-exec the calling script in it."""
    if os.environ.get("VTVL_IN_VENV") == "1":
        return
    subprocess.run(["bash", str(ROOT / "scripts" / "bootstrap")], check=True)
    py = VENV / "bin" / "python"
    env = dict(os.environ, VTVL_IN_VENV="1")
    os.execve(str(py), [str(py), sys.argv[0], *sys.argv[1:]], env)
