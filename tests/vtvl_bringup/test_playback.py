"""Playback scheduling: order and timing at rate R, computed with a fake clock (no sleeping)."""

from __future__ import annotations

import random

import pytest

from vtvl_bringup.record import bag as B
from vtvl_bringup.record.playback import CLOCK_TOPIC, run_playback


class FakeClock:
    """monotonic() and sleep() of a fake wall clock; publishing can be made to take time."""

    def __init__(self, t0=100.0):
        self.now = t0
        self.sleeps = []

    def monotonic(self):
        return self.now

    def sleep(self, dt):
        assert dt > 0
        self.sleeps.append(dt)
        self.now += dt


def raw(topic, t_ns, tag=b""):
    return B.RawMessage(topic, "std_msgs/msg/Empty", t_ns, t_ns, tag or f"{topic}@{t_ns}".encode())


def make_stream():
    """Three ticks of 20 ms: /clock(t_k) then sensors stamped in (t_{k-1}, t_k], recorded shuffled."""
    msgs = []
    for k in range(3):
        t = k * 20_000_000
        msgs.append(raw(CLOCK_TOPIC, t))
        for j in range(4 if k else 0):
            msgs.append(raw("/imu", t - (3 - j) * 5_000_000))
        msgs.append(raw("/truth/odom", t))
    return msgs


@pytest.mark.parametrize("rate", [1.0, 10.0, 0.5])
def test_order_and_due_times(rate):
    msgs = make_stream()
    shuffled = msgs[:]
    random.Random(1).shuffle(shuffled)
    clk = FakeClock()
    out = []
    stats = run_playback(
        shuffled,
        lambda m: out.append((clk.now, m)),
        rate=rate,
        synthesize_clock=True,
        monotonic=clk.monotonic,
        sleep=clk.sleep,
    )
    # order: by recorded time; at equal times /clock comes first
    keys = [(m.log_time_ns, m.topic != CLOCK_TOPIC) for _w, m in out]
    assert keys == sorted(keys)
    assert sorted(m.data for _w, m in out) == sorted(m.data for m in msgs)  # nothing lost, nothing added
    # timing: published exactly at w0 + (t - t0) / rate (the fake sleep lands on the due time)
    t0 = min(m.log_time_ns for m in msgs)
    for wall, m in out:
        assert wall == pytest.approx(100.0 + (m.log_time_ns - t0) * 1e-9 / rate, abs=1e-12)
    assert stats.published == {"/clock": 3, "/imu": 8, "/truth/odom": 3}
    assert not stats.stopped


def test_ties_keep_file_order():
    msgs = [raw("/a", 5, b"1"), raw("/b", 5, b"2"), raw(CLOCK_TOPIC, 5, b"c"), raw("/a", 5, b"3")]
    out = []
    clk = FakeClock()
    run_playback(msgs, out.append, rate=1.0, monotonic=clk.monotonic, sleep=clk.sleep)
    assert [m.data for m in out] == [b"c", b"1", b"2", b"3"]


def test_fast_never_sleeps():
    clk = FakeClock()
    out = []
    run_playback(make_stream(), out.append, rate=None, monotonic=clk.monotonic, sleep=clk.sleep)
    assert clk.sleeps == [] and len(out) == 14


def test_sleeps_are_sliced_for_responsiveness():
    clk = FakeClock()
    msgs = [raw("/a", 0), raw("/a", 2_000_000_000)]
    run_playback(msgs, lambda m: None, rate=1.0, monotonic=clk.monotonic, sleep=clk.sleep, max_sleep_s=0.1)
    assert max(clk.sleeps) <= 0.1 + 1e-12
    assert sum(clk.sleeps) == pytest.approx(2.0)


def test_slow_publisher_is_late_not_early():
    clk = FakeClock()
    walls = []

    def slow_publish(m):
        walls.append((clk.now, m.log_time_ns))
        clk.now += 0.05  # each publish takes 50 ms of wall time, messages are 20 ms apart

    msgs = [raw("/a", k * 20_000_000) for k in range(10)]
    stats = run_playback(msgs, slow_publish, rate=1.0, synthesize_clock=False, monotonic=clk.monotonic, sleep=clk.sleep)
    for w, t in walls:
        assert w >= 100.0 + t * 1e-9 - 1e-12  # never before its due time
    assert clk.sleeps == []  # always behind, so never sleeps
    assert stats.late_s_max == pytest.approx(9 * 0.05 - 9 * 0.02)


def test_clock_synthesised_when_bag_has_none():
    ts = B.typestore()
    msgs = [raw("/imu", 5_000_000), raw("/imu", 10_000_000), raw("/odom", 10_000_000), raw("/imu", 15_000_000)]
    out = []
    clk = FakeClock()
    run_playback(msgs, out.append, rate=1.0, synthesize_clock=True, monotonic=clk.monotonic, sleep=clk.sleep)
    topics = [m.topic for m in out]
    assert topics == [CLOCK_TOPIC, "/imu", CLOCK_TOPIC, "/imu", "/odom", CLOCK_TOPIC, "/imu"]
    for m in out:
        if m.topic == CLOCK_TOPIC:
            c = ts.deserialize_cdr(m.data, "rosgraph_msgs/msg/Clock").clock
            assert c.sec * 10**9 + c.nanosec == m.log_time_ns
    out2 = []
    run_playback(msgs, out2.append, rate=None, synthesize_clock=False)
    assert CLOCK_TOPIC not in [m.topic for m in out2]


def test_stop_request_ends_playback():
    clk = FakeClock()
    out = []
    stats = run_playback(
        [raw("/a", k * 10**9) for k in range(10)],
        out.append,
        rate=1.0,
        synthesize_clock=False,
        monotonic=clk.monotonic,
        sleep=clk.sleep,
        should_stop=lambda: clk.now >= 103.5,
    )
    assert stats.stopped and len(out) == 4  # t = 0, 1, 2, 3 s


def test_bad_rate():
    with pytest.raises(ValueError):
        run_playback([raw("/a", 0)], lambda m: None, rate=0.0)
