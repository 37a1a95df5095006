"""Lockstep bookkeeping (DESIGN.md §6), ROS-free.

:class:`Barrier` collects the stamped inputs the sim needs before it may advance from tick k. An input
that misses its wall-clock timeout is marked *lost*: the sim applies a safe value for it, records a fault
and, while it stays lost, does not wait for it again (a dead controller must not cost a timeout on every
tick). It counts as recovered as soon as a message for the awaited stamp arrives. A lost input that sends again
(:meth:`Barrier.sending_again`: a node back from a stall, working off its backlog) is one the sim may wait for
while it gains on the tick; :meth:`Barrier.settle` marks it dead again when it stops gaining.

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
        self._lost_at: dict[str, int] = {}  # the newest stamp a lost input had sent when it was (re)marked lost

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
        for t in new:
            self._lost_at[t] = self.latest_stamp(t)
        return new

    def latest_stamp(self, topic: str) -> int:
        """The newest stamp received on ``topic`` (-1: none yet)."""
        held = self._latest.get(topic)
        return -1 if held is None else held[0]

    def sending_again(self, topic: str) -> bool:
        """A lost input that has sent a newer stamp since it was marked lost (or last :meth:`settle`)."""
        return topic in self.lost and self.latest_stamp(topic) > self._lost_at.get(topic, -1)

    def settle(self, topic: str) -> None:
        """It stopped gaining: not :meth:`sending_again` until it sends a newer stamp still."""
        self._lost_at[topic] = self.latest_stamp(topic)


class ExactSync:
    """Calls ``callback(stamp_ns, {topic: msg})`` once all topics hold a message with the same stamp.

    Older incomplete stamps are dropped when a newer stamp completes (bounded memory). A topic given up on
    (:meth:`give_up`: its publisher is gone) is not awaited — the stamps complete without it — until it sends again.
    """

    def __init__(self, topics: Sequence[str], callback: Callable[[int, dict[str, Any]], None], max_pending: int = 64):
        self.topics = tuple(topics)
        self.callback = callback
        self.max_pending = max_pending
        self._pending: dict[int, dict[str, Any]] = {}
        self.lost: set[str] = set()

    def _complete(self, slot: dict[str, Any]) -> bool:
        return all(t in slot for t in self.topics if t not in self.lost)

    def add(self, topic: str, t_ns: int, msg: Any) -> None:
        """Add one message; fires the callback when its stamp is complete."""
        self.lost.discard(topic)  # it is back
        slot = self._pending.setdefault(t_ns, {})
        slot[topic] = msg
        self._fire_complete()
        if len(self._pending) > self.max_pending:
            del self._pending[min(self._pending)]

    def _fire_complete(self) -> None:
        for t_ns in sorted(self._pending):
            if t_ns in self._pending and self._complete(self._pending[t_ns]):
                slot = self._pending.pop(t_ns)
                for old in [s for s in self._pending if s < t_ns]:
                    del self._pending[old]
                self.callback(t_ns, slot)

    def waiting_only_for(self, topic: str) -> int | None:
        """The oldest stamp that holds every awaited topic but ``topic`` (None: there is none)."""
        for t_ns in sorted(self._pending):
            slot = self._pending[t_ns]
            if topic not in slot and all(t in slot for t in self.topics if t != topic and t not in self.lost):
                return t_ns
        return None

    def give_up(self, topic: str) -> None:
        """Stop awaiting ``topic`` until a message of it arrives: the stamps complete without it fire now."""
        self.lost.add(topic)
        self._fire_complete()
