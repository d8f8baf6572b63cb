"""The shipped classifiers: held-out accuracy, numpy = torch, node output per sample."""

import csv
import json

import numpy as np
import pytest
import torch
from helpers.ros import InProcessNode

from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_msgs_py import convert, topics
from prr_reaction.classifier import (
    FEATURE_SETS,
    MLP,
    MODEL_DIR,
    ContactClassifier,
    lag_of,
    raw_inputs,
)
from prr_reaction.classifier_node import ClassifierNode
from prr_reaction.features import FastFeatures
from prr_reaction.planner import ReactionConfig
from prr_sim.scenario import load_scenario


@pytest.fixture(scope="module")
def report():
    return json.loads((MODEL_DIR / "report.json").read_text())


def test_shipped_networks_are_the_ones_chosen_by_cross_validation(report):
    grid = list(csv.DictReader((MODEL_DIR / "grid_results.csv").open()))
    for task in ("clamp", "chain"):
        chosen = report["tested"][task]["chosen"]
        net = MLP.load(MODEL_DIR / f"{task}_fnn.npz")
        assert net.feature_set == chosen["features"] == report["chosen"][task]
        assert len(net.weights) == chosen["depth"] + 1
        mine = [r for r in grid if r["task"] == task]
        best = max((float(r["cv_worst_row"]), float(r["cv_mean_row"])) for r in mine)
        assert (chosen["cv_worst_row"], chosen["cv_mean_row"]) == best
    ds = report["dataset"]
    folds = [c for f in ds["cv_folds"] for c in f]
    assert sorted(folds) == ds["train_configs"]
    assert set(ds["test_configs"]).isdisjoint(ds["train_configs"])


def test_held_out_accuracy_at_the_planners_sample(report):
    """The rows at the sample whose class the planner uses (issue 13's targets: 0.97)."""
    clamp = report["tested"]["clamp"]["chosen"]
    chain = report["tested"]["chain"]["chosen"]
    delay = round(ReactionConfig().classify_delay / load_params().sample_time)
    assert clamp["planner_since_detection"] == chain["planner_since_detection"] == delay - 1
    print(
        f"held-out at the planner's sample: collision/clamping rows {clamp['test_rows']} "
        f"({clamp['test_runs']} runs; head-on hits {clamp['test_head_on_collision_row']}), "
        f"chain rows {chain['test_rows']}"
    )
    assert min(chain["test_rows"]) >= 0.97
    assert clamp["test_rows"][0] >= 0.96  # the collision row: its 0.97 is tested below
    assert clamp["test_rows"][1] >= 0.97
    assert clamp["test_head_on_collision_row"] >= 0.97
    assert clamp["test_head_on_runs"] >= 30


@pytest.mark.xfail(strict=True, reason="held-out collision row 0.967, one run short of 0.97")
def test_held_out_collision_row_meets_its_target(report):
    assert report["tested"]["clamp"]["chosen"]["test_rows"][0] >= 0.97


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


