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


def test_exact_sync_gives_a_lost_topic_up_until_it_is_back():
    got = []
    s = ExactSync(["/nav", "/sp"], lambda t, d: got.append((t, sorted(d))))
    s.add("/nav", 1, "n1")
    assert s.waiting_only_for("/sp") == 1 and s.waiting_only_for("/nav") is None
    s.give_up("/sp")  # the stamp complete without it fires now
    assert got == [(1, ["/nav"])]
    s.add("/nav", 2, "n2")  # later stamps do not wait for it
    assert got[-1] == (2, ["/nav"])
    s.add("/sp", 3, "s3")  # it is back: awaited again
    assert "/sp" not in s.lost and got[-1][0] == 2
    s.add("/nav", 3, "n3")
    assert got[-1] == (3, ["/nav", "/sp"])


def test_a_lost_input_sending_again_is_told_apart_from_a_dead_one():
    b = Barrier(["/nav", "/cmd"])
    b.offer("/nav", 10, 1)
    b.offer("/cmd", 10, 1)
    b.mark_lost(["/nav", "/cmd"])  # both silent at tick 20
    assert not b.sending_again("/nav") and not b.sending_again("/cmd")
    b.offer("/nav", 11, 1)  # the nav is back with its backlog (an old stamp, newer than it had sent)
    assert b.sending_again("/nav") and not b.sending_again("/cmd") and b.latest_stamp("/nav") == 11
    b.settle("/nav")  # it stopped gaining: dead again until it sends newer still
    assert not b.sending_again("/nav")
    b.offer("/nav", 12, 1)
    assert b.sending_again("/nav")
    b.offer("/nav", 20, 1)
    _values, recovered = b.take(20)
    assert recovered == ["/nav"] and not b.sending_again("/nav")  # recovered: not lost any more
