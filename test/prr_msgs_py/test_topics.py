"""Topic table, QoS profiles, names and frames; importing the package stays off DDS."""

import os
import subprocess
import sys

import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSCompatibility,
    QoSProfile,
    ReliabilityPolicy,
    qos_check_compatible,
)
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

import prr_msgs_py as pm
from prr_msgs.msg import Classification, ContactMetrics, Estimate, ImpedanceSetpoint, PlannerEvent
from prr_msgs_py import topics as tp
from prr_msgs_py.qos import EVENT_QOS

EXPECTED_TOPICS = {
    "/clock": (Clock, pm.CLOCK_QOS),
    "prr/joint_states": (JointState, pm.STATE_QOS),
    "prr/joint_torque_command": (JointState, pm.COMMAND_QOS),
    "prr/ground_truth/platform_pose": (PoseStamped, pm.STATE_QOS),
    "prr/ground_truth/platform_twist": (TwistStamped, pm.STATE_QOS),
    "prr/ground_truth/contact_wrench": (WrenchStamped, pm.STATE_QOS),
    "prr/estimation/platform_pose": (PoseStamped, pm.STATE_QOS),
    "prr/estimation/platform_twist": (TwistStamped, pm.STATE_QOS),
    "prr/estimation/external_wrench": (WrenchStamped, pm.STATE_QOS),
    "prr/estimation/detection_wrench": (WrenchStamped, pm.STATE_QOS),
    "prr/estimation/detection_joint_torque": (JointState, pm.STATE_QOS),
    "prr/estimation/estimate": (Estimate, pm.STATE_QOS),
    "prr/planner/desired_trajectory": (ImpedanceSetpoint, pm.COMMAND_QOS),
    "prr/reaction/classification": (Classification, pm.STATE_QOS),
    "prr/planner/events": (PlannerEvent, EVENT_QOS),
    "prr/evaluation/contact_metrics": (ContactMetrics, EVENT_QOS),
}


def test_topic_constants():
    assert pm.CLOCK == "/clock"
    assert pm.JOINT_STATES == "prr/joint_states"
    assert pm.JOINT_COMMAND == "prr/joint_torque_command"
    assert pm.GT_PLATFORM_POSE == "prr/ground_truth/platform_pose"
    assert pm.GT_PLATFORM_TWIST == "prr/ground_truth/platform_twist"
    assert pm.GT_CONTACT_WRENCH == "prr/ground_truth/contact_wrench"
    assert pm.EST_PLATFORM_POSE == "prr/estimation/platform_pose"
    assert pm.EST_PLATFORM_TWIST == "prr/estimation/platform_twist"
    assert pm.EST_EXTERNAL_WRENCH == "prr/estimation/external_wrench"
    assert pm.DESIRED_TRAJECTORY == "prr/planner/desired_trajectory"


def test_every_topic_has_type_and_qos():
    assert set(pm.TOPIC_TYPES) == set(EXPECTED_TOPICS)
    assert set(pm.TOPIC_QOS) == set(pm.TOPIC_TYPES)
    for topic, (msg_type, qos) in EXPECTED_TOPICS.items():
        assert pm.TOPIC_TYPES[topic] is msg_type, topic
        assert pm.TOPIC_QOS[topic] is qos, topic
        assert isinstance(pm.TOPIC_QOS[topic], QoSProfile)


@pytest.mark.parametrize("name", ["STATE_QOS", "COMMAND_QOS"])
def test_stream_qos(name):
    qos = getattr(pm, name)
    assert qos.reliability == ReliabilityPolicy.RELIABLE
    assert qos.durability == DurabilityPolicy.VOLATILE
    assert qos.history == HistoryPolicy.KEEP_LAST
    assert qos.depth == 2000  # 2 s at 1 kHz for a stalled recorder


def test_clock_qos():
    qos = pm.CLOCK_QOS
    assert qos.reliability == ReliabilityPolicy.RELIABLE
    assert qos.history == HistoryPolicy.KEEP_LAST
    assert qos.depth == 2000  # 2 s at 1 kHz for a stalled recorder
    assert qos.durability == DurabilityPolicy.VOLATILE


def test_clock_qos_matches_rclpy_time_source_and_reliable_subscribers():
    time_source_sub = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    for sub in (time_source_sub, pm.CLOCK_QOS):
        compatibility, reason = qos_check_compatible(pm.CLOCK_QOS, sub)
        assert compatibility != QoSCompatibility.ERROR, reason


