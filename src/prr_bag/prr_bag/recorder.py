"""The recorder node: every message of the chosen topics, as received, into one bag.

It writes the raw bytes each subscription received (no re-serialisation) into an MCAP bag
as rosbag2 Jazzy writes it: per topic the offered QoS profiles of the publishers it
discovered on the graph (``get_publishers_info_by_topic``) and the RIHS01 type hash.
Timestamps are the recorder's clock at reception (simulated time with use_sim_time);
messages carry their sample in the header.

SIGINT and SIGTERM close the bag (MCAP summary and ``metadata.yaml``). A SIGKILL cannot be
caught: rosbags keeps the open MCAP chunk in memory and writes the summary, the footer and
``metadata.yaml`` only at close. The recorder therefore closes its chunk and flushes the
file every ``flush_interval`` wall seconds or ``flush_messages`` messages, whichever comes
first, and keeps a provisional ``metadata.yaml`` (no counts) from the open on. A killed bag
then holds every message up to the last flush, and :func:`prr_bag.repair.recover` rewrites
it as a complete, indexed bag.

Like every prr node it reports on ``/diagnostics`` every wall second
(:func:`prr_runtime.node_tools.diagnostics`): the bag's path, the messages written (in all
and per topic), the bytes of their payloads, the flushes, the topics still waiting for a
publisher, and the writes that failed or came after the bag was closed (WARN with any).
"""

from __future__ import annotations

import time
from pathlib import Path

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rosbags.rosbag2 import WriterError

from prr_bag.typestore import msgtype_name, rosbags_qos, typestore
from prr_bag.writer import BagWriter, provisional_metadata
from prr_msgs_py import topics
from prr_runtime.node_tools import (
    FaultCounter,
    ParameterError,
    declare,
    diagnostics,
    subscription,
)

DIAGNOSTICS_TASK = "prr_bag/recorder"
"""The task part of the recorder's /diagnostics status name
(:func:`prr_runtime.node_tools.status_name`)."""
FLUSH_INTERVAL = 0.1
"""Wall s between chunk flushes while recording: what a SIGKILL can lose at most."""
FLUSH_MESSAGES = 1000
"""Messages after which the recorder flushes its chunk even before ``FLUSH_INTERVAL``."""
WAIT = 10.0
"""Wall s the recorder waits for the other topics' publishers before the joint states."""
DRAIN_S = 2.0
"""Wall s at most that a stopping recorder keeps taking what DDS had delivered."""


def known_topics() -> dict[str, tuple[type, object]]:
    """``{topic: (type, QoS)}`` a recorder takes: the graph's, and the display topics."""
    graph = {t: (cls, topics.TOPIC_QOS[t]) for t, cls in topics.TOPIC_TYPES.items()}
    return {**graph, **topics.display_topics()}


