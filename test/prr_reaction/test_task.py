"""The planner's task as values and as its parameters."""

import math

import numpy as np
import pytest

from prr_reaction.planner import ReactionConfig, reaction_from_dict
from prr_reaction.task import (
    DEFAULT_SPEED,
    REACTION_DETECTION_PREFIX,
    Task,
    planner_parameters,
    pose_from_deg,
    pose_to_deg,
    task_from_values,
)
from prr_reaction.trajectory import Limits


def test_defaults_are_the_trajectory_limits():
    t = task_from_values([])
    lim = Limits()
    assert (t.speed, t.angular_speed, t.acceleration, t.jerk) == (
        lim.speed,
        lim.angular_speed,
        lim.acceleration,
        lim.jerk,
    )
    assert t.waypoints.shape == (0, 3) and DEFAULT_SPEED == lim.speed


def test_waypoints_come_flat_or_nested_in_degrees():
    nested = task_from_values([[0.1, 0.0, 10.0], [0.0, 0.05, -5.0]], speed=0.3)
    flat = task_from_values([0.1, 0.0, 10.0, 0.0, 0.05, -5.0], speed=0.3)
    np.testing.assert_array_equal(nested.waypoints, flat.waypoints)
    assert flat.waypoints[0, 2] == pytest.approx(math.radians(10.0))


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        ({"waypoints_deg": [0.1, 0.2]}, "triples"),
        ({"waypoints_deg": [0.1, float("nan"), 0.0]}, r"waypoints\[0\]"),
        ({"waypoints_deg": [], "speed": 0.0}, "speed must be positive"),
        ({"waypoints_deg": [], "speed": 3.0}, r"speed must be in \(0, 2\]"),
        ({"waypoints_deg": [], "jerk": "fast"}, "jerk must be a number"),
        ({"waypoints_deg": [], "acceleration": float("inf")}, "acceleration must be positive"),
    ],
)
def test_bad_values_are_refused_by_name(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        task_from_values(**kwargs)


def test_poses_round_trip_through_degrees():
    x = pose_from_deg([0.1, -0.2, 30.0], "start_pose")
    assert x[2] == pytest.approx(math.pi / 6)
    assert pose_to_deg(x) == pytest.approx([0.1, -0.2, 30.0])
    with pytest.raises(ValueError, match="start_pose"):
        pose_from_deg([0.0, 0.0], "start_pose")


def test_planner_parameters_carry_task_and_reaction_with_their_types():
    task = Task(np.array([[0.1, 0.0, math.radians(5.0)]]), speed=0.05)
    reaction = {
        "strategy": "structure_opening",
        "eps_r": [8, 8, 1],
        "dwell": 0,
        "max_escalations": 3,
        "eps_g_factor": 2.5,
        "detection": {"mode": "per_axis", "accel_gain": 0},
    }
    p = planner_parameters(np.array([0.0, 0.0, 0.0]), task, reaction)
    assert p["start_pose"] == [0.0, 0.0, 0.0]
    assert p["waypoints"] == pytest.approx([0.1, 0.0, 5.0])
    assert p["speed"] == 0.05 and isinstance(p["dwell"], float) and p["dwell"] == 0.0
    assert p["max_escalations"] == 3 and isinstance(p["max_escalations"], int)
    assert p["eps_r"] == [8.0, 8.0, 1.0] and all(isinstance(v, float) for v in p["eps_r"])
    assert p["eps_g"] == pytest.approx([20.0, 20.0, 2.5]) and "eps_g_factor" not in p
    assert p[REACTION_DETECTION_PREFIX + "mode"] == "per_axis"
    assert p[REACTION_DETECTION_PREFIX + "accel_gain"] == 0.0
    # the parameters describe the same reaction the scenario's block does
    same = reaction_from_dict(reaction)
    assert same.eps_g == pytest.approx(tuple(p["eps_g"])) and same.strategy == p["strategy"]


def test_eps_g_factor_without_eps_r_uses_the_default_thresholds():
    p = planner_parameters(np.zeros(3), Task(np.zeros((0, 3))), {"eps_g_factor": 2.0})
    assert p["eps_g"] == pytest.approx([2.0 * e for e in ReactionConfig.eps_r])
