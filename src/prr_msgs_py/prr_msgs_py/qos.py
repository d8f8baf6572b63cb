"""QoS profiles of the prr graph.

The graph runs a lockstep control loop on simulated time: the simulator publishes a state,
the estimator and controller answer, and the simulator steps only when the command arrived.
A dropped sample stalls the loop or silently corrupts a recording, so every data stream is
reliable. Treat these profiles as read-only; copy one before changing it.
"""

import copy

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

DEPTH = 2000
"""Samples a writer keeps for a slow reader: 2 s at 1 kHz (about 0.6 MB per joint-state
writer), so that a recorder that stalls for a moment loses nothing
(``test/integration/prr_bag/test_recorder.py``)."""

LEASE = 1.0
"""s of DDS liveliness lease on the sample streams: a writer whose process is killed or
stopped, or that stops asserting (:mod:`prr_runtime.liveness`), counts as gone this long
after its last assertion. A reader asks for the same lease, so a writer that offers none
(a tool publishing with default QoS) does not match it."""

STATE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
    liveliness=LivelinessPolicy.AUTOMATIC,
    liveliness_lease_duration=Duration(seconds=LEASE),
)
"""Measured and estimated state streams (joint states, ground truth, estimates).

RELIABLE so that no sample is lost and the recorder sees every one. KEEP_LAST ``DEPTH`` is
the slack a slow reader (e.g. the recorder) gets: 2 s at 1 kHz before the oldest unread
samples are overwritten. VOLATILE because a late joiner must not receive stale states.
"""

COMMAND_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
    liveliness=LivelinessPolicy.AUTOMATIC,
    liveliness_lease_duration=Duration(seconds=LEASE),
)
"""Command streams (joint torque command, desired trajectory).

Same policies as ``STATE_QOS``: the simulator steps once per command, so a lost command
stalls the lockstep loop; a stale command from before a subscriber joined must never be
applied, hence VOLATILE.
"""

CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=DEPTH,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""Publisher profile of ``/clock``.

A node's clock needs only the latest time, but the recorder keeps every sample, so the
publisher holds 100 like the other sample topics. A RELIABLE publisher matches both reliable
subscribers and rclpy's own time source, which subscribes BEST_EFFORT with depth 1; a
BEST_EFFORT publisher would be incompatible with reliable subscribers.
"""

LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""Configuration-like topics published once or rarely.

TRANSIENT_LOCAL with depth 1 keeps the last value for late-joining subscribers (which must
request TRANSIENT_LOCAL as well to receive it).
"""


EVENT_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    history=HistoryPolicy.KEEP_LAST,
    depth=DEPTH,
)
"""Planner events: rare, reliable, and kept for late joiners (the last 100)."""


def asserted(profile: QoSProfile) -> QoSProfile:
    """``profile`` for a writer that asserts its liveliness itself (MANUAL_BY_TOPIC): alive
    while it publishes or asserts, which a lockstep node does only while its own awaited
    neighbours are alive. Readers keep AUTOMATIC, which matches it."""
    q = copy.copy(profile)
    q.liveliness = LivelinessPolicy.MANUAL_BY_TOPIC
    return q
