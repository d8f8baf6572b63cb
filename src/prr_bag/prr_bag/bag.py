"""``prr_bag``: record, inspect, repair and plot the graph's topics as rosbag2 (MCAP) bags.

    prr_bag record [-o DIR] [TOPIC ...]    record (all graph topics by default) until SIGINT/SIGTERM
    prr_bag info BAG                       topics, types, counts, rates, duration
    prr_bag recover BAG [-o DIR]           a complete bag from one whose recorder was killed
    prr_bag plot BAG [-o PNG]              contact force, F^_ext, pose and mode over time
    prr_bag animate BAG [-o GIF|MP4]       the robot, partner, line of action and force over time

Recording uses rosbags with the MCAP storage plugin and writes the raw bytes each
subscription received (no re-serialisation), with every topic's QoS in the metadata, so
``ros2 bag info``/``play`` on Jazzy read the bag. Timestamps are the recorder's clock at
reception (simulated time with use_sim_time); messages carry their sample in the header.

SIGINT and SIGTERM close the bag (MCAP summary and ``metadata.yaml``). A SIGKILL cannot be
caught: rosbags keeps the open MCAP chunk in memory (up to 1 MiB, about 0.5 s of the whole
graph at 1 kHz) and writes the summary, the footer and ``metadata.yaml`` only at close. The
recorder therefore closes its chunk and flushes the file every ``--flush-interval`` wall
seconds or ``--flush-messages`` messages, whichever comes first, and writes a provisional
``metadata.yaml`` (no counts) at open. A killed bag then holds every message up to the last
flush; ``prr_bag info`` reads such a bag record by record and ``prr_bag recover`` rewrites
it as a complete, indexed bag.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import shutil
import struct
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

WRITER_VERSION = 9  # rosbag2 metadata version of Jazzy
FLUSH_INTERVAL = 0.1
"""Wall s between chunk flushes while recording: what a SIGKILL can lose at most."""
FLUSH_MESSAGES = 1000
"""Messages after which the recorder flushes its chunk even before ``FLUSH_INTERVAL``."""
UNCLOSED = "unclosed"
"""``custom_data.prr_bag`` of the provisional metadata written at open."""


def msgtype_name(cls) -> str:
    """``pkg/msg/Name`` of a generated rclpy message class."""
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


_TYPESTORE = None


def typestore():
    """rosbags' Jazzy typestore with the ``prr_msgs`` types, registered from the package's
    ``.msg`` files (found through the ament index), so that the bags carry their schemas."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from ament_index_python.packages import get_package_share_directory
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore

        store = get_typestore(Stores.ROS2_JAZZY)
        types = {}
        for path in sorted((Path(get_package_share_directory("prr_msgs")) / "msg").glob("*.msg")):
            types.update(get_types_from_msg(path.read_text(), f"prr_msgs/msg/{path.stem}"))
        store.register(types)
        _TYPESTORE = store
    return _TYPESTORE


def rosbags_qos(profile):
    """A rosbags Qos from an rclpy QoSProfile (for the bag's metadata)."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    def dur(d):
        ns = d.nanoseconds
        return QosTime(0x7FFFFFFF, 0xFFFFFFFF) if ns == 0 else QosTime(ns // 10**9, ns % 10**9)

    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=dur(profile.deadline),
        lifespan=dur(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=dur(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


# ---------------------------------------------------------------------------- record
def mcap_path(bag: str | Path) -> Path:
    """The MCAP file of a bag directory (the one the metadata names, else the only one)."""
    bag = Path(bag)
    files = sorted(bag.glob("*.mcap"))
    if not files:
        raise FileNotFoundError(f"{bag}: no .mcap file")
    named = bag / f"{bag.name}.mcap"
    return named if named in files else files[0]


def provisional_metadata(writer, path: Path) -> None:
    """Write ``metadata.yaml`` of a bag just opened: its topics, types and QoS, no counts.

    rosbags writes the real one at close; this one makes a killed recording a recognisable
    bag (``custom_data.prr_bag: unclosed``) that ``prr_bag recover`` completes.
    """
    import yaml
    from rosbags.rosbag2.metadata import dump_qos_v9

    mcap = writer.storage.path.name
    meta = {
        "rosbag2_bagfile_information": {
            "version": writer.version,
            "storage_identifier": "mcap",
            "relative_file_paths": [mcap],
            "duration": {"nanoseconds": 0},
            "starting_time": {"nanoseconds_since_epoch": 0},
            "message_count": 0,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": c.topic,
                        "type": c.msgtype,
                        "serialization_format": c.ext.serialization_format,
                        "offered_qos_profiles": dump_qos_v9(c.ext.offered_qos_profiles),
                        "type_description_hash": c.digest,
                    },
                    "message_count": 0,
                }
                for c in writer.connections
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [
                {
                    "path": mcap,
                    "starting_time": {"nanoseconds_since_epoch": 0},
                    "duration": {"nanoseconds": 0},
                    "message_count": 0,
                }
            ],
            "custom_data": {"prr_bag": UNCLOSED},
            "ros_distro": "rosbags",
        }
    }
    tmp = path / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump(meta, sort_keys=False), encoding="utf-8")
    tmp.replace(path / "metadata.yaml")


def _known_topics() -> dict[str, tuple[type, object]]:
    """``{topic: (type, QoS)}`` a recorder takes: the graph's, and the display topics."""
    from prr_msgs_py import topics

    graph = {t: (cls, topics.TOPIC_QOS[t]) for t, cls in topics.TOPIC_TYPES.items()}
    return {**graph, **topics.display_topics()}