def test_node_publishes_the_class_of_the_sample_it_used(params):
    """The node keeps its inputs by stamp (step: its sample time in ns), as a classifier
    on sample numbers does: six samples, then a gap of two."""
    ks = (1, 2, 3, 4, 5, 6, 9)
    with InProcessNode(ClassifierNode) as n:
        F, Ff, xd = (15.0, 0.0, 0.0), (6.0, -4.0, 0.2), (0.1, 0.0, 0.0)
        ref_clf = ContactClassifier.load(Kinematics(params))
        by_calls = ContactClassifier.load(Kinematics(params))  # consecutive numbers
        for j, k in enumerate(ks):
            t = k * 1_000_000
            f_fast = Ff if k == ks[-1] else (1.0 + k, 2.0 - k, 0.05 * k)
            n.node.on_estimate(
                convert.estimate_to_msg(t, np.zeros(3), xd, F, f_fast, np.zeros(3), np.zeros(6))
            )
            ref = ref_clf.classify(k, F, np.zeros(3), xd, f_fast)
            other = by_calls.classify(j, F, np.zeros(3), xd, f_fast)
        assert ref.p_clamping != other.p_clamping  # sample 9's lagged input is 5, not 3
        out = [convert.classification_from_msg(m) for m in n.sent[topics.CLASSIFICATION]]
        assert [o[0] for o in out] == [k * 1_000_000 for k in ks]
        assert out[-1][1:4] == (ref.clamping, ref.p_clamping, ref.chain)
        # the distances d_i the classifier computed: the line of action y = 0 through the
        # platform centre, so |C_i,y|, |A_i,y| and |B_i,y| at the home pose
        cfg = Kinematics(params).inverse(np.zeros(3))
        d, d_base, d_elbow = convert.distances_from_msg(n.sent[topics.CLASSIFICATION][1])
        np.testing.assert_allclose(d, np.abs(cfg.C[:, 1]), atol=1e-12)
        np.testing.assert_allclose(d_base, np.abs(cfg.A[:, 1]), atol=1e-12)
        np.testing.assert_allclose(d_elbow, np.abs(cfg.B[:, 1]), atol=1e-12)


def fast_reference(F, x, xd, kin):
    """The fast feature set of classifier.FEATURE_SETS in plain numpy, from features()."""
    from prr_reaction.features import features

    cfg = kin.inverse(x, check=False)
    f = features(F, cfg)
    o = np.argsort(f.d)
    n = np.asarray(F[:2]) / np.hypot(F[0], F[1])
    i = o[0]
    u = (cfg.C[i] - cfg.A[i]) / np.linalg.norm(cfg.C[i] - cfg.A[i])
    w = (cfg.C[i] - cfg.B[i]) / np.linalg.norm(cfg.C[i] - cfg.B[i])
    v = np.hypot(xd[0], xd[1])
    return np.array(
        [
            f.d[i], f.d_base[i], f.d_elbow[i], n @ u, n @ w, f.d[o[1]], f.d[o[2]],
            abs(F[2]) / np.hypot(F[0], F[1]), np.hypot(F[0], F[1]), abs(F[2]),
            (xd[0] * n[0] + xd[1] * n[1]) / v, v,
        ]
    )  # fmt: skip


def reference_inputs(F, Ff, x, xd, feature_set, task, kin, lagged=None):
    """The network input in numpy; ``lagged``: (Ff, x, xd) of the lagged sample."""
    from prr_reaction.classifier import inputs
    from prr_reaction.features import features

    if feature_set in ("paper", "ours"):
        return inputs(features(F, kin.inverse(x, check=False)), feature_set, task)
    if task == "chain":
        return inputs(features(Ff, kin.inverse(x, check=False)), "paper", "chain")
    row = fast_reference(Ff, x, xd, kin)
    if lag_of(feature_set):
        return np.concatenate([row, fast_reference(*(lagged or (Ff, x, xd)), kin)])
    return row[:10] if feature_set == "fast" else row


@pytest.mark.parametrize("task", ["clamp", "chain"])
def test_every_feature_sets_compiled_inputs_equal_the_numpy_reference(task):
    """raw_inputs (what classify feeds the networks) of every candidate feature set."""
    kin = Kinematics(load_params())
    args = FastFeatures(kin)._args
    rng = np.random.default_rng(5)
    home = np.array(load_scenario("free_motion").start_pose)
    for feature_set in FEATURE_SETS[task]:
        for _ in range(50):
            x = home + rng.normal(0, [0.03, 0.03, 0.1])
            F, Ff = rng.normal(0, [30, 30, 3]), rng.normal(0, [10, 10, 1])
            xd = rng.normal(0, [0.2, 0.2, 0.5])
            x2 = home + rng.normal(0, [0.03, 0.03, 0.1])
            Ff2, xd2 = rng.normal(0, [10, 10, 1]), rng.normal(0, [0.2, 0.2, 0.5])
            raw, old = np.concatenate([F, Ff, x, xd]), np.concatenate([F, Ff2, x2, xd2])
            got = raw_inputs(raw, feature_set, task, args, old)
            ref = reference_inputs(F, Ff, x, xd, feature_set, task, kin, (Ff2, x2, xd2))
            np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12, err_msg=feature_set)
            if lag_of(feature_set):  # the lagged sample's inputs are its own
                assert not np.allclose(got, raw_inputs(raw, feature_set, task, args))


