"""Intra-process delivery between the nodes of one process, like rclcpp's intra-process comms.

rclpy has none: a message from one node to another node of the same process goes through
the DDS participant (a copy into the reader's history, an executor event, a take, a
Python dispatch; ``docs/bench`` measures it). In a process that enables a
:class:`Bus` (``prr_container`` does), a message published on a topic that has a
publisher in the process still goes to DDS for every other process (the recorder,
``ros2 topic echo``) and is queued for that process's subscribers of the topic. One
task of the executor drains the queue, first in first out, until it is empty
(messages published during the drain included), so:

- what the executor had already queued (the controller's copy of the joint state the
  observer is working on) runs first, as it would have with DDS: the command leaves
  before the estimation chain of the same sample runs;
- nothing else runs between a publish and its delivery except the deliveries queued
  before it.

Topics published elsewhere (the plant's joint states) stay DDS subscriptions.

What a subscriber gets is what its DDS subscription would have given it: the serialized
bytes (exactly as DDS sends them) for ``raw`` subscribers, else its own message object
deserialized from them; a publisher may change its message object right after publishing.

Every subscription stays a DDS reader as well, as rclcpp's intra-process subscriptions do:
``ros2 node info`` and ``ros2 topic info`` list it, and it receives what other processes
publish on its topic (a ``ros2 topic pub``, a stranger the node's source guard then names).
rclcpp keeps the DDS copy of a local message from arriving twice by the publisher GID in
its ``MessageInfo``; rclpy's ``MessageInfo`` carries no GID, so here the participant
ignores its own endpoints instead (Fast DDS's ``fastdds.ignore_local_endpoints``): one
rclpy context is one DDS participant, so a reader of the process never matches a writer of
the process, and a local message reaches a local subscriber once, through the bus.
:func:`ignore_local_endpoints` sets that up before ``rclpy.init``. Nodes of the process that
use sim time get the local ``/clock`` through the bus too (their time source's own reader
hears only other processes).

Where the participant cannot be set up so (another RMW, a profiles file of the user's
without the property), a subscription to a topic published in the process is no DDS reader
at all: it does not hear other processes there, and the bus says why once and names such
a second publisher once per topic (:meth:`Bus.check_publishers`).
"""

from __future__ import annotations

import collections
import dataclasses
import os
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message
from rclpy.time import Time

from prr_msgs_py import wire

_BUSES: dict[int, Bus] = {}

PROFILES_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"
"""Where Fast DDS 2 reads its default profiles, once, when the process makes its first
participant."""

IGNORE_LOCAL = "fastdds.ignore_local_endpoints"

PROFILES_XML = f"""<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="prr_container" is_default_profile="true">
    <rtps>
      <propertiesPolicy>
        <properties>
          <property><name>{IGNORE_LOCAL}</name><value>true</value></property>
        </properties>
      </propertiesPolicy>
    </rtps>
  </participant>
</profiles>
"""
"""The default participant profile of a container: its readers never match its writers."""

_local_ignored = ""  # the profiles file that makes this process's participants do so
_not_ignored = "ignore_local_endpoints() was not called before rclpy.init"  # or why not


def ignore_local_endpoints() -> str:
    """Make every DDS participant of this process ignore its own readers and writers.

    Call before the process's first ``rclpy.init`` (Fast DDS reads the profiles when it
    makes its first participant). Returns ``""`` when done, else why not (then the bus
    falls back to subscriptions that are no DDS readers on the topics it delivers).
    """
    global _local_ignored, _not_ignored
    rmw = os.environ.get("RMW_IMPLEMENTATION") or "rmw_fastrtps_cpp"
    if not rmw.startswith("rmw_fastrtps"):
        _not_ignored = f"{rmw} is not Fast DDS"
        return _not_ignored
    own = os.environ.get(PROFILES_ENV)
    if own:
        try:
            text = Path(own).read_text(encoding="utf-8")
        except OSError as exc:
            text = str(exc)
        if IGNORE_LOCAL not in text:
            _not_ignored = f"{PROFILES_ENV}={own} does not set {IGNORE_LOCAL}"
            return _not_ignored
    else:
        path = Path(tempfile.gettempdir()) / f"prr_fastdds_{os.getuid()}.xml"
        if not path.is_file() or path.read_text(encoding="utf-8") != PROFILES_XML:
            tmp = path.with_suffix(f".{os.getpid()}")
            tmp.write_text(PROFILES_XML, encoding="utf-8")
            tmp.replace(path)
        os.environ[PROFILES_ENV] = str(path)
    _local_ignored = os.environ[PROFILES_ENV]
    return ""


