"""A bag of an in-process run (:mod:`prr_experiments.loop`), with the graph's topics and
types, encoded through :mod:`prr_msgs_py.convert` as the graph's nodes encode them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from prr_bag.typestore import msgtype_name, rosbags_qos, typestore
from prr_bag.writer import BagWriter
from prr_msgs_py import convert, topics, wire

_RUN_TOPICS = (
    topics.GT_CONTACT_WRENCH,
    topics.EST_EXTERNAL_WRENCH,
    topics.EST_PLATFORM_POSE,
    topics.PLANNER_EVENTS,
)


def write_loop_bag(path, t, f, F, x_est, events) -> Path:
    """Write the bag of an in-process run; returns its path.

    ``t`` (N,) simulated s of the samples; ``f`` (N,) contact force magnitude [N], written
    as the sensor's force along x in ``FRAME_FTS``; ``F`` (N, 3) the estimated external
    wrench ``(f_x, f_y, m_z)`` in ``FRAME_PLATFORM_ALIGNED``; ``x_est`` (N, 3) the
    estimated pose in ``FRAME_WORLD``; ``events`` ``[(s, kind), ...]`` of the planner.
    Every message is stamped, and logged, at the simulated time of its sample; the
    metadata offers each topic's graph QoS (``prr_msgs_py.topics.TOPIC_QOS``).
    """
    store = typestore()
    path = Path(path)
    with BagWriter(path) as w:
        conns = {
            name: w.add_connection(
                topics.resolve(name),
                msgtype_name(topics.TOPIC_TYPES[name]),
                typestore=store,
                offered_qos_profiles=[rosbags_qos(topics.TOPIC_QOS[name])],
            )
            for name in _RUN_TOPICS
        }
        F, x_est = np.asarray(F, dtype=float), np.asarray(x_est, dtype=float)
        for i in range(len(t)):
            ns = round(float(t[i]) * 1e9)
            wrench = (float(f[i]), 0.0, 0.0, 0.0, 0.0, 0.0)
            for name, msg in (
                (topics.GT_CONTACT_WRENCH, convert.wrench6_to_msg(ns, wrench)),
                (topics.EST_EXTERNAL_WRENCH, convert.wrench_to_msg(ns, F[i])),
                (topics.EST_PLATFORM_POSE, convert.pose_to_msg(ns, x_est[i])),
            ):
                w.write(conns[name], ns, wire.serialize(msg))
        for te, kind in events:
            ns = round(te * 1e9)
            msg = convert.event_to_msg(ns, kind)
            w.write(conns[topics.PLANNER_EVENTS], ns, wire.serialize(msg))
    return path