class RecorderNode(Node):
    """Writes every message of the chosen topics, as received, into one bag.

    Composable (``prr_bag.recorder:RecorderNode``): without ``output`` it reads the
    parameters ``output`` (required), ``topics``, ``wait``, ``flush_interval`` and
    ``flush_messages``, the options of ``prr_bag record``. In ``prr_container`` it gets the
    container's topics by intra-process delivery, from the first sample on.
    ``flush_interval`` (wall s, 0: never by time) and ``flush_messages`` (0: never by count)
    bound what a SIGKILL loses: the messages received since the last flush.
    """

    NAME = "prr_bag_recorder"
    """The node's name."""

    def __init__(
        self,
        output: Path | None = None,
        topic_names: list[str] | None = None,
        wait: float = WAIT,
        flush_interval: float = FLUSH_INTERVAL,
        flush_messages: int = FLUSH_MESSAGES,
        **kwargs,
    ):
        try:
            super().__init__(self.NAME, **kwargs)
        except ParameterException as exc:  # e.g. -p use_sim_time:=maybe
            raise ParameterError(f"ROS argument: {exc}") from exc
        cfg = (output, topic_names, wait, flush_interval, flush_messages)
        if output is None:
            cfg = self._read_parameters()
        out, names, self.wait, flush_interval, flush_messages = cfg
        self.output = Path(out)
        names = [  # graph names; a name given absolute or relative, in our namespace
            topics.graph_name(self.resolve_topic_name(t, only_expand=True), self.get_namespace())
            or t
            for t in names or topics.RECORDED
        ]
        known = known_topics()
        unknown = [t for t in names if t not in known]
        if unknown:
            raise ParameterError(f"unknown topics {unknown}; known: {sorted(known)}")
        self.writer = BagWriter(self.output)
        try:
            self.writer.open()
        except (WriterError, OSError) as exc:
            raise ParameterError(f"output '{out}': cannot create the bag: {exc}") from exc
        self.faults = FaultCounter(self.get_logger())
        self.store = typestore()
        self.types = {name: msgtype_name(known[name][0]) for name in names}
        self.counts: dict[str, int] = dict.fromkeys(names, 0)
        self.bytes = 0  # payload bytes (serialized messages) written
        self.failed_writes = 0  # the writer refused a message (it is not in the bag)
        self.dropped = 0  # messages taken after the bag was closed
        self.closed = False
        self.conns: dict[str, object] = {}
        self._entries = {
            name: {
                "name": self.resolve_topic_name(name),
                "type": msgtype,
                "serialization_format": "cdr",
                "offered_qos_profiles": [],
                "type_description_hash": self.store.hash_rihs01(msgtype),
            }
            for name, msgtype in self.types.items()
        }
        self._write_provisional()
        storage = self.writer.storage
        if hasattr(storage, "bio"):
            storage.bio.flush()  # the MCAP magic and header are on disk from the start
        if not (hasattr(storage, "close_chunk") and hasattr(storage, "bio")):
            self.get_logger().warning(
                "this rosbags MCAP writer cannot be flushed: a SIGKILL loses the open chunk"
            )
            flush_interval, flush_messages = 0.0, 0
        self.flush_interval, self.flush_messages = flush_interval, flush_messages
        self.unflushed = 0  # messages in the open chunk
        self.flushes = 0
        self.last_flush = time.monotonic()
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.flush_interval > 0:  # an idle graph still gets its last messages out
            self.create_timer(self.flush_interval, self._flush_if_due, clock=steady)
        # Subscribe to the plant's joint states last, once the others have publishers:
        # a plant waiting for its subscribers then knows the recorder is ready.
        self.pending = [n for n in names if n != topics.JOINT_STATES] + (
            [topics.JOINT_STATES] if topics.JOINT_STATES in names else []
        )
        self.display = topics.display_topics()
        self.t0 = time.monotonic()
        self._now = self.get_clock().handle.get_now  # cheaper than Clock.now()
        self._subscribe_ready()
        diagnostics(self, DIAGNOSTICS_TASK, self.faults, self.diagnostic_values)
        if self.pending:  # steady clock: /clock only starts once we are subscribed
            self.create_timer(0.02, self._subscribe_ready, clock=steady)
        self.get_logger().info(
            f"recording {len(names)} topics to {self.output}; flush every "
            f"{self.flush_interval * 1e3:g} ms or {self.flush_messages} messages"
        )

    def _read_parameters(self) -> tuple:
        """(output, topics, wait, flush interval, flush messages) from the parameters."""
        out = declare(self, "output", "", "bag directory to create (required)")
        names = self.declare_parameter(
            "topics",
            [""],
            ParameterDescriptor(description="topics to record ([''] or []: every graph topic)"),
        ).value
        wait = declare(
            self, "wait", WAIT, "s to wait for publishers before joint states", 0.0, 3600.0
        )
        interval = declare(
            self, "flush_interval", FLUSH_INTERVAL, "wall s between flushes (0: off)", 0.0, 3600.0
        )
        count = declare(
            self, "flush_messages", FLUSH_MESSAGES, "messages between flushes (0: off)", 0, 10**9
        )
        if not out:
            raise ParameterError("parameter 'output' (the bag directory) is required")
        if Path(out).exists():
            raise ParameterError(
                f"parameter 'output': '{out}' exists already; the recorder only creates new bags"
            )
        return Path(out), [t for t in names if t], wait, interval, count

    def _subscribe_ready(self) -> None:
        late = time.monotonic() - self.t0 > self.wait
        while self.pending:
            name = self.pending[0]
            others_ready = (
                name != topics.JOINT_STATES
                or late
                or all(self.count_publishers(n) > 0 for n in self.types if n != name)
            )
            if not others_ready:
                return
            if name in self.display:  # not a graph topic: rclpy's own subscription
                cls, q = self.display[name]
                self.create_subscription(
                    cls, name, lambda data, name=name: self._write(name, data), q, raw=True
                )
            else:
                subscription(
                    self,
                    name,
                    lambda data, name=name: self._write(name, data),
                    raw=True,
                    depth=max(topics.TOPIC_QOS[name].depth, 1000),
                )
            self.pending.pop(0)

    def offered_qos(self, name: str) -> list:
        """The QoS profiles the topic's publishers offer, as the graph reports them ([] once
        the context is shut down)."""
        try:
            infos = self.get_publishers_info_by_topic(name)
        except RuntimeError:  # rclpy's RCLError after the context's shutdown
            return []
        return [rosbags_qos(p.qos_profile) for p in infos]

    def _connection(self, name: str):
        """The bag's connection of a topic, made at its first message (or at close) with the
        publishers' offered QoS known by then."""
        from rosbags.rosbag2.metadata import dump_qos_v9

        qos = self.offered_qos(name)
        conn = self.writer.add_connection(  # the resolved name, as the graph sees it
            self.resolve_topic_name(name),
            self.types[name],
            typestore=self.store,
            offered_qos_profiles=qos,
        )
        self.conns[name] = conn
        self._entries[name]["offered_qos_profiles"] = dump_qos_v9(qos)
        self._entries[name]["type_description_hash"] = conn.digest
        self._write_provisional()
        return conn

    def _write_provisional(self) -> None:
        provisional_metadata(
            self.output, self.writer.storage.path.name, list(self._entries.values())
        )

    def diagnostic_values(self) -> dict:
        """The recorder's counters for /diagnostics: bag path, messages (in all and per
        resolved topic), payload bytes, flushes, unflushed messages, topics waiting for a
        publisher, failed writes and messages dropped after the close."""
        return {
            "bag": str(self.output),
            "messages": sum(self.counts.values()),
            "bytes": self.bytes,
            "failed_writes": self.failed_writes,
            "dropped": self.dropped,
            "flushes": self.flushes,
            "unflushed": self.unflushed,
            "topics_waiting": len(self.pending),
            **{f"messages {self.resolve_topic_name(t)}": n for t, n in self.counts.items()},
        }

    def _write(self, name: str, data: bytes) -> None:
        if self.closed:
            self.dropped += 1
            self.faults("message after the bag was closed, dropped", name)
            return
        try:
            conn = self.conns.get(name)
            if conn is None:
                conn = self._connection(name)
            self.writer.write(conn, self._now().nanoseconds, data)
        except (WriterError, OSError, ValueError) as exc:
            self.failed_writes += 1
            self.faults("bag write failed", f"{name}: {exc}")
            return
        self.counts[name] += 1
        self.bytes += len(data)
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
        """Finish the bag (metadata and MCAP summary); a topic without a message keeps the
        QoS of the publishers discovered by now."""
        for name in self.types:
            if name not in self.conns:
                self._connection(name)
        self.writer.close()
        self.closed = True
        total = sum(self.counts.values())
        print(f"prr_bag: {total} messages in {self.output}", flush=True)


def spin_then_drain(node: RecorderNode, stop_now: bool = False) -> None:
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
