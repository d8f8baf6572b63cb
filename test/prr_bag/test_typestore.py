"""QoS profiles into the bag's metadata as rmw holds them."""

from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile

from prr_bag.typestore import rosbags_qos
from prr_msgs_py import qos


def test_durations_stay_as_rmw_holds_them():
    q = rosbags_qos(qos.STATE_QOS)
    assert (q.depth, q.reliability.name, q.durability.name) == (2000, "RELIABLE", "VOLATILE")
    assert (q.liveliness_lease_duration.sec, q.liveliness_lease_duration.nsec) == (1, 0)
    assert (q.deadline.sec, q.deadline.nsec) == (0, 0)  # unspecified
    discovered = QoSProfile(
        history=HistoryPolicy.UNKNOWN, depth=0, deadline=Duration(nanoseconds=2**63 - 1)
    )
    d = rosbags_qos(discovered).deadline
    assert (d.sec, d.nsec) == (9223372036, 854775807)  # rmw's infinite
    assert rosbags_qos(discovered).history.name == "UNKNOWN"