def make_recorder(
    output: Path | None,
    topic_names: list[str] | None,
    wait: float,
    flush_interval: float = FLUSH_INTERVAL,
    flush_messages: int = FLUSH_MESSAGES,
):
    """The recorder node class, bound to its output, topics and flush policy.

    ``flush_interval`` (wall s, 0: never by time) and ``flush_messages`` (0: never by count)
    bound what a SIGKILL loses: the messages received since the last flush. ``output`` None:
    the node reads all of them from its parameters (``RecorderNode``, for composing).
    """
    from rcl_interfaces.msg import ParameterDescriptor
    from rclpy.clock import Clock, ClockType
    from rclpy.exceptions import ParameterException
    from rclpy.node import Node
    from rosbags.rosbag2 import StoragePlugin, Writer, WriterError

    from prr_msgs_py import topics
    from prr_runtime.node_tools import FaultCounter, ParameterError, declare, subscription

    class Recorder(Node):
        """Writes every message of the chosen topics, as received, into one bag."""

        def __init__(self, **kwargs):
            try:
                super().__init__("prr_bag_recorder", **kwargs)
            except ParameterException as exc:  # e.g. -p use_sim_time:=maybe
                raise ParameterError(f"ROS argument: {exc}") from exc
            cfg = (output, topic_names, wait, flush_interval, flush_messages)
            if output is None:
                cfg = self._read_parameters()
            out, names, self.wait, flush_interval_, flush_messages_ = cfg
            self.output = out
            names = [  # graph names; a name given absolute or relative, in our namespace
                topics.graph_name(
                    self.resolve_topic_name(t, only_expand=True), self.get_namespace()
                )
                or t
                for t in names or topics.TOPIC_TYPES
            ]
            known = _known_topics()
            unknown = [t for t in names if t not in known]
            if unknown:
                raise ParameterError(f"unknown topics {unknown}; known: {sorted(known)}")
            self.writer = Writer(out, version=WRITER_VERSION, storage_plugin=StoragePlugin.MCAP)
            try:
                self.writer.open()
            except (WriterError, OSError) as exc:
                raise ParameterError(f"output '{out}': cannot create the bag: {exc}") from exc
            self.faults = FaultCounter(self.get_logger())
            store = typestore()
            self.counts: dict[str, int] = {}
            self.conns = {}
            for name in names:
                cls, q = known[name]
                self.conns[name] = self.writer.add_connection(  # the resolved name
                    self.resolve_topic_name(name),
                    msgtype_name(cls),
                    typestore=store,
                    offered_qos_profiles=[rosbags_qos(q)],
                )
                self.counts[name] = 0
            provisional_metadata(self.writer, out)
            storage = self.writer.storage
            if hasattr(storage, "bio"):
                storage.bio.flush()  # the MCAP magic and header are on disk from the start
            if not (hasattr(storage, "close_chunk") and hasattr(storage, "bio")):
                self.get_logger().warning(
                    "this rosbags MCAP writer cannot be flushed: a SIGKILL loses the open chunk"
                )
                flush = (0.0, 0)
            else:
                flush = (flush_interval_, flush_messages_)
            self.flush_interval, self.flush_messages = flush
            self.unflushed = 0  # messages in the open chunk
            self.flushes = 0
            self.last_flush = time.monotonic()
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            if self.flush_interval > 0:  # an idle graph still gets its last messages out
                self.create_timer(self.flush_interval, self._flush_if_due, clock=steady)
            # Subscribe to the plant's joint states last, once the others have publishers:
            # a plant waiting for its subscribers then knows the recorder is ready.
            order = [n for n in names if n != topics.JOINT_STATES] + (
                [topics.JOINT_STATES] if topics.JOINT_STATES in names else []
            )
            self.pending = list(order)
            self.display = topics.display_topics()
            self.t0 = time.monotonic()
            self._now = self.get_clock().handle.get_now  # cheaper than Clock.now()
            self._subscribe_ready()
            if self.pending:  # steady clock: /clock only starts once we are subscribed
                self.create_timer(0.02, self._subscribe_ready, clock=steady)
            self.get_logger().info(
                f"recording {len(names)} topics to {out}; flush every "
                f"{self.flush_interval * 1e3:g} ms or {self.flush_messages} messages"
            )

        def _subscribe_ready(self) -> None:
            late = time.monotonic() - self.t0 > self.wait
            while self.pending:
                name = self.pending[0]
                others_ready = (
                    name != topics.JOINT_STATES
                    or late
                    or all(self.count_publishers(n) > 0 for n in self.conns if n != name)
                )
                if not others_ready:
                    return
                if name in self.display:  # not a graph topic: rclpy's own subscription
                    cls, q = self.display[name]
                    self.create_subscription(
                        cls, name, lambda data, name=name: self._write(name, data), q, raw=True
                    )
                    self.pending.pop(0)
                    continue
                subscription(
                    self,
                    name,
                    lambda data, name=name: self._write(name, data),
                    raw=True,
                    depth=max(topics.TOPIC_QOS[name].depth, 1000),
                )
                self.pending.pop(0)

        def _read_parameters(self) -> tuple:
            """(output, topics, wait, flush interval, flush messages) from the parameters."""
            out = declare(self, "output", "", "bag directory to create (required)")
            names = self.declare_parameter(
                "topics",
                [""],
                ParameterDescriptor(description="topics to record ([''] or []: every graph topic)"),
            ).value
            wait_ = declare(
                self, "wait", 10.0, "s to wait for publishers before joint states", 0.0, 3600.0
            )
            interval = declare(
                self,
                "flush_interval",
                FLUSH_INTERVAL,
                "wall s between flushes (0: off)",
                0.0,
                3600.0,
            )
            count = declare(
                self,
                "flush_messages",
                FLUSH_MESSAGES,
                "messages between flushes (0: off)",
                0,
                10**9,
            )
            if not out:
                raise ParameterError("parameter 'output' (the bag directory) is required")
            if Path(out).exists():
                raise ParameterError(
                    f"parameter 'output': '{out}' exists already; the recorder only creates new bags"
                )
            return Path(out), [t for t in names if t], wait_, interval, count

        def _write(self, name: str, data: bytes) -> None:
            self.writer.write(self.conns[name], self._now().nanoseconds, data)
            self.counts[name] += 1
            self.unflushed += 1
            if 0 < self.flush_messages <= self.unflushed:
                self.flush()
            elif self.flush_interval > 0:
                self._flush_if_due()

        def _flush_if_due(self) -> None:
            if time.monotonic() - self.last_flush >= self.flush_interval:
                self.flush()

        def flush(self) -> None:
            """Close the open MCAP chunk and hand the file's bytes to the OS.

            After this a SIGKILL loses nothing written so far (the page cache survives the
            process; only a crash of the machine would need an fsync).
            """
            self.last_flush = time.monotonic()
            storage = self.writer.storage
            if self.unflushed == 0 or storage is None:
                return
            storage.close_chunk()
            storage.bio.flush()
            self.unflushed = 0
            self.flushes += 1

        def close(self) -> None:
            """Finish the bag (metadata and MCAP summary)."""
            self.writer.close()
            total = sum(self.counts.values())
            print(f"prr_bag: {total} messages in {self.output}", flush=True)

    return Recorder


