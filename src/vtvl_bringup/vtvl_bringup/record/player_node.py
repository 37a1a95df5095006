"""Player node: republish a bag's raw CDR messages, with /clock, at a chosen rate.

Parameters
----------
bag_path : str          bag directory (or .mcap file); crash-truncated bags play up to their last chunk
rate : float            playback speed relative to recorded sim time; <= 0 = as fast as possible
topics : string[]       topics to play; empty or unset = all
clock : bool            publish /clock (the bag's, or synthesised from the message times); default true
start_delay_s : float   wall seconds between creating the publishers and the first message (discovery)
wait_subscribers : int  before playing, wait (up to wait_timeout_s) until every played topic has at least
                        this many matched subscribers (0 = don't wait; then start_delay_s alone applies)
wait_timeout_s : float  bound of that wait (default 30 s); on timeout it plays anyway and warns
qos_depth : int         KEEP_LAST depth of the reliable publishers (default 5000)

The scheduling (order, timing, /clock synthesis) is the ROS-free :mod:`vtvl_bringup.record.playback`.
Exits when the bag is done, or on SIGINT/SIGTERM.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from vtvl_bringup.record.bag import iter_raw, read_info
from vtvl_bringup.record.playback import CLOCK_TOPIC, CLOCK_TYPE, PlaybackStats, run_playback
from vtvl_bringup.record.rosmsg import msg_class
from vtvl_common.ros.spin import init_with_stop_flag


class PlayerNode(Node):
    """Holds one raw publisher per played topic."""

    def __init__(self) -> None:
        super().__init__("vtvl_player")
        self.bag_path = self.declare_parameter("bag_path", "").value
        if not self.bag_path:
            raise ValueError("parameter bag_path is required")
        rate = float(self.declare_parameter("rate", 1.0).value)
        self.rate = rate if rate > 0 else None
        selected = self.declare_parameter("topics", Parameter.Type.STRING_ARRAY).value or []
        self.clock = bool(self.declare_parameter("clock", True).value)
        self.start_delay_s = float(self.declare_parameter("start_delay_s", 1.0).value)
        depth = int(self.declare_parameter("qos_depth", 5000).value)
        self.wait_subscribers = int(self.declare_parameter("wait_subscribers", 0).value)
        self.wait_timeout_s = float(self.declare_parameter("wait_timeout_s", 30.0).value)
        info = read_info(self.bag_path)
        missing = [t for t in selected if t not in info.topics]
        if missing:
            self.get_logger().warning(f"not in the bag: {missing}")
        play = set(selected or info.topics) - {CLOCK_TOPIC}
        if self.clock:
            play.add(CLOCK_TOPIC)
        self.topics = sorted(play & set(info.topics) | ({CLOCK_TOPIC} if self.clock else set()))
        qos = QoSProfile(
            depth=depth,
            history=HistoryPolicy.KEEP_LAST,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,  # matches the graph's readers (LOCKSTEP_QOS) and volatile ones
        )
        types = dict(info.topics, **{CLOCK_TOPIC: CLOCK_TYPE})
        self._pubs = {t: self.create_publisher(msg_class(types[t]), t, qos) for t in self.topics}
        rate_txt = "as fast as possible" if self.rate is None else f"{self.rate:g}x"
        self.get_logger().info(f"playing {self.bag_path} at {rate_txt}: {self.topics}")

    def _unmatched(self) -> list[str]:
        return [t for t, p in self._pubs.items() if p.get_subscription_count() < self.wait_subscribers]

    def wait_acked(self, timeout_s: float = 5.0) -> None:
        """Wait until every reliable subscriber has acknowledged every sample (bounded)."""
        deadline = time.monotonic() + timeout_s
        for p in self._pubs.values():
            p.wait_for_all_acked(Duration(seconds=max(0.0, deadline - time.monotonic())))

    def publish(self, m) -> None:
        self._pubs[m.topic].publish(m.data)

    def play(self, should_stop) -> PlaybackStats:
        t_end = time.monotonic() + self.start_delay_s
        while time.monotonic() < t_end and not should_stop():
            time.sleep(0.02)
        if self.wait_subscribers > 0:
            t_end = time.monotonic() + self.wait_timeout_s
            short = self._unmatched()
            while short and time.monotonic() < t_end and not should_stop():
                time.sleep(0.02)
                short = self._unmatched()
            if short:
                self.get_logger().warning(f"playing without {self.wait_subscribers} subscriber(s) on {short}")
        played = set(self.topics)
        msgs = (m for m in iter_raw(self.bag_path) if m.topic in played)
        return run_playback(msgs, self.publish, rate=self.rate, synthesize_clock=self.clock, should_stop=should_stop)


def main(args: list[str] | None = None) -> int:
    should_stop = init_with_stop_flag(args)
    node = PlayerNode()
    try:
        stats = node.play(should_stop)
        total = sum(stats.published.values())
        node.get_logger().info(
            f"{'stopped' if stats.stopped else 'done'}: {total} messages {dict(sorted(stats.published.items()))}"
        )
        node.wait_acked()  # reliable subscribers have every sample before the participant goes
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