def test_sample_streams_carry_a_liveliness_lease_that_asserted_writers_match():
    from rclpy.qos import LivelinessPolicy

    from prr_msgs_py.qos import LEASE, asserted

    for q in (pm.STATE_QOS, pm.COMMAND_QOS):
        assert q.liveliness == LivelinessPolicy.AUTOMATIC
        assert q.liveliness_lease_duration.nanoseconds == round(LEASE * 1e9)
        manual = asserted(q)
        assert manual.liveliness == LivelinessPolicy.MANUAL_BY_TOPIC
        assert q.liveliness == LivelinessPolicy.AUTOMATIC  # a copy: the shared one unchanged
        compatibility, reason = qos_check_compatible(manual, q)
        assert compatibility == QoSCompatibility.OK, reason
        # a tool publishing with default QoS offers no lease: it does not reach the graph
        compatibility, _ = qos_check_compatible(QoSProfile(depth=10), q)
        assert compatibility == QoSCompatibility.ERROR
        # and a tool echoing with default QoS still hears the graph
        compatibility, reason = qos_check_compatible(manual, QoSProfile(depth=10))
        assert compatibility == QoSCompatibility.OK, reason


def test_latched_qos():
    qos = pm.LATCHED_QOS
    assert qos.reliability == ReliabilityPolicy.RELIABLE
    assert qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert qos.history == HistoryPolicy.KEEP_LAST
    assert qos.depth == 1
    compatibility, reason = qos_check_compatible(qos, qos)
    assert compatibility != QoSCompatibility.ERROR, reason


def test_stream_profiles_are_distinct_objects():
    profiles = [pm.STATE_QOS, pm.COMMAND_QOS, pm.CLOCK_QOS, pm.LATCHED_QOS]
    assert len({id(p) for p in profiles}) == 4


def test_joint_names():
    assert pm.JOINT_NAMES == (
        "chain1_active",
        "chain2_active",
        "chain3_active",
        "chain1_elbow",
        "chain2_elbow",
        "chain3_elbow",
    )
    assert pm.ACTIVE_JOINT_NAMES == pm.JOINT_NAMES[:3]
    assert pm.ELBOW_JOINT_NAMES == pm.JOINT_NAMES[3:]
    assert len(set(pm.JOINT_NAMES)) == 6


def test_frame_ids():
    assert pm.FRAME_WORLD == "world"
    assert pm.FRAME_PLATFORM == "platform"
    assert pm.FRAME_PLATFORM_ALIGNED == "platform_aligned"
    assert pm.FRAME_FTS == "fts"


def test_all_exports_exist():
    missing = [name for name in pm.__all__ if not hasattr(pm, name)]
    assert missing == []


def test_import_creates_no_node_and_no_context():
    code = (
        "import sys, prr_msgs_py, rclpy\n"
        "assert 'rclpy.node' not in sys.modules, 'rclpy.node imported'\n"
        "assert not rclpy.ok(), 'rclpy initialised'\n"
        "print('clean')\n"
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    result = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "clean"


def test_names_are_relative_but_the_clock():
    # One namespace moves the graph: every topic and service but /clock is relative.
    names = [*tp.TOPIC_TYPES, tp.VISUALIZATION, tp.RESUME_SERVICE, tp.REARM_SERVICE]
    assert [n for n in names if n.startswith("/")] == ["/clock"]


def test_resolve_and_back():
    assert tp.resolve(tp.JOINT_STATES) == "/prr/joint_states"
    assert tp.resolve(tp.JOINT_STATES, "/left") == "/left/prr/joint_states"
    assert tp.resolve(tp.JOINT_STATES, "left/") == "/left/prr/joint_states"
    assert tp.resolve(tp.RESUME_SERVICE, "/a/b") == "/a/b/prr/planner/resume"
    assert tp.resolve(tp.CLOCK, "/left") == "/clock"  # absolute: remapped, not expanded
    assert tp.clock_of("/left") == "/left/clock" and tp.clock_of("/") == "/clock"
    for name in [*tp.TOPIC_TYPES, tp.VISUALIZATION, tp.RESUME_SERVICE]:
        for ns in ("/", "/left"):
            assert tp.graph_name(tp.resolve(name, ns), ns) == name
    assert tp.graph_name("/left/prr/joint_states") is None  # not the root graph's
    assert tp.graph_name("/prr/joint_states", "/left") is None
    assert tp.graph_name("/tf") is None
    assert tp.graph_name("/left/clock", "/left") == tp.CLOCK  # its own, remapped


def test_resolve_matches_rcl():
    # The pure expansion agrees with rclpy's for a node in a namespace.
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node("n", namespace="/left", context=ctx)
        for name in [*tp.TOPIC_TYPES, tp.VISUALIZATION]:
            assert node.resolve_topic_name(name) == tp.resolve(name, "/left"), name
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
