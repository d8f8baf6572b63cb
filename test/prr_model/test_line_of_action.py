"""The line of action of a planar wrench (eq. 13-14)."""

import numpy as np

from prr_model.line_of_action import direction, lever


def test_the_lever_is_the_point_of_the_line_nearest_the_reference():
    # a force of (0, 10) N acting at (0.2, 0) m from the centre gives m_z = 2 N m
    F = (0.0, 10.0, 2.0)
    r = lever(F)
    np.testing.assert_allclose(r, [0.2, 0.0], atol=1e-15)
    np.testing.assert_allclose(direction(F), [0.0, 1.0])
    # any point of the line gives the same moment: r x f = m_z
    for lam in (-1.0, 0.3, 2.0):
        p = r + lam * direction(F)
        assert abs(p[0] * F[1] - p[1] * F[0] - F[2]) < 1e-12


def test_no_line_below_the_minimum_force():
    assert not lever((0.3, 0.4, 1.0), min_force=1.0).any()  # |f| = 0.5 N
    assert not direction((0.3, 0.4, 1.0), min_force=1.0).any()
    assert not lever((0.0, 0.0, 1.0)).any() and not direction((0.0, 0.0, 1.0)).any()
    np.testing.assert_allclose(direction((3.0, 4.0, 0.0), min_force=1.0), [0.6, 0.8])
