"""The schemas and QoS of a bag: rosbags' Jazzy typestore with the ``prr_msgs`` types, type
names, and rclpy QoS profiles as rosbag2 stores them."""

from __future__ import annotations

from pathlib import Path

WRITER_VERSION = 9
"""rosbag2 metadata version of Jazzy."""
ROS_DISTRO = "jazzy"
"""``ros_distro`` of the metadata, as rosbag2 writes it."""

_TYPESTORE = None


def msgtype_name(cls) -> str:
    """``pkg/msg/Name`` of a generated rclpy message class."""
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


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
    """A rosbags Qos of an rclpy QoSProfile, durations as rmw holds them (``sec``, ``nsec``):
    a discovered publisher's unset duration is rmw's infinite (2^63 - 1 ns), a profile's own
    unset one is 0 (unspecified), both written as they are, as rosbag2 does."""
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
        return QosTime(ns // 10**9, ns % 10**9)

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