def RecorderNode(**kwargs):
    """The recorder as a composable node, ``prr_bag.bag:RecorderNode``.

    Parameters ``output`` (required), ``topics``, ``wait``, ``flush_interval`` and
    ``flush_messages`` as the options of ``prr_bag record``. In ``prr_container`` it gets
    the container's topics by intra-process delivery, from the first sample on.
    """
    return make_recorder(None, None, 10.0)(**kwargs)


def record(args) -> int:
    """``prr_bag record``: exit 1 with one line on stderr if it cannot start."""
    from prr_runtime.node_tools import run_node

    out = Path(args.output or f"bags/run_{time.strftime('%Y%m%d_%H%M%S')}")
    from prr_msgs_py import topics

    known = _known_topics()
    unknown = [t for t in args.topics if (topics.graph_name(t) or t) not in known]
    problem = None
    if unknown:
        problem = f"unknown topics {unknown}; known: {sorted(known)}"
    elif out.exists():
        problem = f"output '{out}' exists already; the recorder only creates new bags"
    if problem is not None:
        print(f"prr_bag: {problem}", file=sys.stderr)
        return 1
    cls = make_recorder(
        out, args.topics or None, args.wait, args.flush_interval, args.flush_messages
    )
    return run_node(cls, spin=spin_then_drain, args=[sys.argv[0], *args.ros_args])


DRAIN_S = 2.0
"""Wall s at most that a stopping recorder keeps taking what DDS had delivered."""


def spin_then_drain(node, stop_now: bool = False) -> None:
    """Spin the recorder until SIGINT or SIGTERM, then take what is still queued.

    The signals only end the spin (:func:`prr_runtime.node_tools.take_signals`); the
    context and the subscriptions stay up. Whatever DDS had delivered but the recorder had
    not yet taken (a second of samples when the host starves it) is then taken until a turn
    of 50 ms brings nothing (at most ``DRAIN_S``), and the bag is closed after that. A
    second signal while it drains or closes changes nothing: the bag is finished either way
    (SIGKILL still stops it). ``stop_now``: drain at once, as after a signal (a test).
    """
    from prr_runtime.node_tools import make_executor, ok

    ex = make_executor(node.context)
    ex.add_node(node)
    try:
        while not stop_now and ok(node.context):
            ex.spin_once(timeout_sec=0.1)
        end = time.monotonic() + DRAIN_S
        while node.context.ok() and time.monotonic() < end:
            before, t = sum(node.counts.values()), time.monotonic()
            ex.spin_once(timeout_sec=0.05)  # returns after one callback, or the timeout
            if sum(node.counts.values()) == before and time.monotonic() - t >= 0.04:
                break  # a whole turn without a message (not a timer's early return)
    finally:
        ex.remove_node(node)
        ex.shutdown()


