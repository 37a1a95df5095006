"""One GNC node as a real process beside a test node, on a leased ROS domain (localhost only), stopped by its pid
and torn down on the way out — for the graph tests that drive a single node's topics by hand."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import rclpy
from rclpy.executors import SingleThreadedExecutor

from vtvl_bringup.launch.launcher import DomainLease, ros_env


def spin_until(ex, cond, timeout_s: float, what: str) -> None:
    """Spin ``ex`` until ``cond()``; a ``TimeoutError`` naming ``what`` after ``timeout_s``."""
    t_end = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > t_end:
            raise TimeoutError(f"timed out after {timeout_s} s waiting for {what}")
        ex.spin_once(timeout_sec=0.02)


@contextmanager
def node_process(tmp_path, exe_name: str, params: list[str]):
    """``exe_name`` started with the ROS parameters ``params`` (``name:=value``): ``(node, executor, process,
    log path)``; the process is terminated (killed after 10 s) and the domain given back on the way out."""
    lease = DomainLease()
    env = ros_env(lease.domain_id)
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=lease.domain_id)
    node = rclpy.create_node(f"{exe_name}_test", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    log_path = Path(tmp_path) / f"{exe_name}.log"
    log = open(log_path, "w")
    exe = str(Path(sys.executable).parent / exe_name)
    args = ["--ros-args"]
    for prm in params:
        args += ["-p", prm]
    proc = subprocess.Popen([exe, *args], stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
    try:
        yield node, ex, proc, log_path
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
        log.close()
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
        lease.close()
        for k, val in old.items():
            if val is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = val
