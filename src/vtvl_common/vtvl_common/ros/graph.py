"""Waiting for a node's publishers and subscriptions to be matched before tick 0 (DESIGN.md §6)."""

from __future__ import annotations

from collections.abc import Callable, Iterable

from rclpy.publisher import Publisher
from rclpy.subscription import Subscription


def parse_counts(spec: str) -> dict[str, int]:
    """``"topic=count,topic"`` -> ``{topic: count}`` (count 1 when omitted)."""
    want: dict[str, int] = {}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        topic, _, n = item.partition("=")
        want[topic.strip()] = int(n or 1)
    return want


def wait_connected(
    spin_until: Callable[[Callable[[], bool], float], bool],
    publishers: Iterable[Publisher],
    subscriptions: Iterable[Subscription],
    want_subscribers: dict[str, int],
    want_publishers: Iterable[str],
    timeout_s: float,
) -> str | None:
    """Spin until each publisher has its wanted subscriber count and each wanted subscription a publisher.

    Returns None when connected, else a description of what is missing (for the error message).
    """
    pubs = {p.topic_name: p for p in publishers}
    subs = {s.topic_name: s for s in subscriptions}
    unknown = [t for t in want_subscribers if t not in pubs] + [t for t in want_publishers if t not in subs]
    if unknown:
        return f"not a topic of this node: {unknown}"
    want_pub = list(want_publishers)

    def connected() -> bool:
        return all(pubs[t].get_subscription_count() >= n for t, n in want_subscribers.items()) and all(
            subs[t].get_publisher_count() >= 1 for t in want_pub
        )

    if spin_until(connected, timeout_s):
        return None
    state = [f"{t}: {pubs[t].get_subscription_count()}/{n} subscribers" for t, n in want_subscribers.items()]
    state += [f"{t}: {subs[t].get_publisher_count()} publishers" for t in want_pub]
    return f"graph did not connect within {timeout_s} s: " + "; ".join(state)