# ---------------------------------------------------------------------------- repair
MCAP_MAGIC = b"\x89MCAP0\r\n"
_OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 0x02, 0x03, 0x04, 0x05, 0x06


@dataclasses.dataclass
class McapScan:
    """What a record-by-record read of an MCAP file found (see :func:`scan_mcap`)."""

    path: Path
    size: int = 0
    schemas: dict[int, tuple[str, str, str]] = dataclasses.field(default_factory=dict)
    """schema id -> (type name, encoding, definition)."""
    channels: dict[int, tuple[int, str, str, bytes]] = dataclasses.field(default_factory=dict)
    """channel id -> (schema id, topic, message encoding, metadata map bytes)."""
    counts: dict[int, int] = dataclasses.field(default_factory=dict)
    """channel id -> complete messages."""
    chunks: int = 0
    valid_bytes: int = 0
    """Offset just after the last complete record."""
    closed: bool = False
    """The footer is there: the writer closed the file."""
    stopped: str = ""
    """Why the read stopped before the end of the file ('' if it did not)."""

    @property
    def messages(self) -> int:
        """Complete messages of all channels."""
        return sum(self.counts.values())

    def topic(self, cid: int) -> tuple[str, str]:
        """(topic, message type) of a channel."""
        schema_id, topic, _, _ = self.channels[cid]
        return topic, self.schemas.get(schema_id, ("", "", ""))[0]


