"""The robot drawing (figures): links where the kinematics puts them."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from prr_model.draw import draw_robot
from prr_model.kinematics import Kinematics
from prr_model.params import load_params


def test_links_are_drawn_at_the_joints_of_the_pose():
    params = load_params()
    x = np.array([0.05, -0.03, np.deg2rad(8.0)])
    fig, ax = plt.subplots()
    try:
        cfg = draw_robot(ax, params, x, obstacles=[((0.1, 0.1), 0.02)])
        ref = Kinematics(params).inverse(x, check=False)
        lines = [np.column_stack(line.get_data()) for line in ax.lines]
        assert len(lines) == 6  # link 1 and link 2 of each chain
        for i in range(3):
            np.testing.assert_allclose(lines[2 * i], [ref.A[i], ref.B[i]], atol=1e-12)
            np.testing.assert_allclose(lines[2 * i + 1], [ref.B[i], ref.C[i]], atol=1e-12)
        np.testing.assert_allclose(cfg.x, x)
        # joints (3 x 3 circles), platform disc and triangle, one obstacle
        assert len(ax.patches) >= 9 + 2 + 1
        assert len(ax.texts) == 6  # the A_i and elbow labels
    finally:
        plt.close(fig)
