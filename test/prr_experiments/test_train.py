"""The classifier training's own pieces (torch), on small synthetic data."""

import numpy as np
import pytest

from prr_experiments.train import balanced, balanced_accuracy, confusion, rows_at, train_net


@pytest.fixture(autouse=True)
def one_torch_thread():
    """As train.main: small networks train faster on one thread of the shared cores."""
    import torch

    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


def test_balanced_takes_equal_numbers_of_each_class_without_repeats():
    y = np.array([0] * 50 + [1] * 7 + [2] * 20)
    idx = np.arange(len(y))
    pick = balanced(idx, y, np.random.default_rng(1))
    assert sorted(np.bincount(y[pick]).tolist()) == [7, 7, 7]
    assert len(set(pick.tolist())) == len(pick)
    assert len(balanced(idx, y, np.random.default_rng(1), cap=3)) == 9


def test_confusion_rows_are_normalised_and_the_balanced_accuracy_is_their_mean():
    C = confusion([0, 0, 0, 1, 1], [0, 0, 1, 1, 1], 2)
    np.testing.assert_allclose(C, [[2 / 3, 1 / 3], [0.0, 1.0]])
    assert balanced_accuracy(C) == pytest.approx((2 / 3 + 1.0) / 2)
    assert confusion([0], [0], 3)[2].tolist() == [0.0, 0.0, 0.0]  # an empty class row


def test_a_trained_network_separates_separable_classes_and_is_reproducible():
    rng = np.random.default_rng(0)
    X = np.vstack([rng.normal(-2.0, 0.5, (200, 2)), rng.normal(2.0, 0.5, (200, 2))])
    X[:, 1] *= 100.0  # different scales: the network normalises its inputs
    y = np.array([0] * 200 + [1] * 200)
    net = train_net(X, y, 2, depth=1, width=8, l2=1e-4, epochs=10)
    assert rows_at(net, X, y, 2, np.arange(len(y))) == [1.0, 1.0]
    again = train_net(X, y, 2, depth=1, width=8, l2=1e-4, epochs=10)
    for a, b in zip(net.weights, again.weights, strict=True):
        np.testing.assert_array_equal(a, b)  # fixed seeds
    p = net.probabilities(X[:3])
    np.testing.assert_allclose(p.sum(axis=1), 1.0, rtol=1e-12)


def _synthetic_task(rng, n_cfg=30, runs=12, window=range(-1, 9)):
    """A TaskData of two separable classes on every configuration, one row per sample."""
    from prr_experiments.train import TaskData

    rows = [(c, r, s) for c in range(n_cfg) for r in range(runs) for s in window]
    cfg, run, since = (np.array(v) for v in zip(*rows, strict=True))
    y = run % 2
    td = TaskData.__new__(TaskData)
    td.task, td.n_cls, td.y = "clamp", 2, y
    td.mask = np.ones(len(y), bool)
    td.cfg, td.since = cfg, since
    td.extra = np.zeros(len(y), bool)
    td.head_on = np.zeros(len(y), bool)
    td.near = np.abs(since - 4) <= 4
    td.X = {"paper": np.column_stack([2.0 * y - 1.0 + 0.3 * rng.normal(size=len(y)), cfg])}
    td.valid = {"paper": np.ones(len(y), bool)}
    return td


def test_the_folds_split_the_training_configurations_and_leave_the_test_ones_out():
    from prr_experiments.dataset import TEST_CONFIGS, TRAIN_CONFIGS
    from prr_experiments.train import FOLDS

    flat = [c for f in FOLDS for c in f]
    assert sorted(flat) == sorted(TRAIN_CONFIGS)  # each training configuration once
    assert not set(flat) & set(TEST_CONFIGS)
    assert len(FOLDS) >= 4


def test_the_first_configurations_stay_when_more_are_drawn():
    """The fresh test configurations are added after the earlier ones, which stay."""
    from prr_experiments.dataset import N_CONFIGS, TEST_CONFIGS, TRAIN_CONFIGS, configurations

    np.testing.assert_array_equal(configurations(24), configurations(N_CONFIGS)[:24])
    assert sorted(TRAIN_CONFIGS + TEST_CONFIGS) == list(range(N_CONFIGS))
    assert min(TEST_CONFIGS) >= 24  # 18-23 were opened by the previous test


def test_a_lagged_row_is_the_same_runs_row_lag_samples_earlier():
    from prr_experiments.train import lagged_rows

    case = np.array([7, 7, 7, 7, 9, 9, 9])
    since = np.array([-2, -1, 0, 1, -1, 0, 1])
    X = np.arange(7.0)[:, None] * np.ones((1, 12))
    data = {"X": X, "case": case, "since_detection": since}
    L, ok = lagged_rows(data, 2)
    assert ok.tolist() == [False, False, True, True, False, False, True]
    assert L[:, 0].tolist() == [0.0, 1.0, 0.0, 1.0, 4.0, 5.0, 4.0]  # no other run's rows
    L0, ok0 = lagged_rows(data, 0)
    assert ok0.all() and np.array_equal(L0, X)


def test_cross_validation_never_reads_a_test_configuration():
    from prr_experiments.dataset import TEST_CONFIGS
    from prr_experiments.train import cross_validate

    td = _synthetic_task(np.random.default_rng(0))
    cand = {"features": "paper", "depth": 1, "width": 4, "l2": 1e-4}
    cand |= {"collision_weight": 1.0, "extra": False}
    clean = cross_validate(td, cand)
    assert clean["cv_worst_row"] > 0.9
    assert clean["cv_runs"] == 24 * 12  # one sample per run of the training configurations
    test = np.isin(td.cfg, TEST_CONFIGS)
    td.X["paper"][test] = np.nan  # a read of the test set would spoil every score
    td.y = np.where(test, 1, td.y)
    assert cross_validate(td, cand) == clean


def test_the_choice_is_the_best_worst_row_then_the_best_mean_row():
    from prr_experiments.train import choose

    results = [
        {"task": "clamp", "features": "a", "cv_worst_row": 0.95, "cv_mean_row": 0.97},
        {"task": "clamp", "features": "b", "cv_worst_row": 0.96, "cv_mean_row": 0.96},
        {"task": "clamp", "features": "c", "cv_worst_row": 0.96, "cv_mean_row": 0.965},
        {"task": "chain", "features": "d", "cv_worst_row": 1.0, "cv_mean_row": 1.0},
    ]
    assert choose("clamp", results)["features"] == "c"
    assert choose("chain", results)["features"] == "d"
