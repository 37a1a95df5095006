"""The RIEKF node as a real process: when the IMU stops it keeps publishing every tick, degraded, with a
growing covariance — it does not stop or hang."""

from __future__ import annotations

import numpy as np
import pytest
from _nodes import node_process, spin_until
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, Imu

from vtvl_common.atmosphere import isa_pressure
from vtvl_common.ros import conversions as cv
from vtvl_common.ros.qos import LOCKSTEP_QOS

pytestmark = pytest.mark.graph
TICK_NS = 20_000_000
G = 9.80665


def test_nav_node_goes_degraded_without_imu_and_keeps_publishing(tmp_path):
    params = ["lockstep.sample_timeout_s:=0.3", "pad.align_time_s:=0.2"]
    with node_process(tmp_path, "vtvl_nav_riekf", params) as (node, ex, proc, _log):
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
        spin_until(ex, lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()), 30, "the nav node")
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
                spin_until(ex, lambda t=t_ns: t in odom, 10, f"/nav/odom at tick {k}")
        spin_until(ex, lambda: n_total * TICK_NS in odom and n_total * TICK_NS in status, 60, "the degraded ticks")
        assert sorted(odom) == [k * TICK_NS for k in range(n_total + 1)]  # every tick, none twice
        assert status[n_live * TICK_NS] == "pad" and status[n_total * TICK_NS] == "degraded"
        var = [odom[k * TICK_NS].pose.covariance[0] + odom[k * TICK_NS].pose.covariance[7] for k in range(n_total + 1)]
        assert all(b > a for a, b in zip(var[n_live + 1 :], var[n_live + 2 :]))  # growing covariance
        assert proc.poll() is None  # still running
    assert proc.returncode is not None
