"""Guards for the whole suite."""

from __future__ import annotations

import os

import pytest

_EXECS = ("execv", "execve", "execvp", "execvpe", "execl", "execle", "execlp", "execlpe")


@pytest.fixture(autouse=True)
def _no_exec_of_the_test_process(monkeypatch):
    """No test may replace the pytest process (``os.exec*``). The suite would then end with the new program's exit
    status, and every test after it would go unrun without a failure. The user-facing scripts re-exec into
    ``.venv`` when imported (``scripts/_venv.py``), so tests run them as processes of their own."""

    def refuse(*_args, **_kwargs):
        raise RuntimeError("a test tried to replace the pytest process (os.exec*): run the script in a subprocess")

    for name in _EXECS:
        if hasattr(os, name):
            monkeypatch.setattr(os, name, refuse)
