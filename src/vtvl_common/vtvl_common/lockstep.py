"""Lockstep bookkeeping (DESIGN.md §6), ROS-free.

:class:`Barrier` collects the stamped inputs the sim needs before it may advance from tick k. An input
that misses its wall-clock timeout is marked *lost*: the sim applies a safe value for it, records a fault
and, while it stays lost, does not wait for it again (a dead controller must not cost a timeout on every
tick). It counts as recovered as soon as a message for the awaited stamp arrives.

:class:`ExactSync` joins several topics on identical stamps (for message-driven GNC nodes).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["Barrier", "ExactSync"]


class Barrier:
    """Inputs awaited for one tick stamp.

    Parameters
    ----------
    inputs : sequence of str
        Topic names the sim waits for on every tick.
    """

    def __init__(self, inputs: Sequence[str]):
        self.inputs = tuple(inputs)
        self._latest: dict[str, tuple[int, Any]] = {}
        self.lost: set[str] = set()

    def offer(self, topic: str, t_ns: int, value: Any) -> None:
        """Store a received input; an older stamp than the one held is ignored."""
        held = self._latest.get(topic)
        if held is None or t_ns >= held[0]:
            self._latest[topic] = (t_ns, value)

    def has(self, topic: str, t_ns: int) -> bool:
        """Whether ``topic`` holds a message stamped exactly ``t_ns``."""
        held = self._latest.get(topic)
        return held is not None and held[0] == t_ns

    def missing(self, t_ns: int) -> list[str]:
        """Inputs (not lost) without a message stamped ``t_ns``."""
        return [t for t in self.inputs if t not in self.lost and not self.has(t, t_ns)]

    def ready(self, t_ns: int) -> bool:
        """All inputs that are not lost hold a message stamped ``t_ns``."""
        return not self.missing(t_ns)

    def take(self, t_ns: int) -> tuple[dict[str, Any], list[str]]:
        """Values stamped ``t_ns`` (``None`` where missing) and the list of inputs that recovered now."""
        values: dict[str, Any] = {}
        recovered = []
        for t in self.inputs:
            if self.has(t, t_ns):
                values[t] = self._latest[t][1]
                if t in self.lost:
                    self.lost.discard(t)
                    recovered.append(t)
            else:
                values[t] = None
        return values, recovered

    def mark_lost(self, topics: Sequence[str]) -> list[str]:
        """Mark inputs lost; returns those newly lost."""
        new = [t for t in topics if t not in self.lost]
        self.lost.update(topics)
        return new


class ExactSync:
    """Calls ``callback(stamp_ns, {topic: msg})`` once all topics hold a message with the same stamp.

    Older incomplete stamps are dropped when a newer stamp completes (bounded memory).
    """

    def __init__(self, topics: Sequence[str], callback: Callable[[int, dict[str, Any]], None], max_pending: int = 64):
        self.topics = tuple(topics)
        self.callback = callback
        self.max_pending = max_pending
        self._pending: dict[int, dict[str, Any]] = {}

    def add(self, topic: str, t_ns: int, msg: Any) -> None:
        """Add one message; fires the callback when its stamp is complete."""
        slot = self._pending.setdefault(t_ns, {})
        slot[topic] = msg
        if len(slot) == len(self.topics):
            del self._pending[t_ns]
            for old in [s for s in self._pending if s < t_ns]:
                del self._pending[old]
            self.callback(t_ns, slot)
        elif len(self._pending) > self.max_pending:
            del self._pending[min(self._pending)]
