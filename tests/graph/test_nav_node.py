"""The RIEKF node as a real process: when the IMU stops it keeps publishing every tick, degraded, with a
growing covariance — it does not stop or hang."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, Imu

from vtvl_bringup.launch.launcher import DomainLease, ros_env
from vtvl_common.atmosphere import isa_pressure
from vtvl_common.ros import conversions as cv
from vtvl_common.ros.qos import LOCKSTEP_QOS

pytestmark = pytest.mark.graph
TICK_NS = 20_000_000
G = 9.80665


def _spin_until(ex, cond, timeout_s, what):
    t_end = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > t_end:
            raise TimeoutError(f"timed out after {timeout_s} s waiting for {what}")
        ex.spin_once(timeout_sec=0.02)


def test_nav_node_goes_degraded_without_imu_and_keeps_publishing(tmp_path):
    lease = DomainLease()
    env = ros_env(lease.domain_id)
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=lease.domain_id)
    node = rclpy.create_node("nav_node_test", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    log = open(tmp_path / "nav.log", "w")
    exe = str(Path(sys.executable).parent / "vtvl_nav_riekf")
    args = ["--ros-args", "-p", "lockstep.sample_timeout_s:=0.3", "-p", "pad.align_time_s:=0.2"]
    proc = subprocess.Popen([exe, *args], stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
    try:
        pubs = {
            "clock": node.create_publisher(Clock, "/clock", LOCKSTEP_QOS),
            "imu": node.create_publisher(Imu, "/imu", LOCKSTEP_QOS),
            "baro": node.create_publisher(FluidPressure, "/baro", LOCKSTEP_QOS),
        }
        odom: dict[int, Odometry] = {}
        status: dict[int, str] = {}
        node.create_subscription(
            Odometry, "/nav/odom", lambda m: odom.__setitem__(cv.stamp_ns(m.header.stamp), m), LOCKSTEP_QOS
        )
        node.create_subscription(
            DiagnosticArray,
            "/nav/status",
            lambda m: status.__setitem__(cv.stamp_ns(m.header.stamp), m.status[0].message),
            LOCKSTEP_QOS,
        )
        _spin_until(ex, lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()), 30, "the nav node")
        p0 = isa_pressure(0.2, 101325.0, 288.15)
        rng = np.random.default_rng(0)
        n_live, n_total = 40, 60  # sensors for 0.8 s, then the IMU and baro go silent (the clock goes on)
        for k in range(n_total + 1):
            t_ns = k * TICK_NS
            if 0 < k <= n_live:
                for j in range(1, 5):
                    ts = t_ns - TICK_NS + j * 5_000_000
                    gyro = rng.normal(0.0, 0.003, 3)
                    accel = np.array([0.0, 0.0, G]) + rng.normal(0.0, 0.05, 3)
                    pubs["imu"].publish(cv.imu_msg(ts, gyro, accel, 9e-6, 2.5e-3))
                pubs["baro"].publish(cv.baro_msg(t_ns, p0 + rng.normal(0.0, 2.0), 4.0))
            pubs["clock"].publish(cv.clock_msg(t_ns))
            if k <= n_live:  # a healthy tick is answered without waiting on the wall clock
                _spin_until(ex, lambda t=t_ns: t in odom, 10, f"/nav/odom at tick {k}")
        _spin_until(ex, lambda: n_total * TICK_NS in odom and n_total * TICK_NS in status, 60, "the degraded ticks")
        assert sorted(odom) == [k * TICK_NS for k in range(n_total + 1)]  # every tick, none twice
        assert status[n_live * TICK_NS] == "pad" and status[n_total * TICK_NS] == "degraded"
        var = [odom[k * TICK_NS].pose.covariance[0] + odom[k * TICK_NS].pose.covariance[7] for k in range(n_total + 1)]
        assert all(b > a for a, b in zip(var[n_live + 1 :], var[n_live + 2 :]))  # growing covariance
        assert proc.poll() is None  # still running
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
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    assert proc.returncode is not None
