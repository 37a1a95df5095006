"""Lockstep barrier and exact-stamp synchroniser."""

from __future__ import annotations

from vtvl_common.lockstep import Barrier, ExactSync


def test_barrier_waits_for_every_input_of_the_exact_stamp():
    b = Barrier(["/a", "/b"])
    assert not b.ready(20) and b.missing(20) == ["/a", "/b"]
    b.offer("/a", 20, 1)
    b.offer("/b", 0, "old")
    assert b.missing(20) == ["/b"]
    b.offer("/b", 20, 2)
    assert b.ready(20)
    values, recovered = b.take(20)
    assert values == {"/a": 1, "/b": 2} and recovered == []
    b.offer("/a", 0, "stale")  # an older stamp never replaces a newer one
    assert b.has("/a", 20)


def test_lost_input_is_not_awaited_until_it_returns():
    b = Barrier(["/a", "/b"])
    b.offer("/a", 40, 1)
    assert b.mark_lost(b.missing(40)) == ["/b"]
    assert b.ready(40)
    values, recovered = b.take(40)
    assert values["/b"] is None and recovered == []
    assert b.mark_lost(["/b"]) == []  # already lost: no second fault
    b.offer("/a", 60, 1)
    b.offer("/b", 60, 5)
    values, recovered = b.take(60)
    assert values["/b"] == 5 and recovered == ["/b"] and not b.lost


def test_exact_sync_joins_on_identical_stamps_and_drops_older():
    got = []
    s = ExactSync(["/x", "/y"], lambda t, d: got.append((t, d["/x"], d["/y"])))
    s.add("/x", 1, "x1")
    s.add("/x", 2, "x2")
    s.add("/y", 2, "y2")
    s.add("/y", 1, "y1")  # stamp 1 was dropped when 2 completed
    assert got == [(2, "x2", "y2")]
