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

Differences from separate processes, the same as rclcpp's:
- a subscriber in the process does not hear another process publishing on a topic that
  has a publisher in the process (each prr topic has one publisher; the bus says so
  once if a second one appears);
- those subscriptions are not DDS entities, so ``ros2 node info`` / ``ros2 topic info``
  do not list them.
"""

from __future__ import annotations

import collections
import dataclasses
from collections.abc import Callable

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message

from prr_msgs_py import wire

_BUSES: dict[int, Bus] = {}


@dataclasses.dataclass
class _Sub:
    node: Node
    msg_type: type
    topic: str
    callback: Callable
    qos: QoSProfile
    raw: bool
    dds: object | None = None  # the rclpy Subscription while the topic comes from DDS
    events: object | None = None  # its SubscriptionEventCallbacks
    on_local: Callable[[], None] | None = None  # called once it is delivered in the process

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
    subscribers. Build the nodes, then :meth:`link`; later entities are wired at once."""

    def __init__(self) -> None:
        self.pubs: dict[str, list[LocalPublisher]] = {}
        self.subs: dict[str, list[_Sub]] = {}
        self.linked = False
        self._warned: set[str] = set()
        self._queue: collections.deque = collections.deque()
        self._wake: Callable[[], object] | None = None
        self._draining = False
        self.delivered = 0

    def publisher(self, node: Node, msg_type: type, topic: str, qos: QoSProfile):
        """A :class:`LocalPublisher` on ``topic``."""
        volatile = qos.durability == DurabilityPolicy.VOLATILE
        pub = LocalPublisher(node.create_publisher(msg_type, topic, qos), self, volatile)
        self.pubs.setdefault(topic, []).append(pub)
        if self.linked:
            self._wire(topic)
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
        on_local: Callable[[], None] | None = None,
    ) -> _Sub:
        """A subscriber of ``topic``: a DDS subscription (with the event callbacks
        ``events``) until a local publisher appears; then ``on_local()``."""
        sub = _Sub(node, msg_type, topic, callback, qos, raw, events=events, on_local=on_local)
        sub.dds = node.create_subscription(
            msg_type, topic, callback, qos, raw=raw, event_callbacks=events
        )
        self.subs.setdefault(topic, []).append(sub)
        if self.linked:
            self._wire(topic)
        return sub

    def link(self) -> None:
        """Hand every topic with a publisher in the process to its local subscribers."""
        self.linked = True
        for topic in list(self.subs):
            self._wire(topic)

    def attach(self, executor) -> None:
        """Drain the queue in tasks of ``executor`` (the one spinning the nodes).

        A task, not a guard condition: rclpy 7.1's EventsExecutor refuses guard
        conditions; a task runs after the events already queued (14 us per wake). The
        executor is woken too: a task made inside a callback would wait for its next event
        (or the spin's timeout) otherwise.
        """
        wake = getattr(executor, "wake", None)

        def wake_up() -> None:
            executor.create_task(self.drain)
            if wake is not None:  # a task made in a callback waits for the next event else
                wake()

        self._wake = wake_up
        if self._queue:
            self._wake()

    def post(self, subs: list[_Sub], data: bytes) -> None:
        """Queue a serialized message for ``subs`` (wakes the executor unless a drain is due
        or running)."""
        if not self._queue and not self._draining and self._wake is not None:
            self._wake()
        for s in subs:
            self._queue.append((s, data))

    def drain(self) -> None:
        """Deliver everything queued, in order, including what the deliveries publish."""
        q = self._queue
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
            if s.dds is not None:
                s.node.destroy_subscription(s.dds)
                s.dds = None
                if s.on_local is not None:
                    s.on_local()
        for p in pubs:
            p._subs[:] = subs

    def local_topics(self) -> list[str]:
        """Topics delivered inside the process."""
        return sorted(t for t in self.pubs if self.subs.get(t))

    def check_publishers(self) -> list[str]:
        """Topics delivered inside the process that another process also publishes on
        (their messages do not reach the local subscribers); says so once per topic."""
        out = []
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
    """Turn intra-process delivery on for the nodes of ``context`` (before building them)."""
    return _BUSES.setdefault(id(context), Bus())


def bus_of(context) -> Bus | None:
    """The context's bus, or None when its nodes talk through DDS only."""
    return _BUSES.get(id(context)) if _BUSES else None


def disable(context) -> None:
    """Forget the context's bus (at shutdown)."""
    _BUSES.pop(id(context), None)
