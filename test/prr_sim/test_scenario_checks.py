"""A scenario is valid everywhere or refused (issue 17, points 2 and 3): every section's
keys, the reaction block included, and the task's waypoints and the path between them
against the workspace, the joint limits and the singularity margins. Unit tests: no ROS,
no MuJoCo."""

import dataclasses
import math

import numpy as np
import pytest

from prr_model.kinematics import Kinematics
from prr_reaction.task import PATH_STEP, PATH_TURN, Task, _path_points, path_problem, pose_problem
from prr_sim.scenario import ScenarioError, check_scenario, load_scenario, scenario_dir

GOOD_TASK = "task: {speed: 0.25, waypoints: [[0.1, 0.0, 0.0]]}\n"


def _write(tmp_path, text, name="bad.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "text, needle",
    [
        # the issue's case: a typo in the reaction block used to pass load_scenario
        (
            GOOD_TASK + "reaction: {stratgy: retraction}\n",
            r"clamp_x.yaml: reaction: unknown key 'stratgy' \(known: \[.*'strategy'",
        ),
        (
            GOOD_TASK + "reaction: {strategy: retraction, detection: {acel_gain: 0.2}}\n",
            r"clamp_x.yaml: reaction.detection: unknown key 'acel_gain'",
        ),
        (
            GOOD_TASK + "reaction: {strategy: retraction, eps_r: [10.0, 10.0]}\n",
            r"clamp_x.yaml: reaction eps_r must be 3 positive numbers, got \[10.0, 10.0\]",
        ),
        (
            "task: {speed: 0.25, wayponts: [[0.1, 0.0, 0.0]]}\n",
            r"clamp_x.yaml: task: unknown key 'wayponts' \(known: \[.*'waypoints'",
        ),
        (
            GOOD_TASK + "contact: {type: none, radius: 0.04}\n",
            r"contact: unknown keys \['radius'\]",
        ),
        (
            GOOD_TASK + "contact: {type: clamp, chain: 1, distance_from_elbw: 0.1}\n",
            r"contact: unknown key 'distance_from_elbw'",
        ),
        (GOOD_TASK + "realism: {quantisation: true}\n", r"realism: unknown key 'quantisation'"),
        (GOOD_TASK + "reaction: retraction\n", r"reaction must be a mapping"),
        ("- [0, 0, 0]\n", r"expected a mapping of sections"),
    ],
)
def test_every_section_key_is_checked_on_load(tmp_path, text, needle):
    with pytest.raises(ScenarioError, match=needle):
        load_scenario(_write(tmp_path, text, "clamp_x.yaml"))


def test_the_issues_waypoint_is_refused_with_the_limit(tmp_path, params):
    text = "start_pose: [0.0, 0.0, 0.0]\ntask: {waypoints: [[0.1, 0.0, 0.0], [0.40, 0.30, 10]]}\n"
    with pytest.raises(ScenarioError) as err:
        load_scenario(_write(tmp_path, text))
    msg = str(err.value)
    assert "task.waypoints[1] (0.400, 0.300, 10.0 deg) is outside the workspace" in msg
    assert f"0.500 m from the workspace centre, limit {params.max_translation:g} m" in msg
    assert "limit 0.35 m" in msg


def test_a_waypoint_beyond_the_rotation_limit_is_refused(tmp_path):
    text = "task: {waypoints: [[0.0, 0.0, 30.0]]}\n"
    with pytest.raises(ScenarioError, match=r"waypoints\[0\] .* turned 30.0 deg, limit \+-29 deg"):
        load_scenario(_write(tmp_path, text))


def test_active_joint_limit_is_named_in_degrees(params):
    # Where the pose limits hold but an active joint does not: the robot's limit moved up
    # to just above the joints of a pose inside the workspace.
    x = np.array([-0.25, -0.1, math.radians(-20.0)])
    kin = Kinematics(params)
    qa = kin.inverse(x).qa
    lo = int(np.argmin(qa))
    limit = float(qa[lo]) + math.radians(2.0)
    tight = Kinematics(dataclasses.replace(params, active_min=limit))
    problem = pose_problem(tight, x)
    assert problem == (
        f"active joint {lo + 1} reaches {math.degrees(qa[lo]):.1f} deg, "
        f"limit {math.degrees(limit):.4g} deg"
    )
    assert pose_problem(kin, x) is None


def _dipping_line(kin):
    """Two poses inside the workspace between which min_i q_a,i dips below both ends."""
    a = np.array([-0.3, -0.15, math.radians(-25.0)])
    b = np.array([-0.15, 0.3, 0.0])
    ends = min(kin.inverse(a).qa.min(), kin.inverse(b).qa.min())
    inner = min(kin.inverse(a + s * (b - a)).qa.min() for s in np.linspace(0, 1, 41))
    assert ends - inner > math.radians(3.0)  # the path dips by more than 3 deg
    return a, b, ends


def test_the_path_between_good_waypoints_is_checked(params):
    kin = Kinematics(params)
    a, b, ends = _dipping_line(kin)
    # Limit 1 deg below the lowest end: both ends pass, the middle of the path does not.
    tight = Kinematics(dataclasses.replace(params, active_min=ends - math.radians(1.0)))
    assert pose_problem(tight, a) is None and pose_problem(tight, b) is None
    task = Task(b.reshape(1, 3), 0.25, math.radians(60.0), 2.0, 100.0)
    problem = path_problem(tight, a, task)
    assert problem is not None
    assert problem.startswith("task: path from start_pose to task.waypoints[0], at (")
    assert "is outside the workspace: active joint" in problem
    assert f"limit {math.degrees(ends) - 1.0:.4g} deg" in problem
    # on the shipped limits the same path is fine
    assert path_problem(kin, a, task) is None


def test_path_points_are_close_enough_and_end_on_the_waypoint():
    from prr_reaction.trajectory import Limits, Segment

    limits = Limits(speed=0.4, angular_speed=math.radians(60.0))
    seg = Segment([-0.15, -0.1, 0.0], [0.15, 0.1, math.radians(10.0)], limits)
    pts = _path_points(seg, limits)
    xs = np.array([x for _, x in pts])
    steps = np.diff(xs, axis=0)
    assert np.max(np.linalg.norm(steps[:, :2], axis=1)) <= PATH_STEP
    assert np.max(np.abs(steps[:, 2])) <= PATH_TURN
    np.testing.assert_allclose(xs[0], [-0.15, -0.1, 0.0], atol=1e-12)
    np.testing.assert_allclose(xs[-1], [0.15, 0.1, math.radians(10.0)], atol=1e-9)
    # 0.361 m at <= 1 mm a point: at least 361 points, and not many more than needed
    assert 361 <= len(pts) <= 2 * 361
    assert pts[-1][0] == pytest.approx(seg.duration)


def test_every_shipped_scenario_loads_and_passes_the_checks():
    names = sorted(p.stem for p in scenario_dir().glob("*.yaml"))
    assert len(names) >= 8
    for n in names:
        s = load_scenario(n)
        check_scenario(s)  # the same checks, on the loaded object


def test_check_scenario_refuses_a_scenario_built_in_code():
    s = load_scenario("free_motion")
    bad = dataclasses.replace(
        s, task=dataclasses.replace(s.task, waypoints=np.array([[0.40, 0.30, 0.0]]))
    )
    with pytest.raises(ScenarioError, match=r"waypoints\[0\] .* 0.500 m from the workspace"):
        check_scenario(bad, "built")
    with pytest.raises(ScenarioError, match=r"built: reaction: unknown key 'stratgy'"):
        check_scenario(dataclasses.replace(s, reaction={"stratgy": "none"}), "built")
