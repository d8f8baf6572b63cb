"""The reactive_planner node: one sample ahead, from one estimate message per sample."""

import math
import time

import numpy as np
from helpers.ros import InProcessNode
from helpers.scenarios import planner_params

from prr_msgs_py import convert, topics
from prr_reaction.planner_node import PlannerNode
from prr_sim.scenario import load_scenario

MS = 1_000_000


def feed(node, k, x=(0.0, 0.0, 0.0), F=(0.0, 0.0, 0.0)):
    """The estimate of sample k: pose x, F^_ext = F^_fast = F, at rest."""
    z = (0.0, 0.0, 0.0)
    node.on_estimate(convert.estimate_to_msg(k * MS, x, z, F, F, z, np.zeros(6)))


def test_plans_the_next_sample_and_starts_with_the_current_one():
    start = load_scenario("free_motion").start_pose
    with InProcessNode(PlannerNode, **planner_params("free_motion")) as n:
        feed(n.node, 0, x=start)  # the task's lead on the measured pose is limited
        feed(n.node, 1, x=start)
        sent = [convert.setpoint_from_msg(m) for m in n.sent[topics.DESIRED_TRAJECTORY]]
        assert [s[0] for s in sent] == [0, MS, 2 * MS]
        start = load_scenario("free_motion").start_pose
        np.testing.assert_allclose(sent[0][1], start, atol=1e-12)
        mode, K, D = sent[2][4]
        assert mode == 0 and tuple(K) == (2000.0, 2000.0, 85.0) and tuple(D) == (1.0, 1.0, 1.0)
        task = n.node.planner.task
        for s in sent:
            np.testing.assert_allclose(s[1], task.at(s[0] * 1e-9)[0], atol=1e-12)


def test_stale_estimates_ignored_duplicates_answered():
    with InProcessNode(PlannerNode) as n:
        feed(n.node, 5)
        feed(n.node, 5)
        feed(n.node, 4)
        stamps = [m.header.stamp.nanosec for m in n.sent[topics.DESIRED_TRAJECTORY]]
        assert stamps == [5 * MS, 6 * MS, 5 * MS, 6 * MS]
        assert n.node.faults.counts["stale estimate ignored"] == 1


def test_nan_estimate_never_moves_the_robot():
    with InProcessNode(PlannerNode) as n:
        z = (0.0, 0.0, 0.0)
        msg = convert.estimate_to_msg(0, z, z, z, z, z, np.zeros(6))
        msg.wrench.force.x = float("nan")
        n.node.on_estimate(msg)
        assert n.sent[topics.DESIRED_TRAJECTORY] == []
        assert n.node.faults.counts["rejected estimate"] == 1


def test_missing_classifier_degrades_to_retraction_with_a_log_line(caplog):
    with InProcessNode(
        PlannerNode,
        **planner_params("clamp_chain1", strategy="structure_opening", classify_delay=0.0),
        sync="latest",
    ) as n:
        feed(n.node, 0)
        feed(n.node, 1, F=(0.0, 25.0, 0.0))  # a reaction that needs the class of sample 0
        assert len(n.sent[topics.DESIRED_TRAJECTORY]) == 2 and n.node.cls.waiting is not None
        k, est, t = n.node.cls.waiting
        n.node.cls.waiting = (k, est, t - 1.0)
        n.node.check_classifier()
        assert n.node.cls.up is False
        kinds = [convert.event_from_msg(m).kind for m in n.sent[topics.PLANNER_EVENTS]]
        assert kinds == ["detection", "degraded", "reaction_start"]
        sp = convert.setpoint_from_msg(n.sent[topics.DESIRED_TRAJECTORY][-1])
        assert sp[0] == 2 * MS and sp[4][0] == 1  # reduced stiffness: the retraction runs


def test_lockstep_waits_for_a_live_classifier_and_degrades_once_it_is_gone():
    """Lockstep: a needed classification is waited for as long as the classifier is
    alive (a loaded host), however long; once it has been gone for classifier_timeout the
    planner degrades to retraction only."""
    with InProcessNode(
        PlannerNode,
        **planner_params("clamp_chain1", strategy="structure_opening", classify_delay=0.0),
    ) as n:
        node = n.node
        node.classifier_live.changed(topics.CLASSIFICATION, 1, time.monotonic())
        feed(node, 0)
        feed(node, 1, F=(0.0, 25.0, 0.0))
        k, est, t = node.cls.waiting
        node.cls.waiting = (k, est, t - 60.0)  # a minute: still alive, still waited for
        node.check_classifier()
        assert node.cls.waiting is not None and node.cls.up
        now = time.monotonic()
        node.classifier_live.changed(topics.CLASSIFICATION, 0, now - node.cls_timeout - 0.01)
        node.check_classifier()
        assert node.cls.waiting is None and node.cls.up is False
        kinds = [convert.event_from_msg(m).kind for m in n.sent[topics.PLANNER_EVENTS]]
        assert kinds == ["detection", "degraded", "reaction_start"]