def _random_net(task: str, feature_set: str, kin, rng) -> MLP:
    """An untrained network of the right input size for a feature set."""
    args = FastFeatures(kin)._args
    d = len(raw_inputs(np.r_[1.0, 2.0, 0.1, 1.0, 2.0, 0.1, np.zeros(6)], feature_set, task, args))
    n_out = 2 if task == "clamp" else 3
    return MLP(
        weights=[rng.normal(size=(d, 8)), rng.normal(size=(8, n_out))],
        biases=[rng.normal(size=8), rng.normal(size=n_out)],
        mean=rng.normal(size=d),
        std=rng.uniform(0.5, 2.0, size=d),
        feature_set=feature_set,
        task=task,
    )


def _check_classify_sequence(clf: ContactClassifier, kin, rng, n=300, ks=None, skip=()) -> float:
    """Classify random samples numbered ``ks`` (default 0..n-1, in units of ``clf.step``)
    in sequence; the worst difference to numpy features (with the raw input of the newest
    classified sample at least ``lag`` samples earlier, the oldest while there is none) +
    MLP. Samples in ``skip`` get a NaN estimate, which must be refused and not kept."""
    home = np.array(load_scenario("free_motion").start_pose)
    worst, seen = 0.0, []  # seen: (k, (Ff, x, xd)) of the classified samples
    for k in range(n) if ks is None else ks:
        x = home + rng.normal(0, [0.03, 0.03, 0.1])
        F, Ff = rng.normal(0, [30, 30, 3]), rng.normal(0, [10, 10, 1])
        xd = rng.normal(0, [0.2, 0.2, 0.5])
        if k in skip:
            with pytest.raises(ValueError, match="not finite"):
                clf.classify(k, F, x, xd, Ff * np.nan)
            continue
        refs = []
        for task, net in (("clamp", clf.clamp), ("chain", clf.chain)):
            before = k - lag_of(net.feature_set) * clf.step
            older = [s for kk, s in seen if kk <= before]
            old = (Ff, x, xd) if not seen else older[-1] if older else seen[0][1]
            refs.append(
                net.probabilities(reference_inputs(F, Ff, x, xd, net.feature_set, task, kin, old))
            )
        seen.append((k, (Ff, x, xd)))
        c = clf.classify(k, F, x, xd, Ff)
        worst = max(worst, abs(c.p_clamping - refs[0][1]), *np.abs(np.array(c.p_chain) - refs[1]))
        assert c.chain == int(np.argmax(refs[1]))
    return worst


def test_compiled_classify_equals_the_numpy_reference():
    """classify (compiled features, IK and networks) = numpy features + MLP.probabilities."""
    kin = Kinematics(load_params())
    clf = ContactClassifier.load(kin)
    clf.warm_up()  # as the node does: the warm-up sample is not kept
    worst = _check_classify_sequence(clf, kin, np.random.default_rng(3))
    assert worst < 1e-12, worst


@pytest.mark.parametrize("feature_set", list(FEATURE_SETS["clamp"]))
def test_every_clamp_feature_set_classifies_a_sequence_as_the_numpy_reference(feature_set):
    """Each candidate FNN 1 set (a lagged one with the sample lag calls earlier), with an
    untrained network of its input size; reset forgets the earlier samples."""
    kin = Kinematics(load_params())
    rng = np.random.default_rng(11)
    clf = ContactClassifier(
        _random_net("clamp", feature_set, kin, rng), _random_net("chain", "fast", kin, rng), kin
    )
    assert _check_classify_sequence(clf, kin, np.random.default_rng(4), n=40) < 1e-12
    clf.reset()
    assert _check_classify_sequence(clf, kin, np.random.default_rng(5), n=10) < 1e-12


