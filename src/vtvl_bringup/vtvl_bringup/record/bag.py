"""rosbag2/MCAP bags: write raw CDR, read (also crash-truncated bags), repair, decode for analysis.

A bag is a rosbag2 directory::

    <bag>/metadata.yaml       rosbag2 metadata, version 9, storage_identifier "mcap"
    <bag>/<bag>_0.mcap        MCAP, profile "ros2", schemas "ros2msg", channels "cdr", zstd chunks

ROS-free: no rclpy and no generated message classes; message definitions come from the rosbags
typestore for ROS 2 Jazzy (``Stores.ROS2_JAZZY``). Writing takes raw CDR bytes and never deserialises
(the recorder's hot path). Data are flushed to the OS one complete chunk at a time, so a writer killed
at any instant leaves a file whose every complete chunk is readable (:func:`iter_raw` reads such a
file; :func:`repair` rewrites it with a summary, footer and ``metadata.yaml`` so that every rosbag2
tool opens it again). See ``docs/recording.md``.

Times in a bag are integer nanoseconds. The recorder writes *sim time* (the message's header stamp)
as the MCAP ``log_time``; see ``docs/recording.md`` and :func:`cdr_stamp_ns`.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import struct
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mcap.data_stream import ReadDataStream
from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.stream_reader import breakup_chunk
from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as _McapWriter
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos
from rosbags.typesys import Stores, get_typestore

__all__ = [
    "BagInfo",
    "BagWriter",
    "check",
    "preflight",
    "Event",
    "RawMessage",
    "cdr_stamp_ns",
    "decode_topic",
    "events",
    "detections",
    "fluid_pressure_arrays",
    "has_leading_stamp",
    "imu_arrays",
    "is_complete",
    "joint_state_arrays",
    "make_qos",
    "mcap_file",
    "message_counts",
    "normalize_msgtype",
    "odometry_arrays",
    "read_info",
    "iter_raw",
    "repair",
    "typestore",
]

METADATA_FILE = "metadata.yaml"
ROSBAG2_VERSION = 9
_MAGIC = b"\x89MCAP0\r\n"
_OP_HEADER, _OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
_TYPESTORE = None


def typestore():
    """The rosbags typestore of ROS 2 Jazzy message definitions (created once)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def normalize_msgtype(msgtype: str) -> str:
    """``"sensor_msgs/Imu"`` or ``"sensor_msgs/msg/Imu"`` -> ``"sensor_msgs/msg/Imu"``."""
    parts = msgtype.strip().split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and parts[0] and parts[2]:
        return msgtype.strip()
    raise ValueError(f"not a ROS 2 message type name: {msgtype!r}")


def make_qos(*, reliable: bool = True, transient_local: bool = False, depth: int = 10) -> Qos:
    """A rosbags QoS record (stored as the topic's ``offered_qos_profiles`` in the bag)."""
    zero = QosTime(0, 0)
    return Qos(
        QosHistory.KEEP_LAST,
        int(depth),
        QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
        QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
        zero,
        zero,
        QosLiveliness.AUTOMATIC,
        zero,
        False,
    )


# --------------------------------------------------------------------------------------------------
# Cheap stamp extraction from CDR bytes (no deserialisation)


def has_leading_stamp(msgtype: str) -> bool:
    """True if the type's first field is a ``std_msgs/Header`` or a ``builtin_interfaces/Time``.

    For such types the stamp sits at a fixed place in the CDR payload (bytes 4..12), see
    :func:`cdr_stamp_ns`. True for every stamped common_interfaces type and for rosgraph_msgs/Clock.
    """
    ts = typestore()
    name = normalize_msgtype(msgtype)
    if name == "builtin_interfaces/msg/Time":
        return True
    try:
        fields = ts.fielddefs[name][1]
    except KeyError:
        return False
    if not fields:
        return False
    _fname, (_kind, ftype) = fields[0]
    return ftype in ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")


def cdr_stamp_ns(data: bytes | memoryview) -> int:
    """Read the leading ``builtin_interfaces/Time`` of a CDR payload, in ns.

    Valid only for types where :func:`has_leading_stamp` is true. The 4-byte CDR encapsulation
    header's second byte says the byte order (1 = little endian); the Time (int32 sec, uint32 nanosec)
    follows at offset 4.
    """
    fmt = "<iI" if data[1] == 1 else ">iI"
    sec, nsec = struct.unpack_from(fmt, data, 4)
    return sec * 1_000_000_000 + nsec


