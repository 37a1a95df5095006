"""Bag writing/reading: interoperability with mcap+mcap_ros2 and rosbags, counts, crash truncation, repair."""

from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from conftest import TOPICS, Msgs, ns, traj, write_flight_bag
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader

from vtvl_bringup.record import bag as B


def test_roundtrip_with_mcap_ros2_decoder(flight_bag):
    path, counts = flight_bag
    got = dict.fromkeys(TOPICS, 0)
    z = []
    with open(B.mcap_file(path), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema, channel, message, ros_msg in reader.iter_decoded_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            got[channel.topic] += 1
            if channel.topic == "/truth/odom":
                stamp = ros_msg.header.stamp.sec + 1e-9 * ros_msg.header.stamp.nanosec
                assert message.log_time == ns(stamp)
                z.append((stamp, ros_msg.pose.pose.position.z))
    assert got == counts
    z = np.array(z)
    np.testing.assert_allclose(z[:, 1], traj(z[:, 0])[0], atol=1e-12)


def test_roundtrip_with_rosbags(flight_bag):
    path, counts = flight_bag
    with Reader(path) as r:
        assert {c.topic: c.msgcount for c in r.connections} == counts
        assert r.message_count == sum(counts.values())
    with AnyReader([path]) as r:
        got = dict.fromkeys(TOPICS, 0)
        last_t = -1
        for conn, t, raw in r.messages():
            got[conn.topic] += 1
            assert t >= last_t  # rosbags yields in time order
            last_t = t
            if conn.topic == "/imu":
                msg = r.deserialize(raw, conn.msgtype)
                assert msg.linear_acceleration.z == 9.80665
                assert t == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
    assert got == counts


def test_counts_accessors_agree(flight_bag):
    path, counts = flight_bag
    assert B.is_complete(path)
    assert B.message_counts(path) == counts  # from the summary
    info = B.read_info(path)  # from a scan
    assert info.counts == counts and info.complete
    assert info.topics == TOPICS


def test_raw_bytes_preserved(tmp_path, msgs):
    payloads = [msgs.clock(k * 1000) for k in range(50)] + [b"\x00\x01\x00\x00" + bytes(range(200))]
    with B.BagWriter(tmp_path / "b", chunk_size_bytes=300) as w:
        w.add_topic("/clock", "rosgraph_msgs/Clock")
        for k, p in enumerate(payloads):
            w.write("/clock", k, p)
    assert [m.data for m in B.iter_raw(tmp_path / "b")] == payloads


def test_empty_bag(tmp_path):
    with B.BagWriter(tmp_path / "e") as w:
        w.add_topic("/imu", "sensor_msgs/msg/Imu")
    assert B.message_counts(tmp_path / "e") == {"/imu": 0}
    with Reader(tmp_path / "e") as r:
        assert r.message_count == 0


def test_cdr_stamp(msgs):
    for t_ns in (0, 1, 999_999_999, 1_000_000_000, 123_456_789_012):
        assert B.cdr_stamp_ns(msgs.clock(t_ns)) == t_ns
        assert B.cdr_stamp_ns(msgs.baro(t_ns, 1.0)) == t_ns
    ts = B.typestore()
    hdr = msgs.header(7_000_000_005)
    be = bytes(ts.serialize_cdr(hdr, "std_msgs/msg/Header", little_endian=False))
    assert be[1] == 0 and B.cdr_stamp_ns(be) == 7_000_000_005
    assert B.has_leading_stamp("rosgraph_msgs/msg/Clock")
    assert B.has_leading_stamp("sensor_msgs/Imu")
    assert B.has_leading_stamp("diagnostic_msgs/msg/DiagnosticArray")
    assert not B.has_leading_stamp("geometry_msgs/msg/Vector3")
    assert not B.has_leading_stamp("std_msgs/msg/Float64")


def test_refuses_existing_and_unknown(tmp_path):
    (tmp_path / "x").mkdir()
    with pytest.raises(FileExistsError):
        B.BagWriter(tmp_path / "x")
    with B.BagWriter(tmp_path / "y") as w, pytest.raises(KeyError):
        w.add_topic("/a", "nope_msgs/msg/Nothing")


def _chunk_end_times(mcap_path):
    """(end offset, last log_time) of every chunk, from the complete file's summary (mcap's own reader)."""
    with open(mcap_path, "rb") as f:
        summary = make_reader(f).get_summary()
    return sorted((c.chunk_start_offset + c.chunk_length, c.message_end_time) for c in summary.chunk_indexes)


def _strictly_timed_bag(path, n=600):
    """/clock messages with strictly increasing log_time k, small chunks."""
    m = Msgs()
    payloads = [m.clock(k) for k in range(n)]
    with B.BagWriter(path, chunk_size_bytes=1500) as w:
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
        for k, p in enumerate(payloads):
            w.write("/clock", k, p)
    return payloads


@pytest.mark.parametrize("where", ["mid_chunk", "chunk_boundary", "before_first_chunk", "in_summary"])
def test_truncated_bag_readable_and_repairable(tmp_path, where):
    full = tmp_path / "full"
    payloads = _strictly_timed_bag(full)
    mcap = B.mcap_file(full)
    ends = _chunk_end_times(mcap)
    assert len(ends) > 5
    size = mcap.stat().st_size
    cut = {
        "mid_chunk": (ends[3][0] + ends[4][0]) // 2,
        "chunk_boundary": ends[3][0],
        "before_first_chunk": ends[0][0] - 10,
        "in_summary": ends[-1][0] + (size - ends[-1][0]) // 2,
    }[where]
    # expected: every message of every chunk that ends at or before the cut (log_time = index)
    complete = [t for end, t in ends if end <= cut]
    n_expected = complete[-1] + 1 if complete else 0

    bag = tmp_path / "cut"
    shutil.copytree(full, bag)
    (bag / "metadata.yaml").unlink()
    with open(B.mcap_file(bag), "r+b") as f:
        f.truncate(cut)
    assert not B.is_complete(bag)
    with pytest.raises(Exception):  # noqa: B017  (rosbags refuses a bag without metadata/footer)
        with Reader(bag):
            pass

    got = list(B.iter_raw(bag))
    assert [m.data for m in got] == payloads[:n_expected]
    # the channel record lives in the first chunk: cut before it, the topic is unknown too
    expected_counts = {"/clock": n_expected} if where != "before_first_chunk" else {}
    assert B.message_counts(bag) == expected_counts

    assert B.repair(bag) == expected_counts
    assert B.is_complete(bag)
    with Reader(bag) as r:
        assert r.message_count == n_expected
        assert [bytes(raw) for _c, _t, raw in r.messages()] == payloads[:n_expected]


def test_killed_writer_keeps_flushed_chunks(tmp_path):
    """A writer process that dies without closing: everything before its last flush is readable."""
    bag = tmp_path / "killed"
    script = textwrap.dedent(
        f"""
        import os
        from vtvl_bringup.record import bag as B
        ts = B.typestore()
        Clock, Time = ts.types["rosgraph_msgs/msg/Clock"], ts.types["builtin_interfaces/msg/Time"]
        w = B.BagWriter({str(bag)!r}, chunk_size_bytes=10**9, flush_period_s=1e9)
        w.add_topic("/clock", "rosgraph_msgs/msg/Clock")
        for k in range(130):
            msg = Clock(clock=Time(sec=0, nanosec=k))
            w.write("/clock", k, bytes(ts.serialize_cdr(msg, "rosgraph_msgs/msg/Clock")))
            if k in (49, 99):
                w.flush()
        os._exit(0)  # like SIGKILL: no close, no summary, no metadata.yaml
        """
    )
    subprocess.run([sys.executable, "-c", script], check=True, timeout=60)
    assert not (bag / "metadata.yaml").exists()
    assert B.read_info(bag).counts == {"/clock": 100}
    assert [B.cdr_stamp_ns(m.data) for m in B.iter_raw(bag)] == list(range(100))
    assert B.repair(bag) == {"/clock": 100}
    with AnyReader([bag]) as r:
        assert sum(1 for _ in r.messages()) == 100


def test_repair_of_flight_bag_keeps_everything_decodable(tmp_path):
    bag = tmp_path / "f"
    _w, counts = write_flight_bag(bag, chunk_size_bytes=8 * 1024)
    (bag / "metadata.yaml").unlink()
    B.repair(bag, keep_original=True)
    assert B.message_counts(bag) == counts
    assert B.mcap_file(bag).with_name(B.mcap_file(bag).name + ".orig").exists()
    odom = B.odometry_arrays(bag)
    np.testing.assert_allclose(odom["p_n"][:, 2], traj(odom["t_s"])[0], atol=1e-12)


# ------------------------------------------------------------------------------ the bag tools on damaged bags
def _tool(name, *args):
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    return subprocess.run(
        [sys.executable, str(root / "scripts" / name), *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        env={"VTVL_IN_VENV": "1", "PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg"},
    )


def test_check_names_a_cut_bag_how_far_it_reads_and_the_repair(tmp_path, flight_bag):
    path, counts = flight_bag
    info, problem = B.check(path)
    assert problem is None and info.counts == counts
    cut = tmp_path / "cut"
    shutil.copytree(path, cut)  # metadata.yaml stays: it lists what the closed bag held
    mcap = B.mcap_file(cut)
    with open(mcap, "r+b") as f:
        f.truncate(int(mcap.stat().st_size * 0.6))
    info, problem = B.check(cut)
    n, want = sum(info.counts.values()), sum(counts.values())
    assert 0 < n < want
    assert str(mcap) in problem and f"{n} of the {want} messages" in problem and "repair_bag.py" in problem
    assert "cut" in problem and "up to t =" in problem


def test_tools_refuse_a_missing_or_unreadable_bag_and_warn_on_a_cut_one(tmp_path, flight_bag):
    path, _counts = flight_bag
    for tool in ("replay.py", "plot.py", "evaluate_nav.py", "repair_bag.py"):
        p = _tool(tool, tmp_path / "nowhere")
        assert p.returncode == 2 and "Traceback" not in p.stderr and "nowhere" in p.stderr, (tool, p.stderr)
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "bag_0.mcap").write_bytes(b"this is not an mcap file at all")
    p = _tool("plot.py", junk)
    assert p.returncode == 2 and "not an MCAP file" in p.stderr and "Traceback" not in p.stderr
    damaged = tmp_path / "damaged"
    shutil.copytree(path, damaged)
    mcap = B.mcap_file(damaged)
    data = bytearray(mcap.read_bytes())
    data[40:400] = bytes(360)  # the first chunk's bytes zeroed: nothing after the header reads
    mcap.write_bytes(bytes(data))
    p = _tool("replay.py", damaged, "--fast")
    assert p.returncode == 2 and "nothing readable" in p.stderr and str(mcap) in p.stderr, p.stderr
    assert "Traceback" not in p.stderr
    cut = tmp_path / "cut"
    shutil.copytree(path, cut)
    with open(B.mcap_file(cut), "r+b") as f:
        f.truncate(int(B.mcap_file(cut).stat().st_size * 0.6))
    p = _tool("repair_bag.py", cut)
    assert p.returncode == 0 and "incomplete bag" in p.stderr and "repaired:" in p.stdout
    assert B.check(cut)[1] is None  # whole again (with what was readable)
    p = _tool("repair_bag.py", cut)
    assert p.returncode == 0 and "nothing to do" in p.stdout