def _string(buf: bytes, pos: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", buf, pos)
    return buf[pos + 4 : pos + 4 + n].decode(), pos + 4 + n


def _records(buf: bytes, scan: McapScan) -> Iterator[tuple[int, int, bytes]]:
    """Schemas and channels into ``scan``; yields (channel id, log time, data) of messages."""
    pos, end = 0, len(buf)
    while pos + 9 <= end:
        op, n = buf[pos], struct.unpack_from("<Q", buf, pos + 1)[0]
        body = buf[pos + 9 : pos + 9 + n]
        if len(body) != n:
            raise ValueError(f"record at {pos} cut short")
        pos += 9 + n
        if op == _OP_SCHEMA:
            (sid,) = struct.unpack_from("<H", body)
            name, p = _string(body, 2)
            enc, p = _string(body, p)
            data, _ = _string(body, p)
            scan.schemas[sid] = (name, enc, data)
        elif op == _OP_CHANNEL:
            cid, sid = struct.unpack_from("<HH", body)
            topic, p = _string(body, 4)
            enc, p = _string(body, p)
            (m,) = struct.unpack_from("<I", body, p)
            scan.channels[cid] = (sid, topic, enc, body[p + 4 : p + 4 + m])
        elif op == _OP_MESSAGE:
            cid, _, log_time = struct.unpack_from("<HIQ", body)
            yield cid, log_time, body[22:]


def scan_mcap(path: str | Path, scan: McapScan | None = None) -> Iterator[tuple[int, int, bytes]]:
    """Read an MCAP file record by record, as far as it is complete; yield its messages.

    Yields ``(channel id, log time ns, raw data)`` in file order and fills ``scan`` (schemas,
    channels, counts, where and why it stopped). Tolerates a file cut anywhere, as a killed
    recorder leaves it: it stops at the first record that does not fit into the file or a
    chunk that fails its size or CRC check, and never needs the summary or the footer.
    """
    from rosbags.rosbag2.errors import ReaderError
    from rosbags.rosbag2.storage_mcap import decompress

    scan = scan if scan is not None else McapScan(Path(path))
    scan.path = Path(path)
    with open(path, "rb") as f:
        f.seek(0, 2)
        scan.size = f.tell()
        f.seek(0)
        if f.read(8) != MCAP_MAGIC:
            scan.stopped = "not an MCAP file (bad magic)"
            return
        scan.valid_bytes = 8
        while True:
            head = f.read(9)
            if not head:
                return
            if len(head) < 9:
                scan.stopped = f"record header cut at byte {scan.valid_bytes}"
                return
            op, n = head[0], struct.unpack_from("<Q", head, 1)[0]
            if scan.valid_bytes + 9 + n > scan.size:
                scan.stopped = f"record of {n} bytes at byte {scan.valid_bytes} cut short"
                return
            body = f.read(n)
            if op == _OP_CHUNK:
                try:
                    size, crc = struct.unpack_from("<QI", body, 16)
                    comp, p = _string(body, 28)
                    (m,) = struct.unpack_from("<Q", body, p)
                    inner = decompress(body[p + 8 : p + 8 + m], comp, size, crc)
                    msgs = list(_records(inner, scan))
                except (ReaderError, ValueError, struct.error) as exc:
                    scan.stopped = f"chunk at byte {scan.valid_bytes} unreadable: {exc}"
                    return
                scan.chunks += 1
            elif op == _OP_FOOTER:
                scan.closed = True
                scan.valid_bytes += 9 + n
                if f.read(8) == MCAP_MAGIC:
                    scan.valid_bytes += 8
                return
            else:
                try:
                    msgs = list(_records(head + body, scan))
                except (ValueError, struct.error) as exc:
                    scan.stopped = f"record at byte {scan.valid_bytes} unreadable: {exc}"
                    return
            scan.valid_bytes += 9 + n
            for cid, t, data in msgs:
                scan.counts[cid] = scan.counts.get(cid, 0) + 1
                yield cid, t, data


def _channel_qos(metadata: bytes) -> list:
    """The offered QoS profiles in a channel's metadata map (rosbags' own parser)."""
    from rosbags.rosbag2.metadata import parse_qos

    pos = 0
    while pos < len(metadata):
        key, pos = _string(metadata, pos)
        value, pos = _string(metadata, pos)
        if key == "offered_qos_profiles":
            return parse_qos(value)
    return []


def _metadata_topics(bag: Path) -> list[tuple[str, str, list]]:
    """(topic, type, QoS) of the bag's metadata.yaml, e.g. the provisional one; [] if none."""
    import yaml
    from rosbags.rosbag2.metadata import parse_qos

    try:
        meta = yaml.safe_load((bag / "metadata.yaml").read_text(encoding="utf-8"))
        entries = meta["rosbag2_bagfile_information"]["topics_with_message_count"]
        return [
            (
                t["topic_metadata"]["name"],
                t["topic_metadata"]["type"],
                parse_qos(t["topic_metadata"].get("offered_qos_profiles") or []),
            )
            for t in entries
        ]
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return []


def is_closed(bag: str | Path) -> bool:
    """True if rosbags reads the bag as it is (closed cleanly, or recovered)."""
    from rosbags.rosbag2 import Reader

    try:
        with Reader(bag):
            return True
    except Exception:  # rosbags raises several types for a truncated or absent file
        return False


def recover(bag: str | Path, output: str | Path | None = None) -> McapScan:
    """Rewrite a bag whose recorder was killed as a complete, indexed bag.

    Copies every complete message (in file order, with its log time), the topics with
    their types and QoS (from the MCAP channels, and from the provisional metadata.yaml
    for topics that had no message yet) into a new bag written by rosbags. Without
    ``output`` the bag is repaired in place and the damaged file is kept beside it as
    ``<name>.mcap.damaged``. Returns what the read of the damaged file found.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    bag = Path(bag)
    src = mcap_path(bag)
    final = Path(output) if output is not None else bag
    if output is not None and final.exists():
        raise FileExistsError(f"output '{final}' exists already")
    tmp_root = final.parent / f".{final.name}.recovering"
    if tmp_root.exists():
        shutil.rmtree(tmp_root)
    tmp_root.mkdir(parents=True)
    target = tmp_root / final.name
    from tqdm import tqdm

    store = typestore()
    scan = McapScan(src)
    conns: dict[int, object] = {}
    with (
        Writer(target, version=WRITER_VERSION, storage_plugin=StoragePlugin.MCAP) as w,
        tqdm(desc=f"recover {final.name}", unit="msg", disable=None) as bar,
    ):

        def connection(topic: str, msgtype: str, qos: list):
            return w.add_connection(topic, msgtype, typestore=store, offered_qos_profiles=qos)

        for cid, t, data in scan_mcap(src, scan):
            if cid not in conns:
                topic, msgtype = scan.topic(cid)
                conns[cid] = connection(topic, msgtype, _channel_qos(scan.channels[cid][3]))
            w.write(conns[cid], t, data)
            bar.update()
        seen = {scan.topic(cid)[0] for cid in conns}
        for topic, msgtype, qos in _metadata_topics(bag):
            if topic not in seen:
                connection(topic, msgtype, qos)
    if output is None:
        src.rename(src.with_name(src.name + ".damaged"))
        for f in target.iterdir():
            f.replace(bag / f.name)
    else:
        target.rename(final)
    shutil.rmtree(tmp_root)
    return scan


def recover_cmd(args) -> int:
    """``prr_bag recover``."""
    bag = Path(args.bag)
    if is_closed(bag):
        print(f"prr_bag: {bag} is complete, nothing to recover")
        return 0
    try:
        scan = recover(bag, args.output)
    except (FileNotFoundError, FileExistsError) as exc:
        print(f"prr_bag: {exc}", file=sys.stderr)
        return 1
    lost = scan.size - scan.valid_bytes
    print(
        f"prr_bag: recovered {scan.messages} messages in {scan.chunks} chunks into "
        f"{args.output or bag}; {lost} bytes at the end were incomplete"
        + (f" ({scan.stopped})" if scan.stopped else "")
    )
    return 0


# ---------------------------------------------------------------------------- read
def read_bag(
    path: str | Path, names: list[str] | None = None, namespace: str = "/"
) -> dict[str, list]:
    """Deserialised messages per topic: {topic: [(bag time ns, msg), ...]}, keyed by the
    graph's names (``topics.JOINT_STATES``) for the graph's topics recorded in
    ``namespace``, by the recorded name for the others."""
    from rosbags.rosbag2 import Reader

    from prr_msgs_py import topics

    store = typestore()
    out: dict[str, list] = {}
    with Reader(path) as reader:
        key = {
            c.topic: topics.graph_name(c.topic, namespace) or c.topic for c in reader.connections
        }
        conns = [c for c in reader.connections if names is None or key[c.topic] in names]
        for conn, t, raw in reader.messages(connections=conns):
            out.setdefault(key[conn.topic], []).append(
                (t, store.deserialize_cdr(raw, conn.msgtype))
            )
    return out


def info(args) -> int:
    """``prr_bag info``; a bag whose recorder was killed is read record by record."""
    import yaml
    from rosbags.rosbag2 import Reader

    if not is_closed(args.bag):
        return info_unclosed(Path(args.bag))
    with Reader(args.bag) as reader:
        dur = reader.duration * 1e-9
        print(f"bag:      {args.bag}")
        meta = yaml.safe_load((Path(args.bag) / "metadata.yaml").read_text())[
            "rosbag2_bagfile_information"
        ]
        print(f"storage:  {meta['storage_identifier']}, rosbag2 version {meta['version']}")
        print(f"duration: {dur:.3f} s, {reader.message_count} messages")
        print(f"{'topic':44s} {'type':42s} {'count':>7s} {'rate Hz':>8s}")
        for c in sorted(reader.connections, key=lambda c: c.topic):
            rate = c.msgcount / dur if dur > 0 else 0.0
            print(f"{c.topic:44s} {c.msgtype:42s} {c.msgcount:7d} {rate:8.1f}")
    return 0


def info_unclosed(bag: Path) -> int:
    """``prr_bag info`` of a bag that was not closed: what its complete records hold."""
    try:
        src = mcap_path(bag)
    except FileNotFoundError as exc:
        print(f"prr_bag: {exc}", file=sys.stderr)
        return 1
    scan = McapScan(src)
    t0, t1 = None, None
    for _, t, _ in scan_mcap(src, scan):
        t0 = t if t0 is None else min(t0, t)
        t1 = t if t1 is None else max(t1, t)
    dur = 0.0 if t0 is None else (t1 - t0) * 1e-9
    print(f"bag:      {bag}")
    print(
        f"storage:  mcap, NOT CLOSED (recorder killed?): {scan.messages} complete messages "
        f"in {scan.chunks} chunks, {scan.size - scan.valid_bytes} bytes incomplete at the end"
    )
    print(f"          `prr_bag recover {bag}` rewrites it as a complete bag")
    print(f"duration: {dur:.3f} s, {scan.messages} messages")
    print(f"{'topic':44s} {'type':42s} {'count':>7s} {'rate Hz':>8s}")
    for cid in sorted(scan.channels, key=lambda c: scan.topic(c)[0]):
        topic, msgtype = scan.topic(cid)
        n = scan.counts.get(cid, 0)
        print(f"{topic:44s} {msgtype:42s} {n:7d} {n / dur if dur > 0 else 0.0:8.1f}")
    return 0


def series(path: str | Path) -> dict:
    """The plotted signals of a bag, as arrays over the header stamps (s)."""
    from prr_msgs_py import convert, topics

    msgs = read_bag(
        path,
        [
            topics.GT_CONTACT_WRENCH,
            topics.EST_EXTERNAL_WRENCH,
            topics.EST_PLATFORM_POSE,
            topics.GT_PLATFORM_POSE,
            topics.DESIRED_TRAJECTORY,
            topics.PLANNER_EVENTS,
        ],
    )

    def stamp(m):
        return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9

    out = {}
    w = msgs.get(topics.GT_CONTACT_WRENCH, [])
    out["t_f"] = np.array([stamp(m) for _, m in w])
    out["f"] = np.array([np.hypot(m.wrench.force.x, m.wrench.force.y) for _, m in w])
    e = msgs.get(topics.EST_EXTERNAL_WRENCH, [])
    out["t_F"] = np.array([stamp(m) for _, m in e])
    out["F"] = np.array(
        [[m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z] for _, m in e]
    ).reshape(-1, 3)
    for key, topic in (("x_est", topics.EST_PLATFORM_POSE), ("x_true", topics.GT_PLATFORM_POSE)):
        p = msgs.get(topic, [])
        out["t_" + key] = np.array([stamp(m) for _, m in p])
        out[key] = np.array(
            [
                [
                    m.pose.position.x,
                    m.pose.position.y,
                    2 * np.arctan2(m.pose.orientation.z, m.pose.orientation.w),
                ]
                for _, m in p
            ]
        ).reshape(-1, 3)
    d = msgs.get(topics.DESIRED_TRAJECTORY, [])
    out["t_mode"] = np.array([stamp(m) for _, m in d])
    out["mode"] = np.array([float(m.mode) for _, m in d])
    out["events"] = [
        (stamp(m), convert.event_from_msg(m).kind) for _, m in msgs.get(topics.PLANNER_EVENTS, [])
    ]
    return out


def plot(args) -> int:
    """``prr_bag plot``: contact force, F^_ext, pose and mode with the contact markers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from prr_fts.fts import evaluate

    s = series(args.bag)
    contacts = evaluate(s["t_f"], s["f"], s["events"]) if len(s["t_f"]) else []
    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True, dpi=110)
    ax[0].plot(s["t_f"], s["f"], "k", label="contact force f_C (sensor)")
    ax[0].set_ylabel("N")
    for i, lab in enumerate(("F^_x (N)", "F^_y (N)", "M^_z (N m)")):
        ax[1].plot(s["t_F"], s["F"][:, i] if len(s["F"]) else [], label=lab)
    ax[1].set_ylabel("F^_ext")
    for i, lab in enumerate(("x", "y")):
        ax[2].plot(
            s["t_x_true"], s["x_true"][:, i] if len(s["x_true"]) else [], label=f"{lab} true"
        )
        ax[2].plot(
            s["t_x_est"],
            s["x_est"][:, i] if len(s["x_est"]) else [],
            "--",
            label=f"{lab} estimated",
        )
    ax[2].set_ylabel("m")
    ax[3].step(s["t_mode"], s["mode"], where="post", label="mode (0 normal, 1 reduced, 2 zero-g)")
    ax[3].set_ylabel("mode")
    ax[3].set_xlabel("simulated time (s)")
    for c in contacts:
        for a in ax:
            if c.detection is not None:
                a.axvline(c.detection, color="b", lw=0.8)
            if c.end is not None:
                a.axvline(c.end, color="g", lw=0.8)
        ax[0].plot([c.peak_time], [c.peak_force], "rv")
    for a in ax:
        a.legend(loc="upper left", fontsize=7)
        a.grid(alpha=0.3)
    title = "blue: detection, green: contact end"
    if contacts:
        c = contacts[0]
        title += f"; peak {c.peak_force:.1f} N"
        if c.duration is not None:
            title += f", contact {c.duration * 1e3:.0f} ms"
    ax[0].set_title(title)
    fig.tight_layout()
    out = Path(args.output or Path(args.bag) / "plot.png")
    fig.savefig(out)
    print(f"wrote {out}")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad command line in one line (exit 2)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _positive_or_zero(kind):
    def parse(text: str):
        value = kind(text)
        if not value >= 0:
            raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
        return value

    parse.__name__ = kind.__name__
    return parse