def test_reaction_waits_for_the_classification_and_uses_it():
    with InProcessNode(
        PlannerNode,
        **planner_params("clamp_chain1", strategy="structure_opening", classify_delay=0.0),
    ) as n:
        feed(n.node, 0)
        feed(n.node, 1, F=(0.0, 25.0, 0.0))
        assert n.node.cls.waiting is not None
        n.node.on_classification(convert.classification_to_msg(0, True, 0.9, 0, (0.95, 0.03, 0.02)))
        assert n.node.cls.waiting is None
        ev = [convert.event_from_msg(m) for m in n.sent[topics.PLANNER_EVENTS]]
        assert ev[-1].kind == "reaction_start"
        # clamp_chain1 starts at the home pose, where opening chain 1 cannot act: the class
        # was used, and the retraction added
        (ineffective,) = [e for e in ev if e.kind == "opening_ineffective"]
        assert "chain 1" in ineffective.detail and ev[-1].detail.startswith("retraction")
        assert ineffective.chain == 0 and ineffective.opening < math.radians(0.5)
        assert ev[-1].chain is None and ev[-1].target is not None  # the retraction's target
        assert ev[-1].detail.endswith(", ".join(f"{v:.4g}" for v in ev[-1].target) + "]")


def test_silent_classifier_is_declared_lost_only_while_estimates_flow():
    with InProcessNode(
        PlannerNode,
        **planner_params("clamp_chain1", strategy="structure_opening", classify_delay=0.0),
        sync="latest",
    ) as n:
        node = n.node
        feed(node, 0)
        node.on_classification(convert.classification_to_msg(0, False, 0.1, 0, (0.4, 0.3, 0.3)))
        # the whole graph stops (plant done): silence everywhere is not a lost classifier
        node.watch.last_wall -= 1.0
        node.cls_watch.last_wall -= 1.0
        node.check_classifier()
        assert node.cls.up and not node.cls_watch.lost
        # estimates keep coming, classifications do not: lost, and a contact does not wait
        feed(node, 1)
        node.cls_watch.last_wall -= 1.0
        node.check_classifier()
        assert node.cls_watch.lost and node.cls.up is False
        feed(node, 2, F=(0.0, 25.0, 0.0))  # needs the class: plans at once, degraded
        assert node.cls.waiting is None
        kinds = [convert.event_from_msg(m).kind for m in n.sent[topics.PLANNER_EVENTS]]
        assert kinds == ["detection", "degraded", "reaction_start"]
        node.on_classification(convert.classification_to_msg(2 * MS, True, 0.9, 0, (1, 0, 0)))
        assert node.cls.up and not node.cls_watch.lost


def test_with_a_classify_delay_it_waits_for_the_class_of_the_decision_sample():
    """Default classify_delay (5 ms): detection at sample 1 retracts without waiting; the
    step of sample 6 waits for the class of sample 5 and uses it."""
    with InProcessNode(
        PlannerNode, **planner_params("clamp_chain1", strategy="structure_opening")
    ) as n:
        node = n.node
        feed(node, 0)
        for k in range(1, 6):
            feed(node, k, F=(0.0, 25.0, 0.0))
            assert node.cls.waiting is None, k
        feed(node, 6, F=(0.0, 25.0, 0.0))
        assert node.cls.waiting is not None and node.cls.waiting[0] == 6
        node.on_classification(convert.classification_to_msg(5 * MS, True, 0.9, 0, (1, 0, 0)))
        assert node.cls.waiting is None
        ev = [convert.event_from_msg(m) for m in n.sent[topics.PLANNER_EVENTS]]
        kinds = [e.kind for e in ev]
        assert kinds[:2] == ["detection", "reaction_start"] and ev[1].detail.startswith(
            "retraction"
        )
        # the home pose: the opening of chain 1 cannot act, so the class was read and said so
        (ineffective,) = [e for e in ev if e.kind == "opening_ineffective"]
        assert "chain 1" in ineffective.detail
