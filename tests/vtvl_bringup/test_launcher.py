"""Process launcher: isolated domains, and every started process (and its children) is stopped."""

from __future__ import annotations

import os
import sys
import time

from vtvl_bringup.launch.launcher import DomainLease, Graph, ros_env


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is dead for our purposes
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_domain_leases_are_exclusive():
    with DomainLease(preferred=5) as a, DomainLease(preferred=5) as b:
        assert a.domain_id != b.domain_id
        assert 101 <= a.domain_id <= 200
    env = ros_env(a.domain_id, base={"ROS_LOCALHOST_ONLY": "1"})
    assert env["ROS_DOMAIN_ID"] == str(a.domain_id) and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert "ROS_LOCALHOST_ONLY" not in env


def test_stop_all_kills_ignoring_processes_and_their_children(tmp_path):
    g = Graph(tmp_path, 150)
    # a process that ignores SIGINT and SIGTERM and has a child: only SIGKILL of the group ends both
    code = (
        "import signal, subprocess, sys, time\n"
        "signal.signal(signal.SIGINT, signal.SIG_IGN); signal.signal(signal.SIGTERM, signal.SIG_IGN)\n"
        "c = subprocess.Popen([sys.executable, '-c',"
        " 'import signal,time; signal.signal(signal.SIGTERM, signal.SIG_IGN); time.sleep(60)'])\n"
        "print('child', c.pid, flush=True); time.sleep(60)\n"
    )
    p = g.start("stubborn", [sys.executable, "-c", code])
    deadline = time.monotonic() + 10
    while not any(line.startswith("child") for line in p.lines) and time.monotonic() < deadline:
        time.sleep(0.05)
    child = int(next(line for line in p.lines if line.startswith("child")).split()[1])
    polite = g.start("polite", [sys.executable, "-c", "import time; time.sleep(60)"])
    codes = g.stop_all(grace_s=0.5)
    assert codes["polite"] is not None and codes["stubborn"] is not None
    time.sleep(0.2)
    assert not _alive(p.pid) and not _alive(polite.pid) and not _alive(child)
    assert (tmp_path / "logs" / "stubborn.log").read_text().startswith("child")


def test_dead_reports_an_essential_process_that_exited(tmp_path):
    g = Graph(tmp_path, 151)
    p = g.start("crasher", [sys.executable, "-c", "raise SystemExit(3)"])
    sim = g.start("sim", [sys.executable, "-c", "import time; time.sleep(30)"], expected_exit=True)
    assert g.wait(sim, 10.0) is None  # returns early because the crasher died
    assert [d.name for d in g.dead()] == ["crasher"] and p.popen.returncode == 3
    g.stop_all(grace_s=0.5)


def test_an_allowed_exit_is_not_a_death_and_any_other_exit_of_that_node_is(tmp_path):
    """A node injected to be killed may die by SIGKILL (the run goes on, the kill is reported); the same node
    exiting otherwise (a crash before its kill) is a death as any node's."""
    import signal

    g = Graph(tmp_path, 152)
    kill9 = "import os, signal; os.kill(os.getpid(), signal.SIGKILL)"
    killed = g.start("killed", [sys.executable, "-c", kill9], allowed_exits=(-signal.SIGKILL,))
    sim = g.start("sim", [sys.executable, "-c", "import time; time.sleep(1.5)"], expected_exit=True)
    assert g.wait(sim, 10.0) == 0  # the kill did not end the wait
    assert killed.popen.returncode == -signal.SIGKILL and g.dead() == []
    assert g.exited_allowed() == {"killed": -signal.SIGKILL}
    g.stop_all(grace_s=0.5)
    g2 = Graph(tmp_path / "b", 153)
    g2.start("crashed", [sys.executable, "-c", "raise SystemExit(1)"], allowed_exits=(-signal.SIGKILL,))
    sim = g2.start("sim", [sys.executable, "-c", "import time; time.sleep(30)"], expected_exit=True)
    assert g2.wait(sim, 10.0) is None and [d.name for d in g2.dead()] == ["crashed"]
    assert g2.exited_allowed() == {}
    g2.stop_all(grace_s=0.5)


def test_nodes_die_with_a_launcher_that_is_killed(tmp_path):
    # a launcher process starts a node, then is SIGKILLed: the node must not survive it
    code = (
        "import sys, time\n"
        "from pathlib import Path\n"
        "from vtvl_bringup.launch.launcher import Graph\n"
        f"g = Graph(Path({str(tmp_path)!r}), 152)\n"
        "p = g.start('orphan', [sys.executable, '-c', 'import time; time.sleep(60)'])\n"
        "print(p.pid, flush=True)\n"
        "time.sleep(60)\n"
    )
    import signal
    import subprocess

    launcher = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        child = int(launcher.stdout.readline())
        assert _alive(child)
        launcher.send_signal(signal.SIGKILL)
        launcher.wait(timeout=10)
        deadline = time.monotonic() + 10
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(child)
    finally:
        if launcher.poll() is None:
            launcher.kill()