def main(argv=None) -> int:
    """Entry point of ``prr_bag`` (``ros2 run prr_bag prr_bag``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args: list[str] = []
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i:]
    ap = _Parser(
        prog="prr_bag", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=_Parser)
    r = sub.add_parser("record", help="record topics into a new bag")
    r.add_argument("-o", "--output", help="bag directory (must not exist)")
    r.add_argument(
        "--wait",
        type=_positive_or_zero(float),
        default=10.0,
        help="s to wait for publishers before joint states",
    )
    r.add_argument(
        "--flush-interval",
        type=_positive_or_zero(float),
        default=FLUSH_INTERVAL,
        help=f"wall s between flushes, the most a SIGKILL loses (0: off; default {FLUSH_INTERVAL})",
    )
    r.add_argument(
        "--flush-messages",
        type=_positive_or_zero(int),
        default=FLUSH_MESSAGES,
        help=f"messages between flushes (0: off; default {FLUSH_MESSAGES})",
    )
    r.add_argument("topics", nargs="*", help="topics (default: all graph topics)")
    i = sub.add_parser("info", help="summary of a bag (also of one that was not closed)")
    i.add_argument("bag")
    v = sub.add_parser("recover", help="complete a bag whose recorder was killed")
    v.add_argument("bag")
    v.add_argument("-o", "--output", help="write the repaired bag here (default: in place)")
    p = sub.add_parser("plot", help="plot a bag to PNG")
    p.add_argument("bag")
    p.add_argument("-o", "--output")
    n = sub.add_parser("animate", help="animate a bag to GIF (or MP4 with ffmpeg)")
    n.add_argument("bag")
    n.add_argument("-o", "--output", help="a .gif or .mp4 file (default: BAG/animation.gif)")
    n.add_argument("--scenario", help="the run's scenario (name or YAML), to draw its partner")
    n.add_argument("--fps", type=float, default=None, help="frames per wall s")
    n.add_argument("--speed", type=float, default=None, help="simulated s per wall s")
    n.add_argument("--max-frames", type=int, default=None)
    n.add_argument("--start", type=float, default=None, help="first simulated s animated")
    n.add_argument("--end", type=float, default=None, help="last simulated s animated")
    y = sub.add_parser("play", help="replay a bag into another domain or under a prefix")
    y.add_argument("bag")
    y.add_argument(
        "--domain", type=int, default=None, help="ROS domain id (default: ROS_DOMAIN_ID)"
    )
    y.add_argument("--prefix", default="", help="prepended to every topic, e.g. /replay")
    y.add_argument("--rate", type=float, default=1.0, help="bag s per wall s")
    y.add_argument("--force", action="store_true", help="play into a domain with a live graph")
    y.add_argument(
        "--wait",
        type=_positive_or_zero(float),
        default=None,
        help="s to wait for a subscriber (default: bag_play.DISCOVERY)",
    )
    y.add_argument("--topics", nargs="+", default=None, help="topics (default: all in the bag)")
    a = ap.parse_args(argv)
    a.ros_args = ros_args
    cmds = {"record": record, "info": info, "recover": recover_cmd, "plot": plot}
    return {**cmds, "animate": animate_cmd, "play": play_cmd}[a.cmd](a)


def play_cmd(args) -> int:
    """``prr_bag play``: :func:`prr_bag.bag_play.play`; exit 2 when refused."""
    from prr_bag import bag_play

    try:
        wait = bag_play.DISCOVERY if args.wait is None else args.wait
        n = bag_play.play(
            args.bag, args.domain, args.prefix, args.rate, args.force, args.topics, wait
        )
    except bag_play.RefusedError as exc:
        print(f"prr_bag: refused: {exc}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f"prr_bag: {exc}", file=sys.stderr)
        return 1
    print(f"prr_bag: played {n} messages from {args.bag}", flush=True)
    return 0


def animate_cmd(args) -> int:
    """``prr_bag animate``: :func:`prr_bag.animate.animate`."""
    from prr_bag import animate

    out = Path(args.output or Path(args.bag) / "animation.gif")
    given = {"fps": args.fps, "speed": args.speed, "max_frames": args.max_frames}
    try:
        n = animate.animate(
            args.bag,
            out,
            args.scenario,
            window=(args.start, args.end),
            **{k: v for k, v in given.items() if v is not None},
        )
    except (RuntimeError, ValueError) as exc:
        print(f"prr_bag: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {out} ({n} frames, {out.stat().st_size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


def write_loop_bag(path, t, f, F, x_est, mode, events) -> Path:
    """A bag of an in-process run: contact force, F^_ext, estimated pose, mode, events.

    Same topics and types as the graph's, serialised with rosbags' Jazzy typestore and
    stamped with the simulated time of each sample.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    from prr_msgs_py import convert, topics

    store = typestore()
    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Vec, Wrench, WS = (
        T["geometry_msgs/msg/Vector3"],
        T["geometry_msgs/msg/Wrench"],
        T["geometry_msgs/msg/WrenchStamped"],
    )
    Point, Quat = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
    Pose, PS = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/PoseStamped"]
    Event = T["prr_msgs/msg/PlannerEvent"]
    path = Path(path)
    with Writer(path, version=WRITER_VERSION, storage_plugin=StoragePlugin.MCAP) as w:

        def conn(name):
            cls, q = topics.TOPIC_TYPES[name], topics.TOPIC_QOS[name]
            return w.add_connection(
                topics.resolve(name),
                msgtype_name(cls),
                typestore=store,
                offered_qos_profiles=[rosbags_qos(q)],
            )

        c_f, c_F, c_x, c_ev = (
            conn(n)
            for n in (
                topics.GT_CONTACT_WRENCH,
                topics.EST_EXTERNAL_WRENCH,
                topics.EST_PLATFORM_POSE,
                topics.PLANNER_EVENTS,
            )
        )
        c_mode = w.add_connection(
            "/prr/evaluation/controller_mode", "std_msgs/msg/Int32", typestore=store
        )
        Int32 = T["std_msgs/msg/Int32"]
        for i in range(len(t)):
            ns = round(float(t[i]) * 1e9)
            h = Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="fts")
            w.write(
                c_f,
                ns,
                store.serialize_cdr(
                    WS(
                        header=h,
                        wrench=Wrench(
                            force=Vec(x=float(f[i]), y=0.0, z=0.0), torque=Vec(x=0.0, y=0.0, z=0.0)
                        ),
                    ),
                    WS.__msgtype__,
                ),
            )
            h2 = Header(stamp=h.stamp, frame_id="platform_aligned")
            w.write(
                c_F,
                ns,
                store.serialize_cdr(
                    WS(
                        header=h2,
                        wrench=Wrench(
                            force=Vec(x=float(F[i, 0]), y=float(F[i, 1]), z=0.0),
                            torque=Vec(x=0.0, y=0.0, z=float(F[i, 2])),
                        ),
                    ),
                    WS.__msgtype__,
                ),
            )
            yaw = float(x_est[i, 2])
            pose = Pose(
                position=Point(x=float(x_est[i, 0]), y=float(x_est[i, 1]), z=0.0),
                orientation=Quat(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)),
            )
            w.write(
                c_x,
                ns,
                store.serialize_cdr(
                    PS(header=Header(stamp=h.stamp, frame_id="world"), pose=pose), PS.__msgtype__
                ),
            )
            w.write(c_mode, ns, store.serialize_cdr(Int32(data=int(mode[i])), Int32.__msgtype__))
        z3 = np.zeros(3)
        for te, kind in events:
            ns = round(te * 1e9)
            msg = Event(
                header=Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="world"),
                kind=convert.EVENT_KINDS[kind],
                detail="",
                has_target=False,
                target=z3,
                has_wrench=False,
                wrench=z3,
                ratio=0.0,
                chain=0,
                opening=0.0,
                step=0,
                waypoints=0,
            )
            w.write(c_ev, ns, store.serialize_cdr(msg, Event.__msgtype__))
    return path
