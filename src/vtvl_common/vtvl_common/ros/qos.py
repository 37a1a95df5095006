"""QoS profiles shared by every node of the graph (DESIGN.md §6)."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Lockstep and recorded topics: reliable, deep, and transient-local so that a reader that matches a
#: moment after the writer still receives the first messages (nothing is lost to discovery).
LOCKSTEP_DEPTH = 1000
LOCKSTEP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=LOCKSTEP_DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
