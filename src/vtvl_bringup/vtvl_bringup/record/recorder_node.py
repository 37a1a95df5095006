"""Recorder node: every listed topic -> a rosbag2/MCAP bag, raw CDR bytes (no deserialisation).

Parameters
----------
bag_path : str            bag directory to create (must not exist); default ``bags/<UTC time>``
topics : string[]         topics to record; empty or unset = every topic that appears in the graph
record_others : bool      also record every other topic that appears in the graph (default true), so a new
                          node's topics are never silently left out; the listed ones are awaited and warned about
types : string[]          optional message types parallel to ``topics`` (else discovered from the graph)
discovery_timeout_s : float   warn about listed topics still missing after this wall time (keeps looking)
qos_depth : int           KEEP_LAST depth of every subscription (default 5000)
chunk_size_bytes : int    MCAP chunk size (each closed chunk is flushed to the OS)
flush_period_s : float    a chunk is closed at least this often (wall s), bounding the loss in a crash
progress_topic : str      after writing each /clock message the recorder republishes it here

Log time: the message's own stamp (header.stamp / Clock.clock, read from bytes 4..12 of the CDR) —
i.e. sim time; for types without a leading stamp, the last /clock time recorded. publish_time = wall
receive time. SIGINT/SIGTERM: drain what DDS already delivered, close the bag (summary, footer,
metadata.yaml), log per-topic counts, exit 0. See docs/recording.md.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from vtvl_bringup.record.bag import BagWriter, cdr_stamp_ns, counts_json, has_leading_stamp, make_qos, normalize_msgtype
from vtvl_bringup.record.rosmsg import msg_class
from vtvl_common.ros.qos import LOCKSTEP_QOS
from vtvl_common.ros.spin import init_with_stop_flag

CLOCK_TOPIC = "/clock"
_IGNORED_IN_ALL_MODE = {"/rosout", "/parameter_events"}


class RecorderNode(Node):
    """Subscribes raw to the topics and writes every message to the bag as it arrives."""

    def __init__(self) -> None:
        super().__init__("vtvl_recorder")
        bag_path = self.declare_parameter("bag_path", "").value or time.strftime("bags/%Y%m%dT%H%M%SZ", time.gmtime())
        topics = self.declare_parameter("topics", Parameter.Type.STRING_ARRAY).value or []
        types = self.declare_parameter("types", Parameter.Type.STRING_ARRAY).value or []
        self._timeout_s = float(self.declare_parameter("discovery_timeout_s", 10.0).value)
        self._depth = int(self.declare_parameter("qos_depth", 5000).value)
        chunk = int(self.declare_parameter("chunk_size_bytes", 256 * 1024).value)
        flush_s = float(self.declare_parameter("flush_period_s", 1.0).value)
        progress_topic = self.declare_parameter("progress_topic", "/recorder/progress").value
        self._others = bool(self.declare_parameter("record_others", True).value)
        if types and len(types) != len(topics):
            raise ValueError(f"'types' must be empty or as long as 'topics' ({len(types)} != {len(topics)})")
        self._all = not topics
        self._wanted: dict[str, str | None] = {
            t: (normalize_msgtype(ty) if types else None) for t, ty in zip(topics, types or [None] * len(topics))
        }
        self._ignored = _IGNORED_IN_ALL_MODE | {progress_topic}
        self._writer = BagWriter(bag_path, chunk_size_bytes=chunk, flush_period_s=flush_s)
        self._subs = {}
        self._last_clock_ns = 0
        self._closed = False
        self._t_start = time.monotonic()
        self._warned = False
        self._progress = self.create_publisher(
            msg_class("rosgraph_msgs/msg/Clock"),
            progress_topic,
            LOCKSTEP_QOS,  # the sim subscribes with it (transient local: no progress lost to discovery)
        )
        wall = Clock(clock_type=ClockType.STEADY_TIME)  # never sim time: /clock may stall
        self.create_timer(0.1, self._discover, clock=wall)
        self.create_timer(max(0.05, flush_s / 2), self._writer.maybe_flush, clock=wall)
        self.get_logger().info(
            f"recording to {self._writer.path} ({'all topics' if self._all else list(self._wanted)})"
        )
        self._discover()

    @property
    def message_count(self) -> int:
        return sum(self._writer.counts.values())

    @property
    def missing(self) -> list[str]:
        return [t for t in self._wanted if t not in self._subs]

    def _discover(self) -> None:
        if self._closed:
            return
        graph = dict(self.get_topic_names_and_types())
        names = list(graph) if (self._all or self._others) else self.missing
        for topic in names:
            if topic in self._subs or topic in self._ignored:
                continue
            # a listed topic is subscribed only once a publisher is seen: its QoS decides ours, and a
            # transient-local reader matched late still receives the writer's history (a volatile one made before
            # the writer appeared would lose whatever was published before the match)
            if not self.get_publishers_info_by_topic(topic):
                continue
            msgtype = self._wanted.get(topic) or (graph[topic][0] if graph.get(topic) else None)
            if msgtype is None:
                continue
            if len(graph.get(topic, [])) > 1:
                self.get_logger().warning(f"{topic} has several types {graph[topic]}; recording {msgtype}")
            self._subscribe(topic, msgtype)
        if not self._warned and self.missing and time.monotonic() - self._t_start > self._timeout_s:
            self._warned = True
            self.get_logger().warning(f"topics not seen after {self._timeout_s:.1f} s (still waiting): {self.missing}")

    def _subscribe(self, topic: str, msgtype: str) -> None:
        pubs = self.get_publishers_info_by_topic(topic)
        reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
        latched = bool(pubs) and all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs)
        qos = QoSProfile(
            depth=self._depth,
            history=HistoryPolicy.KEEP_LAST,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )
        offered = [
            make_qos(
                reliable=p.qos_profile.reliability == ReliabilityPolicy.RELIABLE,
                transient_local=p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL,
                depth=p.qos_profile.depth,
            )
            for p in pubs
        ]
        try:
            cls = msg_class(msgtype)
            self._writer.add_topic(topic, msgtype, offered)
        except (ImportError, AttributeError, KeyError, ValueError) as err:
            self.get_logger().error(f"cannot record {topic} [{msgtype}]: {err}")
            self._wanted.pop(topic, None)
            self._ignored.add(topic)
            return
        self._subs[topic] = self.create_subscription(cls, topic, self._callback(topic, msgtype), qos, raw=True)
        self.get_logger().info(f"recording {topic} [{msgtype}] ({'reliable' if reliable else 'best effort'})")

    def _callback(self, topic: str, msgtype: str):
        writer, stamped, is_clock = self._writer, has_leading_stamp(msgtype), topic == CLOCK_TOPIC

        def on_message(data: bytes) -> None:
            if self._closed:
                return
            t_ns = cdr_stamp_ns(data) if stamped else self._last_clock_ns
            writer.write(topic, t_ns, data, time.time_ns())
            if is_clock:
                self._last_clock_ns = t_ns
                self._progress.publish(data)  # flow control: "everything up to /clock(t) is written"

        return on_message

    def drain(self, executor, quiet_s: float = 0.3, max_s: float = 5.0) -> None:
        """Take what DDS has already delivered: spin until nothing arrives for ``quiet_s`` (at most max_s)."""
        t_end = time.monotonic() + max_s
        last, t_quiet = self.message_count, time.monotonic()
        while time.monotonic() < t_end and time.monotonic() - t_quiet < quiet_s:
            executor.spin_once(timeout_sec=0.02)
            if self.message_count != last:
                last, t_quiet = self.message_count, time.monotonic()

    def close(self) -> dict[str, int]:
        if self._closed:
            return self._writer.counts
        self._closed = True
        counts = self._writer.close()
        self.get_logger().info(
            f"bag closed: {self._writer.path}; {sum(counts.values())} messages {counts_json(counts)}"
        )
        return counts


def main(args: list[str] | None = None) -> int:
    should_stop = init_with_stop_flag(args)
    node = RecorderNode()
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while not should_stop() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        if rclpy.ok():
            node.drain(executor)
    except ExternalShutdownException:
        pass
    finally:
        node.close()
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
