"""A GNC node's injected faults in the graph (``nav``, ``guidance``, ``control``: docs/faults.md "Node faults").

:class:`NodeFaultHook` reads the node's ``faults`` parameter (``run_sil.py`` fills it from ``--fault`` and the run
config: :func:`vtvl_common.faults.node_faults_param`), listens to /vehicle/events when a START is an event, and is
called by the node with the stamp of every tick it answers, before it publishes: a ``kill`` that has started kills
the process (SIGKILL: no cleanup, no last message — as a crash), a ``stall`` sleeps in the callback (the node
answers nothing meanwhile), and the return value says whether the outputs are to be NaN. The decisions are
:class:`vtvl_common.faults.NodeFaults`' (shared with the in-process runner).
"""

from __future__ import annotations

import os
import signal
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node

from vtvl_common.faults import FaultSpecError, NodeFaults
from vtvl_common.params import ConfigError
from vtvl_common.ros import conversions as cv
from vtvl_common.ros.qos import LOCKSTEP_QOS

__all__ = ["NodeFaultHook"]


class NodeFaultHook:
    """The injected faults of ``node`` (one of :data:`vtvl_common.faults.NODES`); a malformed parameter is a
    :class:`ConfigError` (the node exits 2 naming it)."""

    def __init__(self, node: Node, target: str):
        self.node = node
        text = str(node.declare_parameter("faults", "").value)
        try:
            self.faults = NodeFaults(text, target)
        except FaultSpecError as exc:
            raise ConfigError("ROS parameters", "faults", str(exc)) from None
        if self.faults.needs_events:
            node.create_subscription(DiagnosticArray, "/vehicle/events", self._on_events, LOCKSTEP_QOS)

    def __bool__(self) -> bool:
        return bool(self.faults)

    def _on_events(self, msg: DiagnosticArray) -> None:
        for t_ns, name, _message, _values in cv.event_fields(msg):
            self.faults.on_event(name, t_ns * 1e-9)

    def tick(self, t_ns: int) -> bool:
        """Act on the faults due at the tick ``t_ns`` (kill, stall); True when this tick's outputs are to be NaN."""
        if not self.faults:
            return False
        t_s = t_ns * 1e-9
        for spec in self.faults.due(t_s):
            log = self.node.get_logger()
            if spec.kind == "kill":
                log.error(f"injected fault {spec.text}: killed (SIGKILL) at the tick {t_s:.3f} s")
                os.kill(os.getpid(), signal.SIGKILL)
            else:
                log.warning(f"injected fault {spec.text}: stalled for {spec.size:g} s (wall clock) at {t_s:.3f} s")
                time.sleep(float(spec.size))
        return self.faults.nan(t_s)
