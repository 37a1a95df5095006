"""Process-level graph launcher (the project's stand-in for ``ros2 launch``).

Starts each node as its own process with ``--ros-args --params-file``, on an isolated ROS_DOMAIN_ID with
localhost-only discovery; watches them; stops every process it started (SIGINT, then SIGTERM, then
SIGKILL, by pid and process group) — also when one dies, on Ctrl-C or on SIGTERM. ROS-free: it only
manages processes.
"""

from __future__ import annotations

import ctypes
import fcntl
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

__all__ = ["NodeProcess", "Graph", "DomainLease", "ros_env", "executable"]

#: domain ids handed out by :class:`DomainLease` (Fast DDS allows 0-232; 0 is left to the user)
DOMAIN_RANGE = range(101, 201)


class DomainLease:
    """An exclusive ROS_DOMAIN_ID for this process (a file lock, released on close).

    Concurrent runs and tests on one machine each get their own domain, so they never see each other.
    """

    def __init__(self, preferred: int | None = None):
        lock_dir = Path(tempfile.gettempdir()) / "vtvl_domains"
        lock_dir.mkdir(exist_ok=True)
        start = (preferred if preferred is not None else os.getpid()) % len(DOMAIN_RANGE)
        for i in range(len(DOMAIN_RANGE)):
            dom = DOMAIN_RANGE[(start + i) % len(DOMAIN_RANGE)]
            fh = open(lock_dir / f"{dom}.lock", "w")
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.close()
                continue
            self.domain_id = dom
            self._fh: IO[str] | None = fh
            return
        raise RuntimeError("no free ROS_DOMAIN_ID in 101-200 (too many concurrent runs?)")

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> DomainLease:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def ros_env(domain_id: int, base: dict[str, str] | None = None) -> dict[str, str]:
    """Environment of a graph process: isolated domain, localhost-only discovery, Fast DDS."""
    env = dict(os.environ if base is None else base)
    env.update(
        ROS_DOMAIN_ID=str(domain_id),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        RMW_IMPLEMENTATION="rmw_fastrtps_cpp",
        PYTHONUNBUFFERED="1",
    )
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated in Jazzy; the discovery range above replaces it
    return env


def executable(name: str) -> str:
    """Path of a console script installed next to the running interpreter (the project's .venv)."""
    p = Path(sys.executable).parent / name
    if not p.exists():
        raise FileNotFoundError(f"console script {name!r} not found next to {sys.executable}; run scripts/bootstrap")
    return str(p)


@dataclass
class NodeProcess:
    """One started node."""

    name: str
    popen: subprocess.Popen
    log_path: Path
    essential: bool = True  # its death ends the run
    expected_exit: bool = False  # it is expected to exit by itself (the sim)
    stop_order: int = 0
    #: exit codes that are not a death (an injected kill: -SIGKILL); any other exit of an essential node is one
    allowed_exits: tuple[int, ...] = ()
    lines: list[str] = field(default_factory=list)

    @property
    def pid(self) -> int:
        return self.popen.pid


class Graph:
    """The set of processes of one run.

    Parameters
    ----------
    run_dir : Path
        Folder for the logs (``<run_dir>/logs/<node>.log``).
    domain_id : int
        ROS_DOMAIN_ID of every process.
    """

    def __init__(self, run_dir: Path, domain_id: int):
        self.run_dir = Path(run_dir)
        self.log_dir = self.run_dir / "logs"
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.env = ros_env(domain_id)
        self.procs: list[NodeProcess] = []

    def start(
        self,
        name: str,
        argv: list[str],
        *,
        essential: bool = True,
        expected_exit: bool = False,
        stop_order: int = 0,
        on_line: Callable[[str], None] | None = None,
        allowed_exits: tuple[int, ...] = (),
    ) -> NodeProcess:
        """Start ``argv`` in its own session; stdout+stderr go to its log (and to ``on_line``). An exit with one of
        ``allowed_exits`` (e.g. ``-SIGKILL`` for a node injected to be killed) is not a death of the run."""
        log_path = self.log_dir / f"{name}.log"
        popen = subprocess.Popen(
            argv,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=self.env,
            start_new_session=True,
            preexec_fn=_die_with_parent,
            text=True,
            bufsize=1,
        )
        proc = NodeProcess(name, popen, log_path, essential, expected_exit, stop_order, allowed_exits=allowed_exits)
        self.procs.append(proc)
        threading.Thread(target=self._pump, args=(proc, on_line), daemon=True).start()
        return proc

    @staticmethod
    def _pump(proc: NodeProcess, on_line: Callable[[str], None] | None) -> None:
        with open(proc.log_path, "w") as log:
            assert proc.popen.stdout is not None
            for line in proc.popen.stdout:
                log.write(line)
                log.flush()
                proc.lines.append(line)
                if len(proc.lines) > 200:
                    del proc.lines[:100]
                if on_line is not None:
                    on_line(line)

    def dead(self) -> list[NodeProcess]:
        """Essential processes that exited although they were not expected to (an allowed exit code aside)."""
        out = []
        for p in self.procs:
            rc = p.popen.poll()
            if p.essential and not p.expected_exit and rc is not None and rc not in p.allowed_exits:
                out.append(p)
        return out

    def exited_allowed(self) -> dict[str, int]:
        """Processes that have exited with one of their allowed codes (an injected kill that happened)."""
        return {p.name: rc for p in self.procs if (rc := p.popen.poll()) is not None and rc in p.allowed_exits}

    def wait(
        self, proc: NodeProcess, timeout_s: float, stop: threading.Event | None = None, poll_s: float = 0.05
    ) -> int | None:
        """Wait for ``proc`` to exit; returns its code, or None on timeout, another death or ``stop``."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            rc = proc.popen.poll()
            if rc is not None:
                return rc
            if self.dead() or (stop is not None and stop.is_set()):
                return None
            time.sleep(poll_s)
        return None

    def stop_all(self, grace_s: float = 5.0) -> dict[str, int | None]:
        """Stop every process still running: SIGINT, then SIGTERM, then SIGKILL (process groups)."""
        order = sorted(self.procs, key=lambda p: p.stop_order)
        for sig, wait_s in ((signal.SIGINT, grace_s), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
            running = [p for p in order if p.popen.poll() is None]
            if not running:
                break
            for p in running:
                _signal_group(p.pid, sig)
                if sig == signal.SIGINT:  # let earlier ones (e.g. the sim) go first, then the recorder
                    _wait_quiet(p.popen, wait_s / max(1, len(running)))
            deadline = time.monotonic() + wait_s
            for p in running:
                _wait_quiet(p.popen, max(0.0, deadline - time.monotonic()))
        return {p.name: p.popen.poll() for p in self.procs}


def _die_with_parent() -> None:  # runs in the child between fork and exec
    """Ask the kernel to SIGKILL this child when the launcher dies, even by SIGKILL (Linux
    PR_SET_PDEATHSIG): no node outlives its run and its domain lease."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
    except OSError:  # not Linux / no libc: the launcher's own cleanup still applies
        pass


def _signal_group(pid: int, sig: int) -> None:
    try:
        os.killpg(pid, sig)
    except (ProcessLookupError, PermissionError):
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            pass


def _wait_quiet(popen: subprocess.Popen, timeout_s: float) -> None:
    try:
        popen.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        pass
