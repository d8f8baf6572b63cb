"""Jerk-limited trajectories (ruckig): segments and the task through waypoints."""

import math

import numpy as np
import pytest

from prr_reaction.task import Task
from prr_reaction.trajectory import Limits, Segment, TaskTrajectory, task_limits


def _sampled(seg, dt=1e-3):
    ts = np.arange(0.0, seg.duration + dt, dt)
    return ts, [seg.at(t) for t in ts]


def test_a_segment_goes_rest_to_rest_within_its_limits():
    lim = Limits(speed=0.2, acceleration=1.5, jerk=80.0)
    seg = Segment([0.0, 0.0, 0.0], [0.1, -0.05, math.radians(10.0)], lim)
    _, states = _sampled(seg)
    x0, xd0, _ = states[0]
    x1, xd1, xdd1 = seg.at(seg.duration)
    np.testing.assert_allclose(x0, [0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(x1, [0.1, -0.05, math.radians(10.0)], atol=1e-9)
    np.testing.assert_allclose(xd0, 0.0, atol=1e-12)
    np.testing.assert_allclose(xd1, 0.0, atol=1e-9)
    np.testing.assert_allclose(xdd1, 0.0, atol=1e-6)
    speed = np.array([np.linalg.norm(s[1][:2]) for s in states])
    accel = np.array([np.linalg.norm(s[2][:2]) for s in states])
    assert speed.max() <= lim.speed * (1 + 1e-9) and speed.max() > 0.9 * lim.speed
    assert accel.max() <= lim.acceleration * (1 + 1e-9)
    # straight line: every point is on the segment from start to target
    d = np.array([0.1, -0.05]) / np.linalg.norm([0.1, -0.05])
    for x, _, _ in states:
        assert abs(x[0] * d[1] - x[1] * d[0]) < 1e-12
    # the time it takes: at least distance / speed
    assert seg.duration >= np.hypot(0.1, -0.05) / lim.speed


def test_a_moving_start_brakes_the_sideways_velocity():
    seg = Segment([0.0, 0.0, 0.0], [0.05, 0.0, 0.0], Limits(), xd0=[0.0, 0.1, 0.0])
    _, xd0, _ = seg.at(0.0)
    np.testing.assert_allclose(xd0, [0.0, 0.1, 0.0], atol=1e-12)
    x1, xd1, _ = seg.at(seg.duration)
    np.testing.assert_allclose(x1[:2], [0.05, 0.0], atol=1e-9)
    np.testing.assert_allclose(xd1, 0.0, atol=1e-9)


def test_times_outside_a_segment_hold_its_ends():
    seg = Segment([0.0, 0.0, 0.0], [0.02, 0.0, 0.0], Limits())
    np.testing.assert_allclose(seg.at(-1.0)[0], seg.at(0.0)[0])
    np.testing.assert_allclose(seg.at(seg.duration + 5.0)[0], [0.02, 0.0, 0.0], atol=1e-12)


def test_the_task_passes_through_every_waypoint_at_rest_and_holds_the_end():
    wps = np.array([[0.05, 0.0, 0.0], [0.05, 0.05, math.radians(5.0)], [0.0, 0.0, 0.0]])
    traj = TaskTrajectory([0.0, 0.0, 0.0], wps, Limits(speed=0.3))
    assert len(traj.segments) == 3
    assert traj.duration == pytest.approx(sum(s.duration for s in traj.segments))
    for wp, t0 in zip(wps, [*traj.t_start[1:], traj.duration], strict=True):
        x, xd, _ = traj.at(t0)
        np.testing.assert_allclose(x, wp, atol=1e-9)
        np.testing.assert_allclose(xd, 0.0, atol=1e-9)
    x, xd, xdd = traj.at(traj.duration + 1.0)
    np.testing.assert_allclose(x, wps[-1])
    assert not np.any(xd) and not np.any(xdd)


def test_no_waypoints_is_a_hold():
    traj = TaskTrajectory([0.01, 0.02, 0.1], np.zeros((0, 3)), Limits())
    assert traj.duration == 0.0
    np.testing.assert_allclose(traj.at(3.0)[0], [0.01, 0.02, 0.1])


@pytest.mark.parametrize("field", ["speed", "acceleration", "jerk", "angular_speed"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf")])
def test_limits_must_be_positive_and_finite(field, value):
    with pytest.raises(ValueError, match=field):
        Limits(**{field: value})


def test_task_limits_take_the_tasks_values():
    t = Task(np.zeros((1, 3)), speed=0.1, angular_speed=0.5, acceleration=3.0, jerk=50.0)
    lim = task_limits(t)
    assert (lim.speed, lim.angular_speed, lim.acceleration, lim.jerk) == (0.1, 0.5, 3.0, 50.0)
