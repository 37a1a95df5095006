"""Synthetic flight bags built from an analytic trajectory (real CDR via the rosbags typestore)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vtvl_bringup.record import bag as B

TICK_S = 0.02
T_END_S = 4.0
EVENTS = [(0.1, "liftoff", "left the pad"), (1.5, "burnout", "ascent motor out"), (3.9, "touchdown", "legs down")]


def ns(t_s: float) -> int:
    return round(t_s * 1e9)


def traj(t):
    """Analytic truth: z = 10 sin(pi t / 4), v = dz/dt; rotation about x_b by phi = 0.1 sin t."""
    z = 10.0 * np.sin(np.pi * t / T_END_S)
    vz = 10.0 * np.pi / T_END_S * np.cos(np.pi * t / T_END_S)
    phi = 0.1 * np.sin(t)
    return z, vz, phi


class Msgs:
    """Serialisers for the test messages."""

    def __init__(self):
        self.ts = B.typestore()
        self.T = self.ts.types

    def ser(self, msg, typ):
        return bytes(self.ts.serialize_cdr(msg, typ))

    def time(self, t_ns):
        s, n = divmod(t_ns, 1_000_000_000)
        return self.T["builtin_interfaces/msg/Time"](sec=s, nanosec=n)

    def header(self, t_ns, frame="world"):
        return self.T["std_msgs/msg/Header"](stamp=self.time(t_ns), frame_id=frame)

    def clock(self, t_ns):
        return self.ser(self.T["rosgraph_msgs/msg/Clock"](clock=self.time(t_ns)), "rosgraph_msgs/msg/Clock")

    def odom(self, t_ns, p, v, q_wxyz, w_b=(0.0, 0.0, 0.0), child="", frame="world"):
        T = self.T
        V3, P = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Point"]
        msg = T["nav_msgs/msg/Odometry"](
            header=self.header(t_ns, frame),
            child_frame_id=child,
            pose=T["geometry_msgs/msg/PoseWithCovariance"](
                pose=T["geometry_msgs/msg/Pose"](
                    position=P(x=p[0], y=p[1], z=p[2]),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=q_wxyz[1], y=q_wxyz[2], z=q_wxyz[3], w=q_wxyz[0]),
                ),
                covariance=np.zeros(36),
            ),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](
                    linear=V3(x=v[0], y=v[1], z=v[2]), angular=V3(x=w_b[0], y=w_b[1], z=w_b[2])
                ),
                covariance=np.zeros(36),
            ),
        )
        return self.ser(msg, "nav_msgs/msg/Odometry")

    def imu(self, t_ns, gyro, accel):
        T = self.T
        V3 = T["geometry_msgs/msg/Vector3"]
        cov = np.zeros(9)
        ocov = cov.copy()
        ocov[0] = -1.0
        msg = T["sensor_msgs/msg/Imu"](
            header=self.header(t_ns, "base_link"),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            orientation_covariance=ocov,
            angular_velocity=V3(x=gyro[0], y=gyro[1], z=gyro[2]),
            angular_velocity_covariance=cov,
            linear_acceleration=V3(x=accel[0], y=accel[1], z=accel[2]),
            linear_acceleration_covariance=cov,
        )
        return self.ser(msg, "sensor_msgs/msg/Imu")

    def baro(self, t_ns, p_pa):
        msg = self.T["sensor_msgs/msg/FluidPressure"](header=self.header(t_ns), fluid_pressure=p_pa, variance=0.0)
        return self.ser(msg, "sensor_msgs/msg/FluidPressure")

    def range(self, t_ns, range_m):
        msg = self.T["sensor_msgs/msg/Range"](
            header=self.header(t_ns, "rangefinder_link"), radiation_type=1, field_of_view=0.035,
            min_range=0.05, max_range=12.0, range=range_m, variance=4e-4,
        )  # fmt: skip
        return self.ser(msg, "sensor_msgs/msg/Range")

    def joints(self, t_ns, names, pos, vel, eff):
        msg = self.T["sensor_msgs/msg/JointState"](
            header=self.header(t_ns), name=list(names), position=np.array(pos, float),
            velocity=np.array(vel, float), effort=np.array(eff, float),
        )  # fmt: skip
        return self.ser(msg, "sensor_msgs/msg/JointState")

    def events(self, t_ns, name, text, values, level=0):
        T = self.T
        st = T["diagnostic_msgs/msg/DiagnosticStatus"](
            level=level, name=name, message=text, hardware_id="vtvl",
            values=[T["diagnostic_msgs/msg/KeyValue"](key=k, value=v) for k, v in values.items()],
        )  # fmt: skip
        msg = T["diagnostic_msgs/msg/DiagnosticArray"](header=self.header(t_ns), status=[st])
        return self.ser(msg, "diagnostic_msgs/msg/DiagnosticArray")


TOPICS = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/imu": "sensor_msgs/msg/Imu",
    "/baro": "sensor_msgs/msg/FluidPressure",
    "/range": "sensor_msgs/msg/Range",
    "/truth/odom": "nav_msgs/msg/Odometry",
    "/truth/actuators": "sensor_msgs/msg/JointState",
    "/vehicle/events": "diagnostic_msgs/msg/DiagnosticArray",
}
JOINTS = ["gimbal_x", "gimbal_y", "wheel", "ascent_motor", "landing_motor"]


def actuator_values(t):
    return (
        [0.05 * np.sin(3 * t), -0.03 * np.sin(2 * t), 0.0, 0.0, 0.0],
        [0.0, 0.0, 40.0 * t, 0.0, 0.0],
        [0.0, 0.0, 0.01 * np.cos(t), 12.0 if t < 1.5 else 0.0, 8.0 if 3.0 < t < 3.8 else 0.0],
    )


def range_reading(t):
    """The synthetic rangefinder: the height while it is under 8 m, else no return (REP 117: +inf)."""
    z = traj(t)[0]
    return z if z < 8.0 else math.inf


def write_flight_bag(path, chunk_size_bytes=64 * 1024, close=True):
    """A 4 s synthetic flight; returns (writer, {topic: count}) — counts computed while writing."""
    m = Msgs()
    w = B.BagWriter(path, chunk_size_bytes=chunk_size_bytes, flush_period_s=1e9)
    for topic, typ in TOPICS.items():
        w.add_topic(topic, typ, [B.make_qos(depth=100)])
    counts = dict.fromkeys(TOPICS, 0)

    def put(topic, t_ns, data):
        w.write(topic, t_ns, data)
        counts[topic] += 1

    n_ticks = round(T_END_S / TICK_S)
    pending = list(EVENTS)
    for k in range(n_ticks + 1):
        t_ns = k * ns(TICK_S)
        t = t_ns * 1e-9
        put("/clock", t_ns, m.clock(t_ns))
        for j in range(4 if k else 0):  # 200 Hz samples in (t_{k-1}, t_k]
            ts_ns = t_ns - (3 - j) * ns(0.005)
            put("/imu", ts_ns, m.imu(ts_ns, (0.1 * np.cos(ts_ns * 1e-9), 0.0, 0.0), (0.0, 0.0, 9.80665)))
        if k:
            put("/baro", t_ns, m.baro(t_ns, 101325.0 - 12.0 * traj(t)[0]))
            put("/range", t_ns, m.range(t_ns, range_reading(t)))
        z, vz, phi = traj(t)
        q = (np.cos(phi / 2), np.sin(phi / 2), 0.0, 0.0)
        put("/truth/odom", t_ns, m.odom(t_ns, (0.0, 0.0, z), (0.0, 0.0, vz), q))
        pos, vel, eff = actuator_values(t)
        put("/truth/actuators", t_ns, m.joints(t_ns, JOINTS, pos, vel, eff))
        while pending and pending[0][0] <= t + 1e-12:
            te, name, text = pending.pop(0)
            put("/vehicle/events", ns(te), m.events(ns(te), name, text, {"t_s": f"{te:.3f}"}))
    if close:
        w.close()
    return w, counts


@pytest.fixture
def msgs():
    return Msgs()


@pytest.fixture
def flight_bag(tmp_path):
    path = tmp_path / "flight"
    _w, counts = write_flight_bag(path)
    return path, counts
