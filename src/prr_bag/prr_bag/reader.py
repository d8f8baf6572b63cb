"""Reading a bag: its messages deserialised per topic, and the plotted signals as arrays."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from prr_bag.typestore import typestore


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
