"""Intra-process delivery: local subscribers get what DDS would have given them, in order,
and other processes still get every message through DDS."""

import numpy as np
import pytest
import rclpy
from helpers import ros
from rclpy.experimental import EventsExecutor
from rclpy.serialization import deserialize_message

from prr_msgs_py import convert, qos, topics, wire
from prr_runtime import intra
from prr_runtime.node_tools import publisher, subscription


@pytest.fixture
def two_processes():
    """A context with a bus (the container) and a plain one (another process)."""
    inside, outside = rclpy.Context(), rclpy.Context()
    rclpy.init(context=inside)
    rclpy.init(context=outside)
    bus = intra.enable(inside)
    ex_in, ex_out = EventsExecutor(context=inside), EventsExecutor(context=outside)
    made = []

    def node(name, ctx):
        n = rclpy.create_node(name, context=ctx)
        (ex_in if ctx is inside else ex_out).add_node(n)
        made.append((n, ex_in if ctx is inside else ex_out))
        return n

    def spin():
        ex_in.spin_once(timeout_sec=0.005)
        ex_out.spin_once(timeout_sec=0.005)

    yield bus, node, inside, outside, ex_in, spin
    for n, ex in made:
        ex.remove_node(n)
        n.destroy_node()
    intra.disable(inside)
    rclpy.try_shutdown(context=inside)
    rclpy.try_shutdown(context=outside)


def dds_reader(node, topic: str, into: list) -> None:
    """A plain rclpy subscription (raw bytes) of another process."""
    node.create_subscription(topics.TOPIC_TYPES[topic], topic, into.append, qos.STATE_QOS, raw=True)


def test_local_and_remote_subscribers_get_the_same_message(two_processes):
    bus, node, inside, outside, ex_in, spin = two_processes
    a, b, c = node("a", inside), node("b", inside), node("c", inside)
    remote = node("remote", outside)
    pub = publisher(a, topics.EST_EXTERNAL_WRENCH)
    got_raw, got_msg, got_remote = [], [], []
    subscription(b, topics.EST_EXTERNAL_WRENCH, got_raw.append, raw=True)
    subscription(c, topics.EST_EXTERNAL_WRENCH, got_msg.append)
    dds_reader(remote, topics.EST_EXTERNAL_WRENCH, got_remote)
    bus.link()
    bus.attach(ex_in)
    assert bus.local_topics() == [topics.resolve(topics.EST_EXTERNAL_WRENCH)]  # resolved
    ros.wait_for(lambda: pub.get_subscription_count() == 3, 10.0, spin, "the remote reader")
    assert remote.count_subscribers(topics.EST_EXTERNAL_WRENCH) == 1  # b, c are not DDS
    data = [wire.wrench_to_raw(k * 1_000_000, [k, 2.0, 3.0]) for k in range(5)]
    for d in data:
        pub.publish(d)
    ros.wait_for(lambda: len(got_remote) == 5 and len(got_msg) == 5, 10.0, spin, "5 messages")
    assert got_raw == data  # the published bytes, in order
    assert got_remote == data
    stamps = [convert.wrench_from_msg(m)[0] for m in got_msg]
    assert stamps == [k * 1_000_000 for k in range(5)]
    np.testing.assert_array_equal(convert.wrench_from_msg(got_msg[3])[1], [3.0, 2.0, 3.0])
    assert bus.delivered == 10


def test_a_message_object_reaches_raw_readers_as_dds_bytes(two_processes):
    bus, node, inside, outside, ex_in, spin = two_processes
    a, rec = node("a", inside), node("rec", inside)
    remote = node("remote", outside)
    pub = publisher(a, topics.CLASSIFICATION)
    local, far = [], []
    subscription(rec, topics.CLASSIFICATION, local.append, raw=True)
    dds_reader(remote, topics.CLASSIFICATION, far)
    bus.link()
    bus.attach(ex_in)
    ros.wait_for(lambda: pub.get_subscription_count() == 2, 10.0, spin, "the remote reader")
    msg = convert.classification_to_msg(7_000_000, True, 0.9, 2, [0.05, 0.9, 0.05])
    pub.publish(msg)
    ros.wait_for(lambda: far and local, 10.0, spin, "the classification")
    assert len(local) == len(far) == 1 and len(local[0]) == len(wire.serialize(msg))
    # equal but for the alignment padding, which the serializers leave uninitialised
    assert [deserialize_message(d, type(msg)) for d in local + far] == [msg, msg]
    assert convert.classification_from_msg(wire.CLASSIFICATION.message(local[0]))[0] == 7_000_000


def test_without_remote_readers_nothing_goes_to_dds_but_local_delivery_goes_on(two_processes):
    bus, node, inside, _outside, ex_in, spin = two_processes
    a, b = node("a", inside), node("b", inside)
    pub = publisher(a, topics.EST_PLATFORM_POSE)
    got = []
    subscription(b, topics.EST_PLATFORM_POSE, got.append, raw=True)
    bus.link()
    bus.attach(ex_in)
    sent = []
    pub._pub.publish = sent.append  # the DDS writer: must not be used with no reader
    pub.publish(wire.pose_to_raw(0, [0.1, 0.2, 0.3]))
    ros.wait_for(lambda: got, 5.0, spin, "local delivery")
    assert sent == [] and pub.get_subscription_count() == 1