@dataclasses.dataclass
class _Sub:
    node: Node
    msg_type: type
    topic: str
    callback: Callable
    qos: QoSProfile
    raw: bool
    dds: object | None = None  # its rclpy Subscription (destroyed once local, as fallback)
    events: object | None = None  # its SubscriptionEventCallbacks
    on_local: Callable[[int], None] | None = None  # told the local publishers when linked

    def deliver(self, data: bytes) -> None:
        """The serialized message, as bytes or as a message object of its own."""
        self.callback(data if self.raw else deserialize_message(data, self.msg_type))


class LocalPublisher:
    """An rclpy Publisher that also calls the process's own subscribers of its topic."""

    def __init__(self, pub, bus: Bus, volatile: bool):
        self._pub = pub
        self._bus = bus
        self._volatile = volatile  # nobody to keep it for when no reader is matched
        self._subs: list[_Sub] = []  # the topic's local subscribers, once linked

    def publish(self, msg) -> None:
        """Publish to DDS (other processes), then queue for the process's subscribers.

        A message object is serialized once, for DDS and the local subscribers alike (they
        get the bytes, or their own message deserialized from them, as from DDS); nothing
        goes to DDS when no other process subscribes (volatile topics).
        """
        data = msg if isinstance(msg, bytes) else None
        if data is None and self._subs:  # a snapshot: the publisher may refill msg at once
            data = wire.serialize(msg)
        if not self._volatile or self._pub.get_subscription_count() > 0:
            self._pub.publish(msg if data is None else data)
        if self._subs:
            self._bus.post(self._subs, data)

    def get_subscription_count(self) -> int:
        """Subscribers in other processes (DDS) and in this one."""
        return self._pub.get_subscription_count() + len(self._subs)

    def __getattr__(self, name):  # topic_name, handle, ...
        return getattr(self._pub, name)


