"""The recorder's metadata as rosbag2 Jazzy writes it: the publishers' offered QoS (not the
recorder's own subscription QoS), the RIHS01 type hash the publishers announce, and
``ros_distro: jazzy``, in ``metadata.yaml`` and in the MCAP's own metadata record."""

from __future__ import annotations

import numpy as np
import rclpy
import yaml
from helpers import ros
from rclpy.duration import Duration
from rosbags.rosbag2 import Reader

from prr_bag import recorder, writer
from prr_msgs_py import convert, qos, topics

INFINITE = {"sec": 9223372036, "nsec": 854775807}
"""rmw's infinite duration, as discovery reports an unset deadline or lifespan."""


def _record(tmp_path):
    """Record 20 joint states from a publisher offering its own QoS; an events publisher
    that sends nothing, and no contact metrics publisher."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    out = tmp_path / "bag"
    names = [topics.JOINT_STATES, topics.PLANNER_EVENTS, topics.CONTACT_METRICS]
    rec = recorder.RecorderNode(out, names, 0.0, context=ctx)
    node = rclpy.create_node("metadata_publisher", context=ctx)
    offered = qos.asserted(qos.STATE_QOS)  # MANUAL_BY_TOPIC: not what the recorder asks for
    offered.depth = 50
    pub = node.create_publisher(
        topics.TOPIC_TYPES[topics.JOINT_STATES], topics.JOINT_STATES, offered
    )
    events = node.create_publisher(
        topics.TOPIC_TYPES[topics.PLANNER_EVENTS], topics.PLANNER_EVENTS, qos.EVENT_QOS
    )
    try:
        ros.wait_for(lambda: events.get_subscription_count() > 0, 30.0, what="the recorder")
        ros.wait_for(lambda: pub.get_subscription_count() > 0, 30.0, what="the recorder")
        zero = np.zeros(6)
        for k in range(20):
            pub.publish(convert.joint_state_to_msg(k * 1_000_000, zero, zero, zero))
        assert pub.wait_for_all_acked(Duration(seconds=10.0))
        recorder.spin_then_drain(rec, stop_now=True)
        hashes = {
            name: str(rec.get_publishers_info_by_topic(name)[0].topic_type_hash)
            for name in (topics.JOINT_STATES, topics.PLANNER_EVENTS)
        }
        rec.close()
    finally:
        node.destroy_node()
        rec.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return out, hashes


def test_metadata_holds_the_publishers_offer_type_hash_and_distro(tmp_path):
    out, announced = _record(tmp_path)
    meta = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["ros_distro"] == "jazzy"
    entries = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    js = entries[topics.resolve(topics.JOINT_STATES)]  # recorded at the root
    assert js["message_count"] == 20
    (offer,) = js["topic_metadata"]["offered_qos_profiles"]
    # DDS discovery carries no history or depth: rosbag2 records them as unknown and 0
    assert offer == {
        "history": "unknown",
        "depth": 0,
        "reliability": "reliable",
        "durability": "volatile",
        "deadline": INFINITE,
        "lifespan": INFINITE,
        "liveliness": "manual_by_topic",
        "liveliness_lease_duration": {"sec": int(qos.LEASE), "nsec": 0},
        "avoid_ros_namespace_conventions": False,
    }
    digest = js["topic_metadata"]["type_description_hash"]
    assert digest == announced[topics.JOINT_STATES]
    assert digest.startswith("RIHS01_") and len(digest) == 71
    events = entries[
        topics.resolve(topics.PLANNER_EVENTS)
    ]  # a publisher, no message: its offer at close
    assert events["message_count"] == 0
    (offer,) = events["topic_metadata"]["offered_qos_profiles"]
    assert (offer["reliability"], offer["durability"]) == ("reliable", "transient_local")
    assert events["topic_metadata"]["type_description_hash"] == announced[topics.PLANNER_EVENTS]
    metrics = entries[topics.resolve(topics.CONTACT_METRICS)]  # subscribed, no publisher
    assert metrics["message_count"] == 0 and metrics["topic_metadata"]["offered_qos_profiles"] == []
    assert metrics["topic_metadata"]["type_description_hash"].startswith("RIHS01_")


def test_the_bag_reads_and_its_mcap_names_jazzy(tmp_path):
    out, _ = _record(tmp_path)
    with Reader(out) as reader:
        assert reader.message_count == 20
        (conn,) = [c for c in reader.connections if c.topic == topics.resolve(topics.JOINT_STATES)]
        (offer,) = conn.ext.offered_qos_profiles
        assert offer.depth == 0 and offer.liveliness.name == "MANUAL_BY_TOPIC"
    data = writer.mcap_path(out).read_bytes()
    assert b"ros_distro: jazzy" in data and b"ros_distro: rosbags" not in data
