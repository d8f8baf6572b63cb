"""The classifier training's own pieces (torch), on small synthetic data."""

import numpy as np
import pytest

from prr_experiments.train import balanced, balanced_accuracy, confusion, rows_at, train_net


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