def test_a_second_publisher_in_another_process_is_named_once(two_processes):
    bus, node, inside, outside, _ex_in, spin = two_processes
    a, b = node("a", inside), node("b", inside)
    publisher(a, topics.DESIRED_TRAJECTORY)
    subscription(b, topics.DESIRED_TRAJECTORY, lambda m: None, raw=True)
    bus.link()
    assert bus.check_publishers() == []
    publisher(node("intruder", outside), topics.DESIRED_TRAJECTORY)
    name = topics.resolve(topics.DESIRED_TRAJECTORY)
    ros.wait_for(lambda: bus.check_publishers() == [name], 10.0, spin, "discovery")
    assert bus.check_publishers() == [name]  # said once, still listed
    assert bus._warned == {name}


def test_deliveries_run_after_what_the_executor_already_queued(two_processes):
    bus, node, inside, _outside, ex_in, spin = two_processes
    a, b = node("a", inside), node("b", inside)
    pub = publisher(a, topics.EST_PLATFORM_TWIST)
    order = []
    subscription(b, topics.EST_PLATFORM_TWIST, lambda m: order.append("local"), raw=True)
    bus.link()
    bus.attach(ex_in)

    def first():  # e.g. the controller's copy of a joint state, queued before the drain
        ex_in.create_task(lambda: order.append("queued before"))
        pub.publish(wire.twist_to_raw(0, [0.0, 0.0, 0.0]))
        order.append("publisher")

    ex_in.create_task(first)
    ros.wait_for(lambda: len(order) == 3, 5.0, spin, "both")
    assert order == ["publisher", "queued before", "local"]


def test_a_delivery_is_a_task_and_leaves_the_executors_entities_alone(two_processes):
    """``executor.wake()`` makes the EventsExecutor re-read every entity of every node: the
    bus only queues its drain task, which runs at once all the same."""
    bus, node, inside, _outside, ex_in, spin = two_processes
    a, b = node("a", inside), node("b", inside)
    pub = publisher(a, topics.EST_PLATFORM_TWIST)
    got = []
    subscription(b, topics.EST_PLATFORM_TWIST, got.append, raw=True)
    bus.link()

    class Counting:  # the executor as the bus sees it, counting wakes
        wakes = 0

        def create_task(self, fn):
            return ex_in.create_task(fn)

        def wake(self):
            Counting.wakes += 1
            ex_in.wake()

    bus.attach(Counting())
    for k in range(5):
        ex_in.create_task(lambda k=k: pub.publish(wire.twist_to_raw(k, [0.0, 0.0, 0.0])))
    ros.wait_for(lambda: len(got) == 5, 5.0, spin, "5 deliveries")
    assert Counting.wakes == 0
    assert bus.delivered == 5


def test_a_message_object_changed_after_publishing_is_delivered_as_published(two_processes):
    bus, node, inside, _outside, ex_in, spin = two_processes
    a, b = node("a", inside), node("b", inside)
    pub = publisher(a, topics.PLANNER_EVENTS)
    got = []
    subscription(b, topics.PLANNER_EVENTS, got.append)
    bus.link()
    bus.attach(ex_in)
    msg = convert.event_to_msg(1_000_000, "detection", "first")
    pub.publish(msg)
    msg.header.stamp.nanosec = 2_000_000  # the same object, refilled before delivery
    pub.publish(msg)
    ros.wait_for(lambda: len(got) == 2, 5.0, spin, "two events")
    assert [m.header.stamp.nanosec for m in got] == [1_000_000, 2_000_000]
    assert got[0] is not msg and got[1] is not msg


def test_nodes_in_two_namespaces_meet_only_in_their_own(two_processes):
    # The bus keys by the resolved name, as DDS does: /left's set-point reaches /left's
    # subscriber and not /right's, whose own publisher it gets instead.
    bus, _node, inside, _outside, ex_in, spin = two_processes
    made = {}
    for ns in ("/left", "/right"):
        made[ns] = (
            rclpy.create_node("planner", namespace=ns, context=inside),
            rclpy.create_node("controller", namespace=ns, context=inside),
        )
        for n in made[ns]:
            ex_in.add_node(n)
    got = {"/left": [], "/right": []}
    pubs = {}
    for ns, (planner, controller) in made.items():
        pubs[ns] = publisher(planner, topics.EST_PLATFORM_POSE)
        subscription(controller, topics.EST_PLATFORM_POSE, got[ns].append, raw=True)
    bus.link()
    bus.attach(ex_in)
    assert bus.local_topics() == [
        "/left/prr/estimation/platform_pose",
        "/right/prr/estimation/platform_pose",
    ]
    left, right = wire.pose_to_raw(1_000_000, [0.1, 0, 0]), wire.pose_to_raw(2_000_000, [0.2, 0, 0])
    pubs["/left"].publish(left)
    pubs["/right"].publish(right)
    try:
        ros.wait_for(lambda: got["/left"] and got["/right"], 5.0, spin, "local delivery")
        for _ in range(20):
            spin()
        assert got == {"/left": [left], "/right": [right]}
    finally:
        for pair in made.values():
            for n in pair:
                ex_in.remove_node(n)
                n.destroy_node()
