"""A bag with one message of each typed prr_msgs topic, written as the recorder writes
them: the bytes DDS delivers, rosbags' MCAP storage, the schemas of ``prr_bag``'s
typestore."""

from __future__ import annotations

from prr_bag import typestore
from prr_bag.writer import BagWriter
from prr_msgs_py import convert, topics, wire

MS = 1_000_000
SETPOINT = (
    (0.1, -0.2, 0.3),
    (0.01, 0.0, -0.5),
    (1.0, 2.0, 3.0),
    (1, (800.0, 900.0, 35.0), (0.7, 1.0, 0.9)),
)
CLASSIFICATION = (
    True,
    0.875,
    2,
    (0.0625, 0.125, 0.8125),
    (0.01, 0.02, 0.03),
    (0.1, 0.2, 0.3),
    (0.0, 0.5, 0.25),
)
METRICS = dict(
    index=0, start=1.2, end=1.5, detection=1.26, reaction_start=1.265, peak_force=87.5,
    peak_time=1.3, body_region="lower_arm", iso_transient_limit=320.0, below_iso=True,
)  # fmt: skip


def write_typed_bag(path) -> None:
    """One message of each typed topic, as the recorder writes them."""
    store = typestore.typestore()
    data = {
        topics.DESIRED_TRAJECTORY: wire.setpoint_to_raw(3 * MS, *SETPOINT),
        topics.CLASSIFICATION: wire.classification_to_raw(4 * MS, *CLASSIFICATION),
        topics.PLANNER_EVENTS: wire.serialize(
            convert.event_to_msg(
                5 * MS, "reaction_start", "to the target", target=(0.05, 0.04, -0.5), chain=1
            )
        ),
        topics.CONTACT_METRICS: wire.serialize(convert.metrics_to_msg(**METRICS)),
    }
    with BagWriter(path) as w:
        for i, (name, raw) in enumerate(data.items()):
            cls, q = topics.TOPIC_TYPES[name], topics.TOPIC_QOS[name]
            conn = w.add_connection(
                topics.resolve(name),  # as a recorder at the root names it
                typestore.msgtype_name(cls),
                typestore=store,
                offered_qos_profiles=[typestore.rosbags_qos(q)],
            )
            w.write(conn, i, raw)