class Bus:
    """The intra-process wiring of one rclpy context: topic -> local publishers and
    subscribers, keyed by the fully qualified (resolved) topic name, so that nodes in
    different namespaces, or remapped, meet only where DDS would join them. Build the
    nodes, then :meth:`link`; later entities are wired at once."""

    def __init__(self, dds_readers: bool = False) -> None:
        self.dds_readers = dds_readers  # subscriptions stay DDS readers (local ones ignored)
        self.pubs: dict[str, list[LocalPublisher]] = {}
        self.subs: dict[str, list[_Sub]] = {}
        self.linked = False
        self._warned: set[str] = set()
        self._queue: collections.deque = collections.deque()
        self._wake: Callable[[], object] | None = None
        self._draining = False
        self._drainer: int | None = None  # the thread that drains (the executor's)
        self.delivered = 0

    def publisher(self, node: Node, msg_type: type, topic: str, qos: QoSProfile):
        """A :class:`LocalPublisher` on ``topic``."""
        volatile = qos.durability == DurabilityPolicy.VOLATILE
        rclpy_pub = node.create_publisher(msg_type, topic, qos)
        pub = LocalPublisher(rclpy_pub, self, volatile)
        key = rclpy_pub.topic_name  # resolved: the node's namespace and remaps applied
        self.pubs.setdefault(key, []).append(pub)
        if self.linked:
            self._wire(key)
        return pub

    def subscription(
        self,
        node: Node,
        msg_type: type,
        topic: str,
        callback,
        qos: QoSProfile,
        raw: bool,
        events=None,
        on_local: Callable[[int], None] | None = None,
    ) -> _Sub:
        """A subscriber of ``topic``: a DDS subscription (with the event callbacks
        ``events``), and once a publisher of the process appears, a local one too (the DDS
        one hears only other processes then; without :attr:`dds_readers` it is destroyed);
        then ``on_local(number of local publishers)``."""
        dds = node.create_subscription(
            msg_type, topic, callback, qos, raw=raw, event_callbacks=events
        )
        key = dds.topic_name  # resolved, as the publishers' keys
        sub = _Sub(node, msg_type, key, callback, qos, raw, events=events, on_local=on_local)
        sub.dds = dds
        self.subs.setdefault(key, []).append(sub)
        if self.linked:
            self._wire(key)
        return sub

    def link(self, nodes: list[Node] = ()) -> None:
        """Hand every topic with a publisher in the process to its local subscribers.

        ``nodes``: the process's nodes; with :attr:`dds_readers`, those on sim time get
        the local ``/clock`` through the bus (DDS gives their time source none).
        """
        from prr_msgs_py.topics import CLOCK, TOPIC_QOS, TOPIC_TYPES

        if self.dds_readers:
            for node in nodes:
                clock = node.get_clock()
                if getattr(clock, "ros_time_is_active", False):
                    key = node.resolve_topic_name(CLOCK)  # what its time source reads
                    sub = _Sub(
                        node,
                        TOPIC_TYPES[CLOCK],
                        key,
                        lambda msg, c=clock: c.set_ros_time_override(Time.from_msg(msg.clock)),
                        TOPIC_QOS[CLOCK],
                        raw=False,
                    )
                    self.subs.setdefault(key, []).append(sub)
        else:
            first = next(iter(nodes), None) or next(
                (s[0].node for s in self.subs.values() if s), None
            )
            if first is not None:
                first.get_logger().info(
                    "subscriptions to topics published in this process are not in DDS and do "
                    f"not hear other processes there: {_not_ignored}"
                )
        self.linked = True
        for topic in list(self.subs):
            self._wire(topic)

    def attach(self, executor) -> None:
        """Drain the queue in tasks of ``executor`` (the one spinning the nodes).

        A task, not a guard condition: rclpy 7.1's EventsExecutor refuses guard
        conditions; a task runs after the events already queued. ``create_task`` queues
        the task and wakes a waiting executor itself (the EventsExecutor's event queue, the
        stock executor's guard condition), from a callback or another thread alike.
        ``executor.wake()`` is not called: it means "entities changed", and the
        EventsExecutor answers it by re-reading every entity of every node.
        """

        def wake_up() -> None:
            executor.create_task(self.drain)

        self._wake = wake_up
        if self._queue:
            self._wake()

    def post(self, subs: list[_Sub], data: bytes) -> None:
        """Queue a serialized message for ``subs`` (wakes the executor unless a drain is due
        or running). From another thread than the executor's (the hardware bridge's
        reader) it always wakes it: a drain there may be ending as this thread appends."""
        idle = not self._queue and not self._draining
        for s in subs:
            self._queue.append((s, data))
        if self._wake is not None and (idle or threading.get_ident() != self._drainer):
            self._wake()

    def drain(self) -> None:
        """Deliver everything queued, in order, including what the deliveries publish."""
        q = self._queue
        self._drainer = threading.get_ident()
        self._draining = True
        try:
            while q:
                s, data = q.popleft()
                s.deliver(data)
                self.delivered += 1
        finally:
            self._draining = False
            if q:  # a callback raised: the rest goes at the next wake
                self._wake()

    def _wire(self, topic: str) -> None:
        pubs, subs = self.pubs.get(topic, []), self.subs.get(topic, [])
        if not pubs or not subs:
            return
        for s in subs:
            if not self.dds_readers and s.dds is not None:
                s.node.destroy_subscription(s.dds)
                s.dds = None
            if s.on_local is not None:
                s.on_local(len(pubs))
        for p in pubs:
            p._subs[:] = subs

    def local_topics(self) -> list[str]:
        """Topics delivered inside the process."""
        return sorted(t for t in self.pubs if self.subs.get(t))

    def check_publishers(self) -> list[str]:
        """Without :attr:`dds_readers`: topics delivered inside the process that another
        process also publishes on (their messages do not reach the local subscribers); says
        so once per topic. With them such messages arrive (``[]``)."""
        out = []
        if self.dds_readers:
            return out
        for topic in self.local_topics():
            node = self.subs[topic][0].node
            if node.count_publishers(topic) > len(self.pubs[topic]):
                out.append(topic)
                if topic not in self._warned:
                    self._warned.add(topic)
                    node.get_logger().warning(
                        f"another process publishes on {topic}: the nodes of this process "
                        "hear only their own publisher there (intra-process delivery)"
                    )
        return out


def enable(context) -> Bus:
    """Turn intra-process delivery on for the nodes of ``context`` (before building them).

    Its subscriptions stay DDS readers if :func:`ignore_local_endpoints` succeeded."""
    return _BUSES.setdefault(id(context), Bus(dds_readers=bool(_local_ignored)))


def bus_of(context) -> Bus | None:
    """The context's bus, or None when its nodes talk through DDS only."""
    return _BUSES.get(id(context)) if _BUSES else None


def disable(context) -> None:
    """Forget the context's bus (at shutdown)."""
    _BUSES.pop(id(context), None)
