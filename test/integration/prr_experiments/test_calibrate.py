"""Free-motion runs for the detection thresholds: valid paths, and no false detection."""

import numpy as np

from prr_experiments.calibrate import _detections, _floor, free_motion_scenario, path_in_workspace
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.planner import ReactionConfig


def test_free_motion_paths_stay_in_the_workspace():
    kin = Kinematics(load_params())
    for seed in (0, 1, 2, 1000, 1001):
        sc = free_motion_scenario(seed)
        poses = np.vstack([sc.start_pose, sc.task.waypoints])
        assert path_in_workspace(kin, poses)
        assert sc.partner is None and sc.realism.quantization and sc.realism.cogging > 0
    assert free_motion_scenario(3).task.speed == 0.42
    outside = np.array([[0.0, 0.0, 0.0], [0.40, 0.30, np.radians(10.0)]])
    assert not path_in_workspace(kin, outside)


def test_shipped_thresholds_hold_free_motion_at_0_42_m_per_s():
    """Two of the validation runs: no detection, and the floor is well under the thresholds."""
    detection = ReactionConfig().detection
    for seed in (1000, 1003):
        n, worst = _detections((seed, detection))
        assert n == 0 and worst < 0.9, (seed, n, worst)
    floor = _floor(3)
    assert np.all(floor < detection.base()), floor
