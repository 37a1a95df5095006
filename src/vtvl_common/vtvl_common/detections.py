"""Detections as events: the edges of a node's health, with the time each was seen (ROS-free).

Each GNC node says every tick how it is (the navigation's mode and counters, the guidance's phase and fault flags,
the control loop's status); a fault shows there as a state or a counter that moves. :class:`DetectionLog` turns
that per-tick stream into the few events a person (or a ground station) wants: *what* was detected, by *whom*,
*when* — published by the nodes on ``/gnc/events`` and listed in the run summary's ``detections``
(docs/faults.md). One log per node; the nodes and the in-process runner use the same log, so a graph run and an
in-process run of a seed give the same detections.

* A **state** in ``bad_states`` (``degraded``, ``ABORT``, ``nav_invalid`` …) is an episode: an event when it
  starts (named after the state, at the first tick in it), and a ``recovered`` event (stamped at the first good tick)
  once the node has been out of it for ``quiet_s`` — a state that flickers (a dropping IMU: a degraded tick now and
  then) is one episode while its gaps are shorter than ``quiet_s``, not an event per tick.
* A watched **counter** (``baro_gated``, ``imu_frozen`` …) or **flag** (a key present in a tick's values:
  ``landing_motor_failed``) that moves after ``quiet_s`` without moving is an event named after it, with its count;
  it has no end (a counter has no state to recover from).

Events are returned in the order they happen. A recovery is known ``quiet_s`` after it (it is stamped at its tick):
one in the flight's last ``quiet_s`` is not reported — the node was still in the state, as far as the log knows.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

__all__ = ["Detection", "DetectionLog", "RECOVERED", "QUIET_S"]

#: the name of the event that ends a state's episode
RECOVERED = "recovered"
#: default gap (s) below which a state's or counter's episodes merge
QUIET_S = 1.0


@dataclass(frozen=True)
class Detection:
    """One detection event: ``name`` (a state, a counter or ``recovered``) seen by ``source`` at ``t_s``."""

    t_s: float
    source: str
    name: str
    level: int  # 0 recovered, 1 warn, 2 error (DiagnosticStatus levels)
    values: dict[str, object] = field(default_factory=dict)

    def as_dict(self) -> dict[str, object]:
        return {"t_s": self.t_s, "source": self.source, "name": self.name, "level": self.level, **self.values}


class DetectionLog:
    """The detection events of one node (module docstring).

    ``bad_states``: state -> event level; ``counters``: the monotone counters watched; ``flags``: keys that mark a
    tick (counted here); ``quiet_s``: the gap that separates episodes.
    """

    def __init__(
        self,
        source: str,
        bad_states: Mapping[str, int],
        counters: Iterable[str] = (),
        flags: Iterable[str] = (),
        quiet_s: float = QUIET_S,
    ) -> None:
        if not quiet_s >= 0.0:
            raise ValueError(f"quiet_s must be >= 0, got {quiet_s!r}")
        self.source = source
        self.bad_states = dict(bad_states)
        self.counters = tuple(counters)
        self.flags = tuple(flags)
        self.quiet_s = float(quiet_s)
        self._state: str | None = None  # the bad state of the episode going on (None: none)
        self._last = "ok"  # the previous tick's state
        self._since = math.nan  # its start
        self._good_since: float | None = None  # the first good tick after it (a recovery pending)
        self._count: dict[str, float] = {}
        self._moved: dict[str, float] = {}  # counter -> the last tick it moved

    def step(self, t_s: float, state: str, values: Mapping[str, object] | None = None) -> list[Detection]:
        """The events tick ``t_s`` gives: its ``state`` and ``values`` (the counters' totals, the flags' keys)."""
        values = values or {}
        out: list[Detection] = []
        if self._good_since is not None and (state in self.bad_states or t_s - self._good_since >= self.quiet_s):
            if state not in self.bad_states:  # out of it for quiet_s: the episode is over
                out.append(self._recovered())
            else:  # back within quiet_s: the same episode goes on (a new state is a new event below)
                self._good_since = None
        if state in self.bad_states:
            if state != self._state:  # a new episode, or one bad state to another (an event of its own)
                out.append(Detection(t_s, self.source, state, self.bad_states[state], {"from": self._last}))
                self._state, self._since = state, t_s
        elif self._state is not None and self._good_since is None:
            self._good_since = t_s
        for key in self.counters:
            v = values.get(key)
            if isinstance(v, int | float) and math.isfinite(v):
                self._move(out, t_s, key, float(v))
        for key in self.flags:
            if key in values:
                self._move(out, t_s, key, self._count.get(key, 0.0) + 1.0)
        self._last = state
        return out

    def _move(self, out: list[Detection], t_s: float, key: str, total: float) -> None:
        if total > self._count.get(key, 0.0):
            last = self._moved.get(key)
            if last is None or t_s - last > self.quiet_s:
                out.append(Detection(t_s, self.source, key, 1, {"count": int(total)}))
            self._moved[key] = t_s
        self._count[key] = total

    def _recovered(self) -> Detection:
        assert self._good_since is not None and self._state is not None
        d = Detection(
            self._good_since,
            self.source,
            RECOVERED,
            0,
            {"from": self._state, "lasted_s": self._good_since - self._since},
        )
        self._state, self._good_since = None, None
        return d
