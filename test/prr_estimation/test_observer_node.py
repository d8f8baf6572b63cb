"""The momentum_observer node: stamps, duplicates, bad input, parameters (in-process)."""

import numpy as np
import pytest
from helpers.ros import InProcessNode

from prr_estimation.observer_node import ObserverNode
from prr_model.kinematics import Kinematics
from prr_msgs_py import convert, topics
from prr_runtime.node_tools import ParameterError


def js(params, k, x=(0.0, 0.0, 0.0), nan=False):
    cfg = Kinematics(params).inverse(np.asarray(x))
    q = np.concatenate([cfg.qa, cfg.qp])
    msg = convert.joint_state_to_msg(k * 1_000_000, q, np.zeros(6), np.zeros(6))
    if nan:
        msg.position[1] = float("nan")
    return msg


def test_outputs_are_stamped_with_their_sample(params):
    with InProcessNode(ObserverNode) as n:
        for k in range(3):
            n.node.on_joint_state(js(params, k, (0.01 * k, 0.0, 0.0)))
        poses = n.sent[topics.EST_PLATFORM_POSE]
        wrenches = n.sent[topics.EST_EXTERNAL_WRENCH]
        assert [convert.pose_from_msg(m)[0] for m in poses] == [0, 1_000_000, 2_000_000]
        np.testing.assert_allclose(convert.pose_from_msg(poses[2])[1], [0.02, 0.0, 0.0], atol=1e-12)
        assert [m.header.frame_id for m in wrenches] == ["platform_aligned"] * 3
        assert len(n.sent[topics.EST_PLATFORM_TWIST]) == 3


def test_stale_out_of_order_and_bad_samples_are_ignored_and_counted(params):
    with InProcessNode(ObserverNode) as n:
        n.node.on_joint_state(js(params, 5))
        n.node.on_joint_state(js(params, 3))  # out of order
        n.node.on_joint_state(js(params, 6, nan=True))  # NaN
        bad = js(params, 7)
        bad.name = list(bad.name[:5]) + ["bogus"]
        n.node.on_joint_state(bad)  # wrong names
        n.node.on_joint_state(js(params, 8, x=(0.0, 0.0, 0.0)))
        stamps = [convert.wrench_from_msg(m)[0] for m in n.sent[topics.EST_EXTERNAL_WRENCH]]
        assert stamps == [5_000_000, 8_000_000]
        counts = n.node.faults.counts
        assert counts["stale joint state ignored"] == 1
        assert counts["rejected joint state"] == 2
        for m in n.sent[topics.EST_EXTERNAL_WRENCH]:
            assert np.all(np.isfinite(convert.wrench_from_msg(m)[1]))


def test_duplicate_sample_is_answered_again_without_recomputing(params):
    with InProcessNode(ObserverNode) as n:
        n.node.on_joint_state(js(params, 0))
        n.node.on_joint_state(js(params, 0))
        w = n.sent[topics.EST_EXTERNAL_WRENCH]
        assert len(w) == 2 and w[0] == w[1]
        assert n.node.observer.samples == 1


@pytest.mark.parametrize(
    "params, name",
    [({"gain": [20.0, -1.0, 20.0]}, "gain"), ({"coulomb_eps": 0.0}, "coulomb_eps")],
)
def test_out_of_range_parameters_refuse_to_start(params, name):
    with pytest.raises(ParameterError, match=name):
        with InProcessNode(ObserverNode, **params):
            pass