# --------------------------------------------------------------------------------------------------
# Writer


@dataclass
class _Topic:
    channel_id: int
    topic: str
    msgtype: str
    qos: list[Qos]
    rihs01: str
    count: int = 0


class BagWriter:
    """Write a rosbag2/MCAP bag from raw CDR payloads.

    Parameters
    ----------
    path : str or Path
        Bag directory; must not exist (it is created).
    chunk_size_bytes : int
        A chunk is closed and flushed to the OS when its uncompressed size passes this.
    flush_period_s : float
        Wall-clock seconds after which :meth:`maybe_flush` (called on every write) closes the chunk
        even if it is small, so a crash loses at most about this much recording.
    compression : {"zstd", "lz4", "none"}
        Chunk compression.
    mcap_name : str, optional
        File name of the MCAP inside the bag (default ``<dirname>_0.mcap`` as ``ros2 bag`` does).
    monotonic : callable
        Wall clock used for the flush period (injectable for tests).
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        chunk_size_bytes: int = 256 * 1024,
        flush_period_s: float = 1.0,
        compression: str = "zstd",
        mcap_name: str | None = None,
        monotonic: Callable[[], float] = time.monotonic,
    ) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f"{self.path} exists already, not overwriting")
        if chunk_size_bytes < 1:
            raise ValueError("chunk_size_bytes must be >= 1")
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
        if compression not in comp:
            raise ValueError(f"compression must be one of {sorted(comp)}, got {compression!r}")
        self.path.mkdir(parents=True)
        self.mcap_path = self.path / (mcap_name or f"{self.path.name}_0.mcap")
        self._file = open(self.mcap_path, "xb")
        # chunk_size is managed here (not by mcap) so that every closed chunk is also flushed to the OS.
        self._mcap = _McapWriter(self._file, chunk_size=2**62, compression=comp[compression], index_types=IndexType.ALL)
        self._mcap.start(profile="ros2", library="vtvl_bringup.record.bag")
        self._chunk_size = int(chunk_size_bytes)
        self._flush_period_s = float(flush_period_s)
        self._monotonic = monotonic
        self._last_flush = monotonic()
        self._pending_bytes = 0
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, _Topic] = {}
        self._t_min = None
        self._t_max = None
        self._closed = False

    # context manager -------------------------------------------------------------------------------
    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def topics(self) -> dict[str, str]:
        """Registered topics: name -> message type."""
        return {t.topic: t.msgtype for t in self._topics.values()}

    @property
    def counts(self) -> dict[str, int]:
        """Messages written so far per topic."""
        return {t.topic: t.count for t in self._topics.values()}

    def add_topic(self, topic: str, msgtype: str, offered_qos: Sequence[Qos] = ()) -> None:
        """Register a topic (once) with its message type, e.g. ``"sensor_msgs/msg/Imu"``."""
        if topic in self._topics:
            raise ValueError(f"topic {topic!r} registered twice")
        msgtype = normalize_msgtype(msgtype)
        ts = typestore()
        if msgtype not in ts.fielddefs:
            raise KeyError(f"message type {msgtype!r} is not in the ROS 2 Jazzy typestore")
        if msgtype not in self._schemas:
            msgdef, _ = ts.generate_msgdef(msgtype, ros_version=2)
            self._schemas[msgtype] = self._mcap.register_schema(msgtype, "ros2msg", msgdef.encode())
        rihs01 = ts.hash_rihs01(msgtype)
        qos = list(offered_qos)
        cid = self._mcap.register_channel(
            topic,
            "cdr",
            self._schemas[msgtype],
            {"offered_qos_profiles": _qos_yaml(qos), "topic_type_hash": rihs01},
        )
        self._topics[topic] = _Topic(cid, topic, msgtype, qos, rihs01)

    def write(self, topic: str, log_time_ns: int, data: bytes, publish_time_ns: int | None = None) -> None:
        """Append one raw CDR message (bytes are stored as given)."""
        t = self._topics[topic]
        self._mcap.add_message(
            t.channel_id, int(log_time_ns), data, int(log_time_ns if publish_time_ns is None else publish_time_ns)
        )
        t.count += 1
        self._t_min = log_time_ns if self._t_min is None or log_time_ns < self._t_min else self._t_min
        self._t_max = log_time_ns if self._t_max is None or log_time_ns > self._t_max else self._t_max
        self._pending_bytes += len(data) + 31
        if self._pending_bytes >= self._chunk_size:
            self.flush()
        else:
            self.maybe_flush()

    def maybe_flush(self) -> None:
        """Flush if the flush period has passed since the last flush (cheap; call it from a timer)."""
        if self._pending_bytes and self._monotonic() - self._last_flush >= self._flush_period_s:
            self.flush()

    def flush(self) -> None:
        """Close the current chunk and hand everything written so far to the OS (no fsync)."""
        if self._closed:
            return
        self._mcap.flush()
        self._pending_bytes = 0
        self._last_flush = self._monotonic()

    def close(self) -> dict[str, int]:
        """Write the summary and footer, then ``metadata.yaml``; returns the per-topic counts."""
        if self._closed:
            return self.counts
        meta = self._metadata()
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(meta, sort_keys=False)})
        self._mcap.finish()
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        self._closed = True
        _write_metadata(self.path, meta)
        return self.counts

    def _metadata(self) -> dict:
        topics = [
            (t.topic, t.msgtype, t.qos, t.rihs01, t.count) for t in sorted(self._topics.values(), key=_by_channel)
        ]
        return _metadata_dict(self.mcap_path.name, topics, self._t_min, self._t_max)


def _by_channel(t: _Topic) -> int:
    return t.channel_id


def _qos_yaml(qos: list[Qos]) -> str:
    return yaml.safe_dump(dump_qos_v9(qos), sort_keys=False) if qos else ""


def _metadata_dict(mcap_name: str, topics, t_min, t_max) -> dict:
    start = int(t_min) if t_min is not None else 0
    duration = int(t_max - t_min) if t_min is not None else 0
    total = sum(c for *_x, c in topics)
    return {
        "version": ROSBAG2_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": total,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": name,
                    "type": msgtype,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": dump_qos_v9(list(qos)),
                    "type_description_hash": rihs01,
                },
                "message_count": count,
            }
            for name, msgtype, qos, rihs01, count in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [mcap_name],
        "files": [
            {
                "path": mcap_name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": total,
            }
        ],
        "custom_data": None,
        "ros_distro": "jazzy",
    }


def _write_metadata(bag: Path, meta: dict) -> None:
    tmp = bag / (METADATA_FILE + ".tmp")
    tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": meta}, sort_keys=False), "utf8")
    os.replace(tmp, bag / METADATA_FILE)


# --------------------------------------------------------------------------------------------------
# Reading (tolerant of a truncated end)


@dataclass(frozen=True)
class RawMessage:
    """One message as stored: topic, type, times in ns, raw CDR bytes."""

    topic: str
    msgtype: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


@dataclass
class BagInfo:
    """What a scan of the MCAP found."""

    topics: dict[str, str] = field(default_factory=dict)  # topic -> msgtype
    counts: dict[str, int] = field(default_factory=dict)  # topic -> messages in complete chunks
    qos: dict[str, list[Qos]] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    complete: bool = False  # footer reached (the file was closed properly)
    readable_bytes: int = 0  # file offset after the last record that could be read
    file_bytes: int = 0  # size of the MCAP file
    damage: str | None = None  # why the scan stopped before the footer (a cut, a damaged chunk), if it did


def mcap_file(bag: str | os.PathLike) -> Path:
    """The MCAP file of a bag directory (or the path itself if it is a file)."""
    bag = Path(bag)
    if bag.is_file():
        return bag
    meta = bag / METADATA_FILE
    if meta.exists():
        try:
            info = yaml.safe_load(meta.read_text("utf8"))["rosbag2_bagfile_information"]
            cand = bag / info["relative_file_paths"][0]
            if cand.exists():
                return cand
        except (KeyError, IndexError, TypeError, yaml.YAMLError):
            pass
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise FileNotFoundError(f"{bag}: expected exactly one .mcap file, found {len(files)}")
    return files[0]


def _records(f, size: int, info: BagInfo) -> Iterator[tuple[int, bytes]]:
    """(opcode, body) of every record fully inside the file; stops quietly at a cut (noted in ``info.damage``)."""
    info.file_bytes = size
    if f.read(8) != _MAGIC:
        raise ValueError(f"{getattr(f, 'name', 'file')}: not an MCAP file (bad magic)")
    pos = 8
    info.readable_bytes = pos
    while True:
        head = f.read(9)
        if len(head) < 9:
            info.damage = f"the file ends at byte {size} without the MCAP footer (cut short)"
            return
        op, length = struct.unpack("<BQ", head)
        if pos + 9 + length > size:
            info.damage = f"the file is cut inside a record at byte {pos} (of {size})"
            return
        body = f.read(length)
        pos += 9 + length
        yield op, body
        info.readable_bytes = pos
        if op == _OP_FOOTER:
            info.complete = True
            return


def _scan(bag, topics: Iterable[str] | None, info: BagInfo) -> Iterator[RawMessage]:
    path = mcap_file(bag)
    want = None if topics is None else set(topics)
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    size = path.stat().st_size

    def handle(op: int, rec) -> Iterator[RawMessage]:
        if op == _OP_SCHEMA:
            schemas[rec.id] = rec.name
        elif op == _OP_CHANNEL:
            msgtype = schemas.get(rec.schema_id, "")
            channels[rec.id] = (rec.topic, msgtype)
            info.topics.setdefault(rec.topic, msgtype)
            info.counts.setdefault(rec.topic, 0)
            qos_text = rec.metadata.get("offered_qos_profiles", "")
            try:
                info.qos[rec.topic] = parse_qos(qos_text) if qos_text else []
            except Exception:
                info.qos[rec.topic] = []
        elif op == _OP_MESSAGE:
            topic, msgtype = channels[rec.channel_id]
            info.counts[topic] += 1
            info.start_ns = rec.log_time if info.start_ns is None else min(info.start_ns, rec.log_time)
            info.end_ns = rec.log_time if info.end_ns is None else max(info.end_ns, rec.log_time)
            if want is None or topic in want:
                yield RawMessage(topic, msgtype, rec.log_time, rec.publish_time, bytes(rec.data))

    with open(path, "rb") as f:
        for op, body in _records(f, size, info):
            stream = ReadDataStream(io.BytesIO(body))
            if op == _OP_SCHEMA:
                yield from handle(op, Schema.read(stream))
            elif op == _OP_CHANNEL:
                yield from handle(op, Channel.read(stream))
            elif op == _OP_MESSAGE:
                yield from handle(op, Message.read(stream, len(body)))
            elif op == _OP_CHUNK:
                try:
                    inner = breakup_chunk(Chunk.read(stream), validate_crc=True)
                except Exception as exc:
                    info.complete = False
                    info.damage = f"a damaged chunk ends the readable part ({type(exc).__name__}: {exc})"
                    info.readable_bytes = max(8, info.readable_bytes - len(body) - 9)
                    return
                for rec in inner:
                    kind = {Schema: _OP_SCHEMA, Channel: _OP_CHANNEL, Message: _OP_MESSAGE}.get(type(rec))
                    if kind is not None:
                        yield from handle(kind, rec)
            elif op == _OP_FOOTER:
                Footer.read(stream)


def iter_raw(bag: str | os.PathLike, topics: Iterable[str] | None = None) -> Iterator[RawMessage]:
    """Every message in file order (the recorder's arrival order), raw bytes, optionally some topics.

    Reads a properly closed bag and equally a bag cut short by a crash (no summary, no footer, no
    ``metadata.yaml``, a partly written last chunk): it yields every message of every complete chunk
    and stops quietly at the first incomplete or damaged record.
    """
    yield from _scan(bag, topics, BagInfo())


def read_info(bag: str | os.PathLike) -> BagInfo:
    """Scan the whole MCAP (tolerantly) and report topics, per-topic counts, time span, completeness."""
    info = BagInfo()
    for _ in _scan(bag, (), info):
        pass
    return info


def _metadata_counts(bag: str | os.PathLike) -> dict[str, int] | None:
    """Per-topic message counts that ``metadata.yaml`` lists (written when the bag was closed), or None."""
    meta = Path(bag) / METADATA_FILE
    if not (Path(bag).is_dir() and meta.is_file()):
        return None
    try:
        info = yaml.safe_load(meta.read_text("utf8"))["rosbag2_bagfile_information"]
        return {t["topic_metadata"]["name"]: int(t["message_count"]) for t in info["topics_with_message_count"]}
    except (KeyError, TypeError, ValueError, yaml.YAMLError):
        return None


def check(bag: str | os.PathLike) -> tuple[BagInfo, str | None]:
    """Scan a bag and say what is wrong with it, for the tools that read bags.

    Returns ``(info, problem)``: ``problem`` is None for a whole bag, else one paragraph naming the file, how far it
    could be read (bytes, messages, sim time, against what ``metadata.yaml`` lists when the bag was closed) and the
    repair. Raises FileNotFoundError (no bag, no or several .mcap files) and ValueError (not an MCAP file) with the
    path in the message.
    """
    path = mcap_file(bag)
    info = read_info(bag)
    listed = _metadata_counts(bag)
    n = sum(info.counts.values())
    missing = None
    if listed is not None:
        want = sum(listed.values())
        short = {t: c - info.counts.get(t, 0) for t, c in listed.items() if info.counts.get(t, 0) < c}
        if short:
            missing = f"{n} of the {want} messages metadata.yaml lists ({100.0 * n / max(want, 1):.0f} %)"
    if info.complete and info.damage is None and missing is None:
        return info, None
    span = f" up to t = {info.end_ns * 1e-9:.3f} s" if info.end_ns is not None else ""
    pct = 100.0 * info.readable_bytes / max(info.file_bytes, 1)
    read = f"{info.readable_bytes} of {info.file_bytes} bytes ({pct:.0f} %)"
    what = missing or f"{n} messages"
    why = info.damage or "the message counts fall short of metadata.yaml"
    return info, (
        f"{path}: incomplete bag — {why}. Readable: {read}, {what}{span}; everything after that is lost. "
        f"`scripts/repair_bag.py {bag}` rewrites it from the readable part (summary, footer, metadata.yaml) so that "
        "rosbags and `ros2 bag` open it."
    )


def preflight(bag: str | os.PathLike, tool: str) -> BagInfo:
    """:func:`check` for a command-line tool: an incomplete bag is a warning on stderr (the tool goes on with what
    is readable); a bag with no readable message raises ValueError (the tool exits 2 with it)."""
    import sys

    info, problem = check(bag)
    if sum(info.counts.values()) == 0:
        why = f" ({info.damage})" if info.damage else ""
        raise ValueError(f"{mcap_file(bag)}: nothing readable in the bag{why}; it cannot be repaired")
    if problem:
        print(f"{tool}: warning: {problem}", file=sys.stderr)
    return info


def is_complete(bag: str | os.PathLike) -> bool:
    """True if the MCAP ends with a valid footer and the bag directory has ``metadata.yaml``."""
    path = mcap_file(bag)
    if Path(bag).is_dir() and not (Path(bag) / METADATA_FILE).exists():
        return False
    size = path.stat().st_size
    if size < 8 + 37 + 8:
        return False
    with open(path, "rb") as f:
        f.seek(size - 8)
        if f.read(8) != _MAGIC:
            return False
        f.seek(size - 8 - 29)
        return f.read(9) == b"\x02\x14\x00\x00\x00\x00\x00\x00\x00"


def message_counts(bag: str | os.PathLike) -> dict[str, int]:
    """Messages per topic: from the MCAP summary statistics if the bag is complete, else by a scan."""
    if is_complete(bag):
        from mcap.reader import make_reader

        with open(mcap_file(bag), "rb") as f:
            summary = make_reader(f).get_summary()
        if summary is not None and summary.statistics is not None:
            counts = {ch.topic: 0 for ch in summary.channels.values()}
            for cid, n in summary.statistics.channel_message_counts.items():
                counts[summary.channels[cid].topic] += n
            return counts
    return read_info(bag).counts


def repair(bag: str | os.PathLike, *, keep_original: bool = False) -> dict[str, int]:
    """Rewrite a crash-truncated bag so that rosbag2 tools open it: summary, footer, ``metadata.yaml``.

    Keeps every message of every complete chunk, in file order. A bag that is already complete is left
    alone. With ``keep_original`` the damaged MCAP is kept next to it as ``<name>.mcap.orig`` (not listed
    in ``metadata.yaml``). Returns the per-topic counts of the repaired bag.
    """
    bag = Path(bag)
    if is_complete(bag):
        return message_counts(bag)
    src = mcap_file(bag)
    info = read_info(bag)
    tmp_dir = bag.parent / f".{bag.name}.repair-{os.getpid()}"
    if tmp_dir.exists():
        shutil.rmtree(tmp_dir)
    with BagWriter(tmp_dir, mcap_name=src.name, chunk_size_bytes=1024 * 1024, flush_period_s=1e9) as w:
        for topic, msgtype in info.topics.items():
            w.add_topic(topic, msgtype, info.qos.get(topic, []))
        for m in iter_raw(bag):
            w.write(m.topic, m.log_time_ns, m.data, m.publish_time_ns)
    if keep_original:
        os.replace(src, src.with_name(src.name + ".orig"))
    os.replace(tmp_dir / src.name, src)
    os.replace(tmp_dir / METADATA_FILE, bag / METADATA_FILE)
    shutil.rmtree(tmp_dir, ignore_errors=True)
    return w.counts


# --------------------------------------------------------------------------------------------------
# Decoding for analysis (not on any hot path)


def decode_topic(bag: str | os.PathLike, topic: str) -> list[tuple[int, Any]]:
    """``[(log_time_ns, msg), ...]`` of one topic, deserialised with the rosbags typestore."""
    ts = typestore()
    return [(m.log_time_ns, ts.deserialize_cdr(m.data, m.msgtype)) for m in iter_raw(bag, [topic])]


def _stamp_s(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _empty(*shape) -> np.ndarray:
    return np.zeros((0, *shape))


def odometry_arrays(bag: str | os.PathLike, topic: str = "/truth/odom") -> dict[str, np.ndarray]:
    """nav_msgs/Odometry as arrays: ``t_s (N,)`` header stamp, ``p_n (N,3)`` m, ``q_nb (N,4)`` [w,x,y,z],
    ``v_n (N,3)`` m/s in the parent frame n, ``omega_b (N,3)`` rad/s in the child frame b,
    ``pose_cov (N,6,6)``, ``twist_cov (N,6,6)``.

    REP 103/105: the twist of an Odometry message is expressed in ``child_frame_id``. If
    ``child_frame_id`` is set and differs from ``header.frame_id``, the linear twist is rotated into n
    with the pose's attitude; the angular twist is returned as is (body rates).
    """
    from vtvl_common import quaternion as quat

    msgs = [m for _t, m in decode_topic(bag, topic)]
    n = len(msgs)
    out = {
        "t_s": np.array([_stamp_s(m) for m in msgs]),
        "p_n": np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z] for m in msgs]),
        "q_nb": np.array(
            [
                [
                    m.pose.pose.orientation.w,
                    m.pose.pose.orientation.x,
                    m.pose.pose.orientation.y,
                    m.pose.pose.orientation.z,
                ]
                for m in msgs
            ]
        ),
        "omega_b": np.array(
            [[m.twist.twist.angular.x, m.twist.twist.angular.y, m.twist.twist.angular.z] for m in msgs]
        ),
        "pose_cov": np.array([np.asarray(m.pose.covariance).reshape(6, 6) for m in msgs]),
        "twist_cov": np.array([np.asarray(m.twist.covariance).reshape(6, 6) for m in msgs]),
    }
    v = np.array([[m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.linear.z] for m in msgs])
    if n:
        for i, m in enumerate(msgs):
            if m.child_frame_id and m.child_frame_id != m.header.frame_id:
                v[i] = quat.rotate(np.ascontiguousarray(out["q_nb"][i], dtype=np.float64), v[i].astype(np.float64))
    else:
        out = {k: _empty(3) for k in out}
        out["t_s"] = np.zeros(0)
        out["q_nb"] = _empty(4)
        out["pose_cov"] = _empty(6, 6)
        out["twist_cov"] = _empty(6, 6)
        v = _empty(3)
    out["v_n"] = v
    return out


def joint_state_arrays(bag: str | os.PathLike, topic: str = "/truth/actuators") -> dict[str, Any]:
    """sensor_msgs/JointState as arrays: ``t_s (N,)`` and per joint name a dict of ``position``,
    ``velocity``, ``effort`` arrays (N,) (NaN where a message lacks the joint or the field)."""
    msgs = [m for _t, m in decode_topic(bag, topic)]
    names: list[str] = []
    for m in msgs:
        for nm in m.name:
            if nm not in names:
                names.append(nm)
    t = np.array([_stamp_s(m) for m in msgs])
    joints = {nm: {k: np.full(len(msgs), np.nan) for k in ("position", "velocity", "effort")} for nm in names}
    for i, m in enumerate(msgs):
        for j, nm in enumerate(m.name):
            for k in ("position", "velocity", "effort"):
                arr = getattr(m, k)
                if j < len(arr):
                    joints[nm][k][i] = arr[j]
    return {"t_s": t, "joints": joints}


def imu_arrays(bag: str | os.PathLike, topic: str = "/imu") -> dict[str, np.ndarray]:
    """sensor_msgs/Imu: ``t_s``, ``gyro_rad_s (N,3)``, ``accel_m_s2 (N,3)`` (specific force, body axes)."""
    msgs = [m for _t, m in decode_topic(bag, topic)]
    return {
        "t_s": np.array([_stamp_s(m) for m in msgs]),
        "gyro_rad_s": np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z] for m in msgs])
        if msgs
        else _empty(3),
        "accel_m_s2": np.array(
            [[m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z] for m in msgs]
        )
        if msgs
        else _empty(3),
    }


def fluid_pressure_arrays(bag: str | os.PathLike, topic: str = "/baro") -> dict[str, np.ndarray]:
    """sensor_msgs/FluidPressure: ``t_s``, ``pressure_pa``."""
    msgs = [m for _t, m in decode_topic(bag, topic)]
    return {"t_s": np.array([_stamp_s(m) for m in msgs]), "pressure_pa": np.array([m.fluid_pressure for m in msgs])}


def range_arrays(bag: str | os.PathLike, topic: str = "/range") -> dict[str, np.ndarray]:
    """sensor_msgs/Range: ``t_s``, ``range_m`` (``±inf`` out of range, REP 117), ``max_range_m``."""
    msgs = [m for _t, m in decode_topic(bag, topic)]
    return {
        "t_s": np.array([_stamp_s(m) for m in msgs]),
        "range_m": np.array([m.range for m in msgs], dtype=np.float64),
        "max_range_m": np.array([m.max_range for m in msgs], dtype=np.float64),
    }


@dataclass(frozen=True)
class Event:
    """A vehicle event from /vehicle/events (diagnostic_msgs/DiagnosticArray, one per status)."""

    t_s: float
    name: str
    message: str
    values: dict[str, str]


def events(bag: str | os.PathLike, topic: str = "/vehicle/events") -> list[Event]:
    """Every event in the bag, sorted by time: status.name = event, message = text, values = key/values."""
    out = []
    for _t, m in decode_topic(bag, topic):
        for st in m.status:
            out.append(Event(_stamp_s(m), st.name, st.message, {kv.key: kv.value for kv in st.values}))
    out.sort(key=lambda e: e.t_s)
    return out


def detections(bag: str | os.PathLike, topic: str = "/gnc/events") -> list[dict[str, Any]]:
    """What the GNC nodes detected (/gnc/events, ``vtvl_common.detections``), sorted by time: ``t_s``, ``source``
    (the node), ``name`` (a state, a counter or ``recovered``), ``level`` and the event's values (as recorded:
    strings). The same keys as ``Detection.as_dict`` of the in-process runner."""
    out = []
    for _t, m in decode_topic(bag, topic):
        for st in m.status:
            level = st.level[0] if isinstance(st.level, bytes | bytearray) else int(st.level)
            d = {"t_s": _stamp_s(m), "source": st.message, "name": st.name, "level": level}
            out.append({**d, **{kv.key: kv.value for kv in st.values}})
    out.sort(key=lambda d: d["t_s"])
    return out


def phase_spans(bag: str | os.PathLike, topic: str = "/guidance/status") -> list[tuple[float, float, str]]:
    """The flight phases guidance published, as ``(t_start_s, t_end_s, phase)`` spans (status message = phase)."""
    spans: list[list] = []
    for _t, m in decode_topic(bag, topic):
        if not m.status:
            continue
        t, ph = _stamp_s(m), m.status[0].message
        if spans and spans[-1][2] == ph:
            spans[-1][1] = t
        else:
            if spans:
                spans[-1][1] = t
            spans.append([t, t, ph])
    return [(a, b, c) for a, b, c in spans]


def counts_json(counts: dict[str, int]) -> str:
    """Per-topic counts as stable JSON text (for logs)."""
    return json.dumps(dict(sorted(counts.items())), indent=None)
