"""The observer's compiled detection filter and joint torques against numpy."""

import numpy as np
import pytest

from prr_estimation.observer import _detection_filter_and_torques


def test_filter_and_torques_equal_numpy_bit_for_bit():
    rng = np.random.default_rng(11)
    for _ in range(500):
        JT, F, F_det = rng.normal(size=(3, 3)), rng.normal(size=(2, 3)) * 30, rng.normal(size=3)
        alpha = float(rng.uniform(0.01, 1.0))
        want_det = F_det + alpha * (F[1] - F_det)
        want = np.linalg.solve(JT, np.stack([F[0], want_det]).T).T
        out = np.empty((2, 3))
        _detection_filter_and_torques(JT, F, F_det, alpha, out)
        assert np.array_equal(F_det, want_det) and np.array_equal(out, want)


def test_filter_and_torques_of_a_non_finite_input_are_nan_and_a_singular_one_raises():
    out = np.empty((2, 3))
    F = np.ones((2, 3))
    F[0, 1] = np.nan
    _detection_filter_and_torques(np.eye(3), F, np.zeros(3), 0.5, out)
    assert np.isnan(out).all()
    with pytest.raises(np.linalg.LinAlgError):
        _detection_filter_and_torques(np.zeros((3, 3)), np.ones((2, 3)), np.zeros(3), 0.5, out)
