"""The typed messages of prr_msgs on a running graph, seen from a second process.

Every node in its own process runs a clamp with structure opening in lockstep (the planner
uses the classifier's verdict). This process, a tool on the same domain, finds the typed
topics by type name as ``ros2 topic list -t`` does, decodes the classifications, planner
events and contact metrics, and compares them with the in-process loop of the same
scenario.
"""

from __future__ import annotations

import numpy as np
from helpers import ros
from helpers.graph import SeparateGraph

from prr_experiments.loop import InProcessLoop
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_msgs_py import convert, topics
from prr_reaction.classifier import MODEL_DIR, ContactClassifier
from prr_sim.scenario import load_scenario

SCENARIO = "clamp_chain2_open"
DURATION = 1.5  # s simulated: the contact (detected at 1.26 s) and the reaction

TYPES = {
    topics.CLASSIFICATION: "prr_msgs/msg/Classification",
    topics.PLANNER_EVENTS: "prr_msgs/msg/PlannerEvent",
    topics.CONTACT_METRICS: "prr_msgs/msg/ContactMetrics",
    topics.DESIRED_TRAJECTORY: "prr_msgs/msg/ImpedanceSetpoint",
    topics.JOINT_STATES: "sensor_msgs/msg/JointState",
    topics.EST_PLATFORM_POSE: "geometry_msgs/msg/PoseStamped",
    topics.EST_PLATFORM_TWIST: "geometry_msgs/msg/TwistStamped",
    topics.EST_EXTERNAL_WRENCH: "geometry_msgs/msg/WrenchStamped",
}


def test_a_second_process_reads_the_typed_topics_of_a_lockstep_graph(tmp_path):
    params = load_params()
    classifier = ContactClassifier.load(Kinematics(params), MODEL_DIR)
    loop = InProcessLoop(load_scenario(SCENARIO), params, classifier=classifier)
    obs_log = [loop.step()[1] for _ in range(round(DURATION / loop.plant.dt))]
    heard: dict[str, list] = {
        t: []
        for t in (
            topics.CLASSIFICATION,
            topics.PLANNER_EVENTS,
            topics.EST_PLATFORM_POSE,
            topics.EST_PLATFORM_TWIST,
            topics.EST_EXTERNAL_WRENCH,
            topics.EST_DETECTION_WRENCH,
        )
    }
    listen = {t: heard[t].append for t in heard}
    over = {"mujoco_plant": {"duration": DURATION}}
    with SeparateGraph(tmp_path, SCENARIO, over, listen=listen) as g:
        ros.wait_for(lambda: g.procs["mujoco_plant"].poll() is not None, 600.0, g.spin, "the plant")
        g.drain()
        found = dict(g.node.get_topic_names_and_types())
        logs = g.logs()
    for topic, type_name in TYPES.items():
        name = topics.resolve(topic)  # the graph API names topics fully
        assert found.get(name) == [type_name], (name, found.get(name))

    # the classifications: exactly what the classifier computes from the graph's estimates,
    # and the loop's to round-off (the poses travel as quaternions)
    def by_stamp(topic: str) -> dict:
        return {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: m for m in heard[topic]}

    cls = by_stamp(topics.CLASSIFICATION)
    poses, wrenches = by_stamp(topics.EST_PLATFORM_POSE), by_stamp(topics.EST_EXTERNAL_WRENCH)
    twists, fast = by_stamp(topics.EST_PLATFORM_TWIST), by_stamp(topics.EST_DETECTION_WRENCH)
    dt_ns = round(params.sample_time * 1e9)
    n = len(obs_log)  # the graph also classifies the plant's last state, sample n
    ks = sorted(s // dt_ns for s in cls if s < n * dt_ns)
    assert ks == list(range(n)), logs
    clamped = 0
    # every sample in order: a lagged feature set reads an earlier sample's inputs
    from_graph = ContactClassifier.load(Kinematics(params), MODEL_DIR)
    from_loop = ContactClassifier.load(Kinematics(params), MODEL_DIR)
    for k in ks:
        x = convert.pose_from_msg(poses[k * dt_ns])[1]
        F = convert.wrench_from_msg(wrenches[k * dt_ns])[1]
        xd = convert.twist_from_msg(twists[k * dt_ns])[1]
        F_fast = convert.wrench_from_msg(fast[k * dt_ns])[1]
        ref = from_graph.classify(k, F, x, xd, F_fast)
        stamp, clamping, p, chain, p_chain = convert.classification_from_msg(cls[k * dt_ns])
        assert (stamp, clamping, chain) == (k * dt_ns, ref.clamping, ref.chain)
        assert p == ref.p_clamping and p_chain == ref.p_chain  # bit for bit
        o = obs_log[k]
        loop_ref = from_loop.classify(k, o.F_ext, o.x, o.xd, o.F_fast)
        assert (clamping, chain) == (loop_ref.clamping, loop_ref.chain)
        assert abs(p - loop_ref.p_clamping) < 1e-9
        clamped += clamping
    assert clamped > 0, "the run contains a classified clamping"

    # the planner's events: the loop's, with their typed data
    events = [convert.event_from_msg(m) for m in heard[topics.PLANNER_EVENTS]]
    ref_events = loop.planner.events
    assert [(e.stamp_ns, e.kind) for e in events] == [
        (e.sample * dt_ns, e.kind) for e in ref_events
    ], logs
    start = next(e for e in events if e.kind == "reaction_start")
    ref_start = next(e for e in ref_events if e.kind == "reaction_start")
    np.testing.assert_allclose(start.target, ref_start.target, rtol=0, atol=1e-12)
    assert start.chain == ref_start.chain
    detection = next(e for e in events if e.kind == "detection")
    ref_detection = next(e for e in ref_events if e.kind == "detection")
    np.testing.assert_allclose(detection.wrench, ref_detection.wrench, rtol=0, atol=1e-9)
    assert detection.ratio >= 1.0 and abs(detection.ratio - ref_detection.ratio) < 1e-9
