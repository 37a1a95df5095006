"""Playback scheduling for the bag player (ROS-free; the clock and the sleep are injected).

Order: messages are replayed by recorded time (MCAP ``log_time``, which the recorder sets to the sim
time stamp), ties broken by putting ``/clock`` first (the sim publishes ``/clock(t_k)`` before the data
of tick k) and then by file order (stable sort).

Timing: with ``rate`` R the message recorded at bag time t is published at wall time
``w0 + (t - t0) / R`` where t0 is the first message's time and w0 the wall time at start; a late
publisher never sleeps (no bursts are compressed or skipped). ``rate=None`` means as fast as possible.

/clock: if the bag holds ``/clock`` it is replayed like any topic. If it does not (or it was filtered
out) and ``clock`` is on, a ``rosgraph_msgs/Clock`` carrying t is synthesised before the first message
of every new recorded time t, so nodes with ``use_sim_time`` see their clock reach each stamp first.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

from vtvl_bringup.record.bag import RawMessage, typestore

CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"

__all__ = ["CLOCK_TOPIC", "PlaybackStats", "clock_message", "playback_order", "run_playback", "schedule"]


def clock_message(t_ns: int) -> RawMessage:
    """A serialised ``rosgraph_msgs/Clock`` carrying ``t_ns`` (ns)."""
    ts = typestore()
    Clock, Time = ts.types[CLOCK_TYPE], ts.types["builtin_interfaces/msg/Time"]
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    data = ts.serialize_cdr(Clock(clock=Time(sec=sec, nanosec=nsec)), CLOCK_TYPE)
    return RawMessage(CLOCK_TOPIC, CLOCK_TYPE, int(t_ns), int(t_ns), bytes(data))


def playback_order(messages: Iterable[RawMessage]) -> list[RawMessage]:
    """Messages sorted by (recorded time, /clock first, file order)."""
    return sorted(messages, key=lambda m: (m.log_time_ns, m.topic != CLOCK_TOPIC))


def schedule(
    messages: Iterable[RawMessage],
    *,
    rate: float | None,
    synthesize_clock: bool,
) -> Iterator[tuple[float, RawMessage]]:
    """``(wall_offset_s, message)`` in publish order; wall_offset is seconds after the start
    (0 for all when ``rate`` is None)."""
    if rate is not None and not rate > 0:
        raise ValueError(f"rate must be > 0 or None (as fast as possible), got {rate!r}")
    ordered = playback_order(messages)
    if not ordered:
        return
    has_clock = any(m.topic == CLOCK_TOPIC for m in ordered)
    t0 = ordered[0].log_time_ns
    last_clock = None
    for m in ordered:
        offset = 0.0 if rate is None else (m.log_time_ns - t0) * 1e-9 / rate
        if synthesize_clock and not has_clock and (last_clock is None or m.log_time_ns > last_clock):
            last_clock = m.log_time_ns
            yield offset, clock_message(m.log_time_ns)
        yield offset, m


@dataclass
class PlaybackStats:
    """What a playback did: messages published per topic, and whether it was stopped early."""

    published: dict[str, int]
    stopped: bool
    late_s_max: float  # largest lateness of a publish behind its due wall time, s


def run_playback(
    messages: Iterable[RawMessage],
    publish: Callable[[RawMessage], None],
    *,
    rate: float | None = 1.0,
    synthesize_clock: bool = True,
    monotonic: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
    should_stop: Callable[[], bool] = lambda: False,
    max_sleep_s: float = 0.1,
) -> PlaybackStats:
    """Publish every message at its due time.

    Parameters
    ----------
    messages : iterable of RawMessage
        The bag's messages (any order; they are sorted, see :func:`playback_order`).
    publish : callable
        Called with each message (raw bytes in ``message.data``) at its due time.
    rate : float or None
        Playback speed relative to recorded (sim) time; None = as fast as possible.
    monotonic, sleep : callable
        Wall clock (s) and sleep (s); injectable so the schedule is testable without sleeping.
    should_stop : callable
        Polled at least every ``max_sleep_s`` of waiting and before every publish; True ends playback.
    """
    published: dict[str, int] = {}
    w0 = monotonic()
    late_max = 0.0
    for offset, m in schedule(messages, rate=rate, synthesize_clock=synthesize_clock):
        while True:
            if should_stop():
                return PlaybackStats(published, True, late_max)
            wait = w0 + offset - monotonic()
            if wait <= 0:
                late_max = max(late_max, -wait)
                break
            sleep(min(wait, max_sleep_s))
        publish(m)
        published[m.topic] = published.get(m.topic, 0) + 1
    return PlaybackStats(published, False, late_max)
