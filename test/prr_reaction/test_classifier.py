"""The shipped classifiers: held-out accuracy, numpy = torch, node output per sample."""

import json

import numpy as np
import pytest
import torch
from helpers.ros import InProcessNode

from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_msgs_py import convert, topics
from prr_reaction.classifier import MLP, MODEL_DIR, ContactClassifier
from prr_reaction.classifier_node import ClassifierNode
from prr_sim.scenario import load_scenario


@pytest.fixture(scope="module")
def report():
    return json.loads((MODEL_DIR / "report.json").read_text())


def test_held_out_accuracy_meets_the_targets(report):
    ours = report["ours"]
    clamp = np.array(ours["clamp"]["test_confusion"])
    chain = np.array(ours["chain"]["test_confusion"])
    print(f"held-out: clamp rows {np.diag(clamp)}, chain rows {np.diag(chain)}")
    assert ours["clamp"]["test_balanced_accuracy"] >= 0.95
    assert ours["chain"]["test_balanced_accuracy"] >= 0.97
    assert set(report["dataset"]["test_configs"]).isdisjoint(report["dataset"]["train_configs"])


def test_numpy_forward_equals_torch():
    net = MLP.load(MODEL_DIR / "clamp_fnn.npz")
    layers = []
    for i, (W, b) in enumerate(zip(net.weights, net.biases, strict=True)):
        lin = torch.nn.Linear(*W.shape).double()
        lin.weight.data = torch.tensor(W.T)
        lin.bias.data = torch.tensor(b)
        layers.append(lin)
        if i < len(net.weights) - 1:
            layers.append(torch.nn.Tanh())
    seq = torch.nn.Sequential(*layers)
    x = np.random.default_rng(0).normal(
        size=(50, W.shape[0] if len(net.weights) == 1 else net.weights[0].shape[0])
    )
    ref = torch.softmax(seq(torch.tensor((x - net.mean) / net.std)), dim=1).detach().numpy()
    np.testing.assert_allclose(net.probabilities(x), ref, rtol=1e-10, atol=1e-12)


def test_classifies_a_clamp_force_as_clamping(params):
    kin = Kinematics(params)
    clf = ContactClassifier.load(kin)
    cfg = kin.inverse(np.zeros(3))
    for i in range(3):
        # a force along A_i -> C_i through C_i: what a clamping of chain i looks like
        u = (cfg.C[i] - cfg.A[i]) / np.linalg.norm(cfg.C[i] - cfg.A[i])
        f = 20.0 * u
        rho = cfg.C[i] - cfg.x[:2]
        F = np.array([f[0], f[1], rho[0] * f[1] - rho[1] * f[0]])
        c = clf.classify(0, F, np.zeros(3))
        assert c.clamping and c.chain == i, (i, c)


def test_node_publishes_the_class_of_the_sample_it_used(params):
    with InProcessNode(ClassifierNode) as n:
        for k in (3, 4):
            n.node.on_estimate(
                "wrench",
                convert.wrench_from_msg,
                convert.wrench_to_msg(k * 1_000_000, (15.0, 0.0, 0.0)),
            )
            n.node.on_estimate(
                "pose", convert.pose_from_msg, convert.pose_to_msg(k * 1_000_000, (0.0, 0.0, 0.0))
            )
        sent = n.sent[topics.CLASSIFICATION]
        out = [convert.classification_from_msg(m) for m in sent]
        assert [o[0] for o in out] == [3_000_000, 4_000_000]
        ref = ContactClassifier.load(Kinematics(params)).classify(4, (15.0, 0.0, 0.0), np.zeros(3))
        assert out[1][1:4] == (ref.clamping, ref.p_clamping, ref.chain)
        # the distances d_i the classifier computed: the line of action y = 0 through the
        # platform centre, so |C_i,y|, |A_i,y| and |B_i,y| at the home pose
        cfg = Kinematics(params).inverse(np.zeros(3))
        d, d_base, d_elbow = convert.distances_from_msg(sent[1])
        np.testing.assert_allclose(d, np.abs(cfg.C[:, 1]), atol=1e-12)
        np.testing.assert_allclose(d_base, np.abs(cfg.A[:, 1]), atol=1e-12)
        np.testing.assert_allclose(d_elbow, np.abs(cfg.B[:, 1]), atol=1e-12)


def test_compiled_classify_equals_the_numpy_reference():
    """classify (compiled features, IK and networks) = features() + MLP.probabilities."""
    from prr_reaction.classifier import inputs
    from prr_reaction.features import features

    kin = Kinematics(load_params())
    clf = ContactClassifier.load(kin)
    rng = np.random.default_rng(3)
    home = np.array(load_scenario("free_motion").start_pose)
    worst = 0.0
    for _ in range(300):
        x = home + rng.normal(0, [0.03, 0.03, 0.1])
        F = rng.normal(0, [30, 30, 3])
        f = features(F, kin.inverse(x, check=False))
        p_ref = clf.clamp.probabilities(inputs(f, clf.clamp.feature_set, "clamp"))[1]
        chain_ref = clf.chain.probabilities(inputs(f, clf.chain.feature_set, "chain"))
        c = clf.classify(0, F, x)
        worst = max(worst, abs(c.p_clamping - p_ref), *np.abs(np.array(c.p_chain) - chain_ref))
        assert c.chain == int(np.argmax(chain_ref))
    assert worst < 1e-12, worst
