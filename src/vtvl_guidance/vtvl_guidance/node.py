"""``vtvl_guidance`` node: the mission core (:class:`vtvl_guidance.mission.Guidance`) in the lockstep graph.

Message-driven: a tick ``t_k`` runs once ``/nav/odom`` stamped ``t_k`` and every ``/imu`` sample of ``(t_{k-1}, t_k]``
(the grid the plant samples on, :func:`vtvl_common.timing.sample_times`) have arrived, so what guidance sees does not
depend on delivery order or speed. With ``use_nav_status`` (a filter navigates) it joins ``/nav/status`` too: a
degraded estimate is not valid for guidance (as in the in-process runner), and it waits for as many IMU samples as
the navigation computed the tick from (``tick_imu_samples``), not for samples a dead or dropping IMU never sends.
Samples lost on the way (a stall longer than the topic's history: the sim went on without the node and its queue
overflowed) are not waited for either: a tick runs on the samples it has once a newer sample has arrived (one
publisher, reliable, in order: the missing ones will not come) or after ``sample_timeout_s`` (wall clock), and its
status says how many it lacked (``imu_samples_missing``).
It runs one guidance step on the estimate and the tick's accelerometer samples, and publishes ``/guidance/setpoint``
(the attitude to fly and the landing ignition time), ``/guidance/motor`` (fire, with the instant inside the coming
tick) and ``/guidance/status`` (the phase and what guidance computed), all stamped on the tick. It alone fires the
landing motor. Injected faults: ``guidance:nan|kill|stall`` (:mod:`vtvl_common.ros.node_faults`).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from vtvl_common.ros import conversions as cv
from vtvl_common.ros.node_faults import NodeFaultHook
from vtvl_common.ros.params import declare_schema, read_schema
from vtvl_common.ros.qos import LOCKSTEP_QOS
from vtvl_common.ros.spin import spin_node
from vtvl_common.timing import sample_times
from vtvl_common.vehicle.config import VehicleConfig

from .config import GuidanceConfig
from .mission import Guidance, NavEstimate, detection_log
from .model import GuidanceModel

NAME = "vtvl_guidance"


class GuidanceNode(Node):
    def __init__(self) -> None:
        super().__init__(NAME)
        declare_schema(self, GuidanceConfig)
        declare_schema(self, VehicleConfig, prefix="vehicle.")
        self.cfg: GuidanceConfig = read_schema(self, GuidanceConfig)
        self.use_status = bool(self.declare_parameter("use_nav_status", False).value)
        self.sample_timeout_s = float(self.declare_parameter("sample_timeout_s", 1.0).value)
        self.faults = NodeFaultHook(self, "guidance")
        vehicle: VehicleConfig = read_schema(self, VehicleConfig, prefix="vehicle.")
        model = GuidanceModel.from_config(vehicle, Path(self.cfg.config_dir or "."))
        self.core = Guidance(model, self.cfg)
        self.core.warm_up()  # before the publishers exist: the sim's start waits for them, not the first tick
        q = LOCKSTEP_QOS
        self.sp_pub = self.create_publisher(MultiDOFJointTrajectory, "/guidance/setpoint", q)
        self.motor_pub = self.create_publisher(JointState, "/guidance/motor", q)
        self.status_pub = self.create_publisher(DiagnosticArray, "/guidance/status", q)
        self.events_pub = self.create_publisher(DiagnosticArray, "/gnc/events", q)
        self.detect = detection_log()
        self.imu_rate_hz = float(vehicle.imu.rate_hz)
        self.tick_ns = round(vehicle.integration.tick_s * 1e9)
        self.imu: dict[int, np.ndarray] = {}
        self.nav: dict[int, object] = {}
        self.status: dict[int, tuple[bool, int | None]] = {}  # stamp -> (degraded, IMU samples the nav used)
        self.next_ns = 0  # the tick to run next
        self._waiting: tuple[int, float] | None = None  # (tick held for IMU samples, since: monotonic s)
        self.create_subscription(cv.Odometry, "/nav/odom", self.on_nav, q)
        self.create_subscription(Imu, "/imu", self.on_imu, q)
        if self.use_status:
            self.create_subscription(DiagnosticArray, "/nav/status", self.on_status, q)
        self.create_timer(0.05, self._run, clock=RosClock(clock_type=ClockType.STEADY_TIME))

    def on_nav(self, msg) -> None:
        t_ns = cv.stamp_ns(msg.header.stamp)
        if t_ns >= self.next_ns:
            self.nav[t_ns] = msg
        self._run()

    def on_status(self, msg: DiagnosticArray) -> None:
        t_ns = cv.stamp_ns(msg.header.stamp)
        if t_ns >= self.next_ns:
            fields = cv.event_fields(msg)
            mode = fields[0][2] if fields else ""
            n = fields[0][3].get("tick_imu_samples") if fields else None
            self.status[t_ns] = (mode == "degraded", int(n) if n is not None and n.isdigit() else None)
        self._run()

    def on_imu(self, msg: Imu) -> None:
        t_ns, _gyro, accel = cv.imu_arrays(msg)
        if t_ns > self.next_ns - self.tick_ns:
            self.imu[t_ns] = accel
        self._run()

    def _expected(self, t_ns: int) -> list[int]:
        t0 = (t_ns - self.tick_ns) * 1e-9
        return [cv.ns_from_s(t) for t in sample_times(t0, t_ns * 1e-9, self.imu_rate_hz)] if t_ns > 0 else []

    def _run(self) -> None:
        while self.next_ns in self.nav and (not self.use_status or self.next_ns in self.status):
            t_ns = self.next_ns
            want = self._expected(t_ns)
            degraded, n_used = self.status.pop(t_ns, (False, None))
            have = [t for t in want if t in self.imu]
            need = len(want) if n_used is None else min(n_used, len(want))
            if len(have) < need and not self._give_up(t_ns):
                self.status[t_ns] = (degraded, n_used)
                return
            self._waiting = None
            nav = self.nav.pop(t_ns)
            self.on_tick(t_ns, nav, [(t * 1e-9, self.imu.pop(t)) for t in have], degraded, need - len(have))
            for t in [t for t in self.imu if t <= t_ns]:
                del self.imu[t]
            self.next_ns = t_ns + self.tick_ns

    def _give_up(self, t_ns: int) -> bool:
        """Whether tick ``t_ns`` goes on without its missing IMU samples (module docstring)."""
        if any(t > t_ns for t in self.imu):
            return True
        now = time.monotonic()
        if self._waiting is None or self._waiting[0] != t_ns:
            self._waiting = (t_ns, now)
        if now - self._waiting[1] < self.sample_timeout_s:
            return False
        self.get_logger().warning(
            f"tick {t_ns * 1e-9:.3f} s: IMU samples missing after {self.sample_timeout_s} s; going on without them"
        )
        return True

    def on_tick(self, t_ns: int, nav_msg, samples: list, degraded: bool = False, missing: int = 0) -> None:
        _, p, v, q, w = cv.odom_arrays(nav_msg)
        out = self.core.step(NavEstimate(t_ns * 1e-9, p, v, q, w, degraded), samples)
        if missing > 0:
            out.info["imu_samples_missing"] = float(missing)
        for d in self.detect.step(t_ns * 1e-9, out.phase, out.info):
            self.events_pub.publish(cv.detection_msg(d))
        if self.faults.tick(t_ns):  # injected: NaN in every float of the outputs (the fire flag too: no fire)
            nan3 = np.full(3, np.nan)
            self.sp_pub.publish(cv.setpoint_msg(t_ns, "attitude", np.full(4, np.nan), nan3, nan3, nan3, np.nan))
            motor = cv.motor_msg(t_ns, True, np.nan)
            motor.position[0] = np.nan  # the fire flag NaN: the sim does not read it as a fire
            self.motor_pub.publish(motor)
            info = {k: (np.nan if isinstance(x, float) else x) for k, x in out.info.items()}
            self.status_pub.publish(cv.guidance_status_msg(t_ns, self.cfg.scheme, out.phase, info))
            return
        self.sp_pub.publish(
            cv.setpoint_msg(t_ns, "attitude", out.q_nd, out.omega_d_b, np.zeros(3), np.zeros(3), out.landing_ignition_s)
        )
        self.motor_pub.publish(cv.motor_msg(t_ns, self.core.fired, out.fire_offset_s))
        self.status_pub.publish(cv.guidance_status_msg(t_ns, self.cfg.scheme, out.phase, out.info))


def main(args=None) -> None:
    spin_node(GuidanceNode, NAME, args)
