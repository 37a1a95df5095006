"""Recorder and player as real processes over DDS (unique ROS_DOMAIN_ID, localhost only)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.graph

rclpy = pytest.importorskip("rclpy")
from _nodes import spin_until  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import Imu  # noqa: E402

from vtvl_bringup.record import bag as B  # noqa: E402
from vtvl_common.ros.qos import LOCKSTEP_QOS  # noqa: E402

BIN = Path(sys.executable).parent
QOS = QoSProfile(depth=5000, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)
N_TICKS = 60


def _domain(offset: int) -> int:
    return 1 + (os.getpid() * 3 + offset) % 100


@pytest.fixture
def ros(monkeypatch, request):
    domain = _domain(request.param if hasattr(request, "param") else 0)
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.delenv("ROS_LOCALHOST_ONLY", raising=False)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node(f"test_rec_{os.getpid()}", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    procs = []
    try:
        yield node, ex, procs
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait(timeout=10)
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def _stamp(t_ns):
    from builtin_interfaces.msg import Time

    return Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)


def _start_recorder(procs, bag, tmp_path, extra=()):
    log = open(tmp_path / "recorder.log", "w")
    cmd = [str(BIN / "vtvl_recorder"), "--ros-args", "-p", f"bag_path:={bag}",
           "-p", "topics:=[/clock,/imu,/truth/odom]", "-p", "flush_period_s:=0.2", *extra]  # fmt: skip
    procs.append(subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=os.environ.copy()))
    return procs[-1]


def _publish_run(node, ex, n_ticks):
    pubs = {
        "/clock": node.create_publisher(Clock, "/clock", QOS),
        "/imu": node.create_publisher(Imu, "/imu", QOS),
        "/truth/odom": node.create_publisher(Odometry, "/truth/odom", QOS),
    }
    progress = []
    node.create_subscription(Clock, "/recorder/progress", lambda m: progress.append(m.clock), QOS)
    spin_until(ex, lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()), 60, "recorder subscriptions")
    sent = []
    for k in range(n_ticks):
        t_ns = k * 20_000_000
        pubs["/clock"].publish(Clock(clock=_stamp(t_ns)))
        imu = Imu()
        imu.header.stamp = _stamp(t_ns)
        imu.linear_acceleration.z = 9.80665 + k
        pubs["/imu"].publish(imu)
        od = Odometry()
        od.header.stamp = _stamp(t_ns)
        od.pose.pose.position.z = 0.5 * k
        pubs["/truth/odom"].publish(od)
        sent.append(t_ns)
        ex.spin_once(timeout_sec=0)
    last = _stamp(sent[-1])
    spin_until(ex, lambda: bool(progress) and progress[-1] == last, 60, "recorder progress to reach the last tick")
    return sent, progress


@pytest.mark.parametrize("ros", [0], indirect=True)
def test_recorder_sigterm_closes_bag(ros, tmp_path):
    node, ex, procs = ros
    bag = tmp_path / "run"
    rec = _start_recorder(procs, bag, tmp_path)
    sent, progress = _publish_run(node, ex, N_TICKS)
    # progress carries the /clock times, in order
    assert [p.sec * 10**9 + p.nanosec for p in progress] == sent
    rec.send_signal(signal.SIGTERM)
    assert rec.wait(timeout=30) == 0, (tmp_path / "recorder.log").read_text()
    assert B.is_complete(bag)
    assert B.message_counts(bag) == {"/clock": N_TICKS, "/imu": N_TICKS, "/truth/odom": N_TICKS}
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as r:
        z = {}
        for conn, t, raw in r.messages():
            if conn.topic == "/truth/odom":
                msg = r.deserialize(raw, conn.msgtype)
                z[t] = msg.pose.pose.position.z
    assert z == {t: 0.5 * k for k, t in enumerate(sent)}  # log time = header stamp (sim time)


@pytest.mark.parametrize("ros", [1], indirect=True)
def test_recorder_sigkill_leaves_readable_bag(ros, tmp_path):
    node, ex, procs = ros
    bag = tmp_path / "killed"
    rec = _start_recorder(procs, bag, tmp_path)
    _sent, _ = _publish_run(node, ex, N_TICKS)
    # the recorder closes a chunk at least every flush_period_s: wait until all of it is on disk
    t_end = time.monotonic() + 30

    def flushed() -> int:
        try:
            return B.read_info(bag).counts.get("/truth/odom", 0)
        except ValueError:  # the file is there but its header is not on disk yet (the first flush is to come)
            return 0

    while flushed() < N_TICKS:
        assert time.monotonic() < t_end, "recorder did not flush within 30 s"
        time.sleep(0.1)
    rec.kill()
    rec.wait(timeout=10)
    assert not B.is_complete(bag)
    assert B.read_info(bag).counts == {"/clock": N_TICKS, "/imu": N_TICKS, "/truth/odom": N_TICKS}
    B.repair(bag)
    assert B.message_counts(bag) == {"/clock": N_TICKS, "/imu": N_TICKS, "/truth/odom": N_TICKS}


@pytest.mark.parametrize("ros", [2], indirect=True)
def test_player_republishes_raw_bytes_in_order(ros, tmp_path):
    node, ex, procs = ros
    ts = B.typestore()
    T = ts.types
    bag = tmp_path / "src"
    expected = []
    with B.BagWriter(bag) as w:
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
        w.add_topic("/imu", "sensor_msgs/msg/Imu")
        for k in range(40):
            t_ns = k * 20_000_000
            tm = T["builtin_interfaces/msg/Time"](sec=0, nanosec=t_ns)
            c = bytes(ts.serialize_cdr(T["rosgraph_msgs/msg/Clock"](clock=tm), "rosgraph_msgs/msg/Clock"))
            w.write("/clock", t_ns, c)
            imu = Imu()
            imu.header.stamp = _stamp(t_ns)
            imu.angular_velocity.x = float(k)
            from rclpy.serialization import serialize_message

            d = serialize_message(imu)
            w.write("/imu", t_ns, d)
            expected += [("/clock", c), ("/imu", d)]
    got = []
    # transient local, like the graph's readers: the player's history reaches us however slow discovery is
    node.create_subscription(Clock, "/clock", lambda m: got.append(("/clock", m)), LOCKSTEP_QOS, raw=True)
    node.create_subscription(Imu, "/imu", lambda m: got.append(("/imu", m)), LOCKSTEP_QOS, raw=True)
    log = open(tmp_path / "player.log", "w")
    cmd = [sys.executable, str(Path(__file__).parents[2] / "scripts" / "replay.py"), str(bag), "--rate", "5",
           "--delay", "0", "--wait-subscribers", "1"]  # fmt: skip
    procs.append(subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=os.environ.copy()))
    spin_until(ex, lambda: len(got) >= len(expected), 60, "replayed messages")
    assert procs[-1].wait(timeout=30) == 0, (tmp_path / "player.log").read_text()
    # per topic, identical bytes in recorded order (DDS orders per writer, not across topics)
    for topic in ("/clock", "/imu"):
        assert [d for tp, d in got if tp == topic] == [d for tp, d in expected if tp == topic]


@pytest.mark.parametrize("ros", [7], indirect=True)
def test_a_listed_topic_published_before_the_recorder_matches_is_recorded_whole(ros, tmp_path):
    """A node that creates its transient-local publisher late (after a warm-up) and publishes at once, before the
    recorder has matched it: the recorder waited for the publisher to subscribe with its QoS, so the writer's
    history reaches the bag (a volatile reader created before the writer appeared lost those messages)."""
    node, ex, procs = ros
    bag = tmp_path / "late"
    # with the types given (as the launcher does) the recorder could subscribe before any writer exists
    types = "types:=[rosgraph_msgs/msg/Clock,sensor_msgs/msg/Imu,nav_msgs/msg/Odometry]"
    rec = _start_recorder(procs, bag, tmp_path, ("-p", types))
    clock = node.create_publisher(Clock, "/clock", QOS)
    spin_until(ex, lambda: clock.get_subscription_count() >= 1, 60, "the recorder on /clock")
    t_end = time.monotonic() + 1.0  # the recorder has long subscribed to what it can: /truth/odom has no writer
    while time.monotonic() < t_end:
        ex.spin_once(timeout_sec=0.05)
    odom = node.create_publisher(Odometry, "/truth/odom", LOCKSTEP_QOS)
    n = 40
    for k in range(n):  # at once: before discovery can have matched the recorder
        od = Odometry()
        od.header.stamp = _stamp(k * 20_000_000)
        odom.publish(od)
    clock.publish(Clock(clock=_stamp(0)))
    spin_until(ex, lambda: odom.get_subscription_count() >= 1, 60, "the recorder on /truth/odom")
    # the recorder's reader took the writer's durability: a late match still gets the writer's history (in a fresh
    # checkout, numba compiling in every process, a volatile reader matched 1.6 s late lost 81 of 151 commands)
    readers = node.get_subscriptions_info_by_topic("/truth/odom")
    assert [r.qos_profile.durability for r in readers] == [DurabilityPolicy.TRANSIENT_LOCAL]
    t_end = time.monotonic() + 2.0
    while time.monotonic() < t_end:
        ex.spin_once(timeout_sec=0.05)
    rec.send_signal(signal.SIGTERM)
    assert rec.wait(timeout=30) == 0, (tmp_path / "recorder.log").read_text()
    assert B.message_counts(bag).get("/truth/odom", 0) == n
