"""A running recorder reports on /diagnostics, as every prr node does: the bag's path, the
messages and payload bytes it wrote, in all and per topic, and no failed or dropped write.
In a namespace its status names the recorder's full name and the graph's hardware_id."""

from __future__ import annotations

import signal
import subprocess

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from helpers import ros
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader

from prr_bag import recorder
from prr_msgs_py import convert, topics

NS = "/rec"
N = 250  # within the joint states' history depth: every one is delivered


def test_a_running_recorder_reports_its_counts_on_diagnostics(tmp_path):
    out = tmp_path / "bag"
    cmd = [*ros.executable("prr_bag", "prr_bag"), "record", "-o", str(out), "--wait", "0.2"]
    cmd += [topics.JOINT_STATES, topics.CONTACT_METRICS, "--ros-args", "-r", f"__ns:={NS}"]
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("recorder_diag_test", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    name = f"{NS}/{recorder.RecorderNode.NAME}: {recorder.DIAGNOSTICS_TASK}"
    heard: list[DiagnosticStatus] = []
    node.create_subscription(
        DiagnosticArray,
        "/diagnostics",
        lambda m: heard.extend(s for s in m.status if s.name == name),
        10,
    )
    pub = node.create_publisher(
        topics.TOPIC_TYPES[topics.JOINT_STATES],
        topics.resolve(topics.JOINT_STATES, NS),
        topics.TOPIC_QOS[topics.JOINT_STATES],
    )
    proc = subprocess.Popen(cmd)
    spin = lambda: ex.spin_once(timeout_sec=0.01)  # noqa: E731
    try:
        ros.wait_for(lambda: pub.get_subscription_count() > 0, 30.0, spin, "the recorder")
        ros.wait_for(lambda: heard, 10.0, spin, "the recorder's first status")
        first = {kv.key: kv.value for kv in heard[-1].values}
        assert first["messages"] == "0" and first["bytes"] == "0"
        zero = np.zeros(6)
        size = 0
        for k in range(N):
            msg = convert.joint_state_to_msg(k * 1_000_000, zero + k * 1e-3, zero, zero)
            size += len(serialize_message(msg))
            pub.publish(msg)
        assert pub.wait_for_all_acked(Duration(seconds=30.0))
        heard.clear()

        def values() -> dict:
            return {kv.key: kv.value for kv in heard[-1].values} if heard else {}

        ros.wait_for(lambda: values().get("messages") == str(N), 10.0, spin, "the count")
        st = heard[-1]
        vals = values()
    finally:
        proc.send_signal(signal.SIGINT)
        code = proc.wait(30)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert code == 0
    assert st.level == DiagnosticStatus.OK and st.hardware_id == "prr/rec"
    assert vals["bag"] == str(out)
    assert vals[f"messages {topics.resolve(topics.JOINT_STATES, NS)}"] == str(N)
    assert vals[f"messages {topics.resolve(topics.CONTACT_METRICS, NS)}"] == "0"
    assert vals["bytes"] == str(size)
    assert vals["failed_writes"] == "0" and vals["dropped"] == "0"
    assert vals["topics_waiting"] == "0"
    with Reader(out) as reader:  # what it reported is what the bag holds
        assert reader.message_count == N
        assert sum(len(raw) for _, _, raw in reader.messages()) == size


def test_a_message_after_the_close_is_counted_dropped_and_warned(tmp_path):
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    rec = recorder.RecorderNode(tmp_path / "bag", [topics.JOINT_STATES], 0.0, context=ctx)
    try:
        msg = convert.joint_state_to_msg(0, np.zeros(6), np.zeros(6), np.zeros(6))
        data = serialize_message(msg)
        rec._write(topics.JOINT_STATES, data)
        rec.close()
        rec._write(topics.JOINT_STATES, data)
        vals = rec.diagnostic_values()
    finally:
        rec.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert vals["messages"] == 1 and vals["bytes"] == len(data)
    assert vals["dropped"] == 1 and vals["failed_writes"] == 0
    assert rec.faults.total == 1  # the status turns WARN