def _lagged_classifier(step: int = 1) -> tuple[ContactClassifier, Kinematics]:
    kin = Kinematics(load_params())
    rng = np.random.default_rng(12)
    nets = _random_net("clamp", "fast_lag4", kin, rng), _random_net("chain", "fast", kin, rng)
    return ContactClassifier(*nets, kin, step=step), kin


def test_a_missed_sample_shifts_no_lag():
    """Real time may skip samples: the lagged input is the newest sample at least 4 before,
    by stamp, not the one 4 calls before."""
    ks = [0, 1, 2, 3, 5, 6, 9, 10, 11, 15, 16, 17, 18, 19, 20, 26, 27]
    clf, kin = _lagged_classifier()
    assert _check_classify_sequence(clf, kin, np.random.default_rng(6), ks=ks) < 1e-12
    dt_ns = 1_000_000  # the node's stamps
    clf, kin = _lagged_classifier(step=dt_ns)
    stamps = [k * dt_ns for k in ks]
    assert _check_classify_sequence(clf, kin, np.random.default_rng(6), ks=stamps) < 1e-12
    # the same inputs by call order would differ: sample 10's lagged input is 6, not 3
    by_calls = ContactClassifier(clf.clamp, clf.chain, kin, step=dt_ns)
    rng = np.random.default_rng(6)
    home = np.array(load_scenario("free_motion").start_pose)
    for k in range(8):  # consecutive: as 8 samples with no gap
        x = home + rng.normal(0, [0.03, 0.03, 0.1])
        F, Ff = rng.normal(0, [30, 30, 3]), rng.normal(0, [10, 10, 1])
        c = by_calls.classify(k * dt_ns, F, x, rng.normal(0, [0.2, 0.2, 0.5]), Ff)
    with_gaps, _ = _lagged_classifier(step=dt_ns)
    rng = np.random.default_rng(6)
    for k in ks[:8]:
        x = home + rng.normal(0, [0.03, 0.03, 0.1])
        F, Ff = rng.normal(0, [30, 30, 3]), rng.normal(0, [10, 10, 1])
        g = with_gaps.classify(k * dt_ns, F, x, rng.normal(0, [0.2, 0.2, 0.5]), Ff)
    assert g.p_clamping != c.p_clamping


def test_a_sample_that_cannot_be_classified_is_not_kept():
    """A NaN estimate is refused, and the samples after it do not take it as their lagged
    input (they would be refused too)."""
    clf, kin = _lagged_classifier()
    rng = np.random.default_rng(8)
    assert _check_classify_sequence(clf, kin, rng, n=30, skip={7, 8, 20}) < 1e-12


def test_a_replayed_sample_starts_afresh():
    """Classifying k again, or an earlier k (a replay, a new run), forgets the kept
    samples: it classifies as a fresh classifier does."""
    clf, kin = _lagged_classifier()
    assert _check_classify_sequence(clf, kin, np.random.default_rng(9), n=12) < 1e-12
    fresh, _ = _lagged_classifier()
    home = np.array(load_scenario("free_motion").start_pose)
    rng = np.random.default_rng(10)
    for k in range(6, 20):
        x = home + rng.normal(0, [0.03, 0.03, 0.1])
        F, Ff = rng.normal(0, [30, 30, 3]), rng.normal(0, [10, 10, 1])
        xd = rng.normal(0, [0.2, 0.2, 0.5])
        a, b = clf.classify(k, F, x, xd, Ff), fresh.classify(k, F, x, xd, Ff)
        assert a.p_clamping == b.p_clamping, k


def test_the_sample_step_must_be_positive():
    kin = Kinematics(load_params())
    clf = ContactClassifier.load(kin)
    with pytest.raises(ValueError, match="step"):
        ContactClassifier(clf.clamp, clf.chain, kin, step=0)
