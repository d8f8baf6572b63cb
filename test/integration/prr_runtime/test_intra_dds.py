"""Intra-process delivery beside DDS readers: each message reaches a subscriber once.

In a process that set up :func:`prr_runtime.intra.ignore_local_endpoints` before its first
``rclpy.init`` (as ``prr_container`` does), a subscription stays a DDS reader: another
process sees it and its messages reach it. A message of a publisher in the process goes to
its subscribers through the bus and, because another process reads the topic too, to DDS
as well; the subscriber's own reader never takes that copy. The check runs in a child
process, whose first participant is made after the set-up (this one has made its own).
"""

from __future__ import annotations

import json
import subprocess
import sys

CHILD = r"""
import json, time
from prr_msgs_py import topics, wire
from prr_runtime import intra
why = intra.ignore_local_endpoints()
import rclpy
from rclpy.experimental import EventsExecutor
from prr_runtime.node_tools import publisher, subscription

inside, outside = rclpy.Context(), rclpy.Context()  # the container, and another process
rclpy.init(context=inside)
rclpy.init(context=outside)
bus = intra.enable(inside)
ex_in, ex_out = EventsExecutor(context=inside), EventsExecutor(context=outside)
a = rclpy.create_node("a", context=inside)
b = rclpy.create_node("b", context=inside)
o = rclpy.create_node("o", context=outside)
for n, ex in ((a, ex_in), (b, ex_in), (o, ex_out)):
    ex.add_node(n)
T = topics.EST_EXTERNAL_WRENCH
pub = publisher(a, T)
got = []
subscription(b, T, got.append, raw=True)
far = []
o.create_subscription(topics.TOPIC_TYPES[T], T, far.append, topics.TOPIC_QOS[T], raw=True)
stranger = o.create_publisher(topics.TOPIC_TYPES[T], T, topics.TOPIC_QOS[T])
bus.link([a, b])
bus.attach(ex_in)

def spin(seconds):
    t = time.monotonic()
    while time.monotonic() - t < seconds:
        ex_in.spin_once(timeout_sec=0.005)
        ex_out.spin_once(timeout_sec=0.005)

t = time.monotonic()
while time.monotonic() - t < 20 and not (
    pub.get_subscription_count() == 2
    and stranger.get_subscription_count() == 1
    and "b" in [i.node_name for i in o.get_subscriptions_info_by_topic(T)]
):
    spin(0.05)
seen = {
    "why": why,
    "dds_readers": bus.dds_readers,
    "local_matched": pub._pub.get_subscription_count(),  # DDS readers of the writer
    "stranger_matched": stranger.get_subscription_count(),
    "b_in_graph": sorted(i.node_name for i in o.get_subscriptions_info_by_topic(T)),
}
local = [wire.wrench_to_raw(k * 1_000_000, [k, 0.0, 0.0]) for k in range(50)]
remote = [wire.wrench_to_raw(10**9 + k, [0.0, k, 0.0]) for k in range(5)]
for k, d in enumerate(local):
    pub.publish(d)
    if k % 10 == 0:
        stranger.publish(remote[k // 10])
        spin(0.01)
t = time.monotonic()
while time.monotonic() - t < 20 and (len(got) < 55 or len(far) < 50):
    spin(0.05)
spin(0.5)  # a second copy would have arrived by now
seen["got"] = [local.index(d) if d in local else -1 - remote.index(d) for d in got]
seen["far"] = len(far)
seen["delivered_by_bus"] = bus.delivered
print(json.dumps(seen))
for n, ex in ((a, ex_in), (b, ex_in), (o, ex_out)):
    ex.remove_node(n)
    n.destroy_node()
rclpy.try_shutdown(context=inside)
rclpy.try_shutdown(context=outside)
"""


def test_a_message_reaches_a_subscriber_once_when_both_paths_exist():
    r = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    seen = json.loads(r.stdout.strip().splitlines()[-1])
    assert seen["why"] == "" and seen["dds_readers"], seen
    # b's reader is in DDS: the other process lists it and its writer is matched with it
    assert seen["b_in_graph"] == ["b", "o"]
    assert seen["stranger_matched"] == 1
    assert seen["local_matched"] == 1  # only the other process's reader: b's ignores a
    got = seen["got"]
    local = [k for k in got if k >= 0]
    remote = sorted(-1 - k for k in got if k < 0)
    assert local == list(range(50))  # every local message once, in order
    assert remote == list(range(5))  # every message of the other process once
    assert seen["delivered_by_bus"] == 50
    assert seen["far"] == 50  # the other process got the local ones through DDS
