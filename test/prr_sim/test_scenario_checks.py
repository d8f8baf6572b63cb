"""A scenario is valid everywhere or refused (issue 17, points 2 and 3): every section's
keys, the reaction block included, and the task's waypoints and the path between them
against the workspace, the joint limits and the singularity margins. Unit tests: no ROS,
no MuJoCo."""

import dataclasses
import math

import numpy as np
import pytest
import yaml

from prr_model.kinematics import Kinematics
from prr_model.params import load_params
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
            r"clamp_x.yaml: reaction.eps_r must be a list of 3 numbers \(N, N, N m\), "
            r"got \[10.0, 10.0\]",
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


# ---------------------------------------------------------------- values of every section
# Each bad file is a shipped scenario with one change ("section.key": value).
PLATFORM, CLAMP = "platform_collision", "clamp_chain1"


def _variant(tmp_path, base: str, change: dict):
    raw = yaml.safe_load((scenario_dir() / f"{base}.yaml").read_text())
    for dotted, value in change.items():
        *sections, key = dotted.split(".")
        d = raw
        for s in sections:
            d = d.setdefault(s, {})
        d[key] = value
    return _write(tmp_path, yaml.safe_dump(raw), "variant.yaml")


def _refused(tmp_path, base, change, needle) -> str:
    with pytest.raises(ScenarioError, match=needle) as err:
        load_scenario(_variant(tmp_path, base, change))
    assert "\n" not in str(err.value)
    return str(err.value)


def _link_point_obstacle(start, chain: int, link: int, depth: float, radius: float = 0.04):
    """Obstacle centre (m) ``depth`` m into the middle of a link's capsule at ``start``."""
    kin = Kinematics(load_params())
    cfg = kin.inverse(np.asarray(start, dtype=float))
    a, b = ((cfg.A, cfg.B), (cfg.B, cfg.C))[link - 1]
    a, b = a[chain - 1], b[chain - 1]
    e = (b - a) / np.linalg.norm(b - a)
    n = np.array([-e[1], e[0]])
    return 0.5 * (a + b) + n * (kin.params.link_radius + radius - depth)


@pytest.mark.parametrize(
    "base, change, needle",
    [
        # the trial's cases: 5 mm into the platform, an obstacle inside the platform
        (PLATFORM, {"start_pose": [0.0, 0.135, 0.0]}, r"penetration 5.0 mm into the platform"),
        (PLATFORM, {"contact.center": [0.0, 0.0]}, r"penetration 120.0 mm into the platform"),
        # a clamped object that already overlaps link 2
        (CLAMP, {"contact.radius": 0.04}, r"penetration 7.5 mm into chain 1 link 2"),
        # a tenth of a millimetre is refused too
        (PLATFORM, {"start_pose": [0.0, 0.1301, 0.0]}, r"penetration 0.1 mm into the platform"),
    ],
)
def test_a_partner_touching_the_robot_at_the_start_is_refused(tmp_path, base, change, needle):
    msg = _refused(tmp_path, base, change, needle)
    assert "contact: the partner already touches the robot at the start pose (" in msg
    assert msg.endswith("; start it clear of the robot")


def test_an_obstacle_in_a_link_is_refused_naming_the_link(tmp_path):
    centre = _link_point_obstacle([0.0, -0.05, 0.0], chain=1, link=1, depth=0.005)
    change = {"contact.center": [float(c) for c in centre]}
    _refused(tmp_path, PLATFORM, change, r"penetration 5.0 mm into chain 1 link 1\)")
    # just clear of the link: accepted
    centre = _link_point_obstacle([0.0, -0.05, 0.0], chain=1, link=1, depth=-0.0005)
    load_scenario(_variant(tmp_path, PLATFORM, {"contact.center": [float(c) for c in centre]}))


def test_only_the_bodies_an_obstacle_can_touch_count(tmp_path):
    # The contact model applies no force between an obstacle and a body it does not list.
    centre = [float(c) for c in _link_point_obstacle([0.0, -0.05, 0.0], 1, 1, depth=0.005)]
    change = {"contact.center": centre, "contact.bodies": ["platform"]}
    load_scenario(_variant(tmp_path, PLATFORM, change))
    change["contact.bodies"] = ["platform", "chain1_link1"]
    _refused(tmp_path, PLATFORM, change, r"into chain 1 link 1")


def test_check_scenario_refuses_a_partner_in_contact_built_in_code():
    s = load_scenario(PLATFORM)
    inside = dataclasses.replace(s, partner=dataclasses.replace(s.partner, center=(0.0, 0.0)))
    with pytest.raises(ScenarioError, match=r"built: contact: the partner already touches"):
        check_scenario(inside, "built")
    bad = dataclasses.replace(s, partner=dataclasses.replace(s.partner, center=(0.0, math.nan)))
    with pytest.raises(ScenarioError, match=r"built: contact.center\[1\] must be a finite"):
        check_scenario(bad, "built")


@pytest.mark.parametrize(
    "base, change, needle",
    [
        (PLATFORM, {"contact.center": [0.0, math.nan]}, r"contact.center\[1\] must be a finite"),
        (PLATFORM, {"contact.center": [0.0, math.inf]}, r"contact.center\[1\] must be a finite"),
        (PLATFORM, {"contact.center": 0.3}, r"contact.center must be a list of 2 numbers"),
        (PLATFORM, {"contact.center": [0.0]}, r"contact.center must be a list of 2 numbers"),
        (PLATFORM, {"contact.center": [0.0, 0.3, 0.0]}, r"contact.center must be a list of 2"),
        (PLATFORM, {"contact.center": [5.0, 0.0]}, r"contact.center .* beyond the robot's reach"),
        (PLATFORM, {"contact.radius": math.nan}, r"contact.radius must be positive and finite"),
        (PLATFORM, {"contact.radius": 0.0}, r"contact.radius must be positive"),
        (PLATFORM, {"contact.radius": 2.0}, r"contact.radius must be .* \(0, 0.5\] m, got 2.0"),
        (PLATFORM, {"contact.stiffness": math.inf}, r"contact.stiffness must be positive"),
        (PLATFORM, {"contact.stiffness": 1e9}, r"contact.stiffness .* \(0, 1e\+06\] N/m"),
        (PLATFORM, {"contact.damping": math.nan}, r"contact.damping must be finite"),
        (PLATFORM, {"contact.damping": -1.0}, r"contact.damping must be finite, in \[0, 1000\]"),
        (PLATFORM, {"contact.bodies": []}, r"contact.bodies must be a non-empty list"),
        (PLATFORM, {"contact.bodies": "platform"}, r"contact.bodies must be a non-empty list"),
        (PLATFORM, {"contact.bodies": ["platfrom"]}, r"contact.bodies: unknown body 'platfrom'"),
        (PLATFORM, {"contact.bodies": ["platform"] * 2}, r"contact.bodies names a body twice"),
        (PLATFORM, {"contact.body_region": ["hand"]}, r"contact.body_region must be one of"),
        (CLAMP, {"contact.distance_from_elbow": math.nan}, r"distance_from_elbow must be pos"),
        (
            CLAMP,
            {"contact.distance_from_elbow": 5.0},
            r"elbow .* m \(on link 1 of chain 1\), got 5.0",
        ),
        (CLAMP, {"contact.distance_from_elbow": 0.0}, r"distance_from_elbow must be positive"),
        (CLAMP, {"contact.chain": 4}, r"contact.chain must be in \[1, 3\], got 4"),
        (PLATFORM, {"start_pose": [0.0, math.nan, 0.0]}, r"start_pose\[1\] must be a finite"),
        (PLATFORM, {"task.waypoints": [[0.0, 0.25]]}, r"task.waypoints\[0\] must be a list of 3"),
        (PLATFORM, {"task.waypoints": [[0.0, math.inf, 0.0]]}, r"task.waypoints\[0\]\[1\] must"),
        (PLATFORM, {"task.waypoints": "abc"}, r"task.waypoints must be a list"),
        (PLATFORM, {"duration": math.inf}, r"duration must be positive and finite"),
    ],
)
def test_geometry_and_numbers_must_be_finite_shaped_and_in_range(tmp_path, base, change, needle):
    _refused(tmp_path, base, change, needle)


@pytest.mark.parametrize(
    "base, change, needle",
    [
        (PLATFORM, {"seed": "abc"}, r"seed must be an integer, got 'abc'"),
        (PLATFORM, {"seed": 1.5e30}, r"seed must be an integer"),
        (PLATFORM, {"seed": -1}, r"seed must be in \[0, 2147483647\], got -1"),
        (PLATFORM, {"seed": 2**40}, r"seed must be in \[0, 2147483647\]"),
        (PLATFORM, {"realism.seed": -1}, r"realism.seed must be in \[0, "),
        (PLATFORM, {"start_pose": "0,0,0"}, r"start_pose must be a list of 3 numbers"),
        (PLATFORM, {"realism.inertia_scale": math.inf}, r"realism.inertia_scale must be pos"),
        (PLATFORM, {"realism.torque_noise": math.nan}, r"realism.torque_noise must be finite"),
        (PLATFORM, {"contact.stiffness": "40 N/mm"}, r"contact.stiffness must be a number"),
        (CLAMP, {"contact.chain": "two"}, r"contact.chain must be an integer, got 'two'"),
        (PLATFORM, {"reaction.detection": 5}, r"reaction.detection must be a mapping, got 5"),
        (PLATFORM, {"reaction.eps_r": "abc"}, r"reaction.eps_r must be a list of 3 numbers"),
        (PLATFORM, {"reaction.gamma_deg": "x"}, r"reaction.gamma_deg must be a number"),
        (PLATFORM, {"reaction.strategy": 5}, r"reaction.strategy must be a string"),
        (PLATFORM, {"reaction.detection": {"wrench": [1, 1]}}, r"detection.wrench must be a l"),
        (PLATFORM, {"task.speed": 1e-9}, r"task.speed must be .* \[0.0001, 2\] m/s, got 1e-09"),
        (PLATFORM, {"task.acceleration": 1e-9}, r"task.acceleration must be .* \[0.001, 1000\]"),
        (PLATFORM, {"task.jerk": 1e-9}, r"task.jerk must be positive and finite"),
        (PLATFORM, {"task.angular_speed_deg": 1e-9}, r"task.angular_speed_deg must be pos"),
        (PLATFORM, {"name": ["a"]}, r"name must be a string"),
        (PLATFORM, {"description": 5}, r"description must be a string"),
        (PLATFORM, {"contact": 0}, r"contact must be a mapping, got 0"),
    ],
)
def test_bad_values_raise_scenario_error_not_another_exception(tmp_path, base, change, needle):
    _refused(tmp_path, base, change, needle)


@pytest.mark.parametrize(
    "base, change, needle",
    [
        (CLAMP, {"contact.chain": 1.7}, r"contact.chain must be an integer, got 1.7"),
        (CLAMP, {"contact.chain": True}, r"contact.chain must be an integer, got True"),
        (PLATFORM, {"reaction.max_escalations": 2.7}, r"max_escalations must be an integer"),
        (PLATFORM, {"reaction.max_escalations": 101}, r"max_escalations must be in \[0, 100\]"),
        (PLATFORM, {"realism.cogging_periods": 2.5}, r"cogging_periods must be an integer"),
        (PLATFORM, {"realism.quantization": "no"}, r"quantization must be true or false"),
        (PLATFORM, {"realism.quantization": 1}, r"quantization must be true or false"),
        (PLATFORM, {"reaction.dwell": math.inf}, r"reaction.dwell must be finite, in \[0, 60\]"),
        (PLATFORM, {"reaction.dwell": 61.0}, r"reaction.dwell must be finite, in \[0, 60\] s"),
        (PLATFORM, {"reaction.d_react": True}, r"reaction.d_react must be a number, got True"),
        (PLATFORM, {"task.speed": True}, r"task.speed must be a number, got True"),
        (PLATFORM, {"contact.radius": True}, r"contact.radius must be a number, got True"),
        (PLATFORM, {"seed": True}, r"seed must be an integer, got True"),
        (PLATFORM, {"reaction.eps_g_factor": 1e4}, r"eps_g_factor x eps_r\[0\] must be"),
        (
            PLATFORM,
            {"reaction.detection": {"release_ratio": 1.0}},
            r"reaction.detection.release_ratio must be .* \[0.001, 0.999\]",
        ),
    ],
)
def test_no_silent_coercion(tmp_path, base, change, needle):
    _refused(tmp_path, base, change, needle)


@pytest.mark.parametrize(
    "change, needle",
    [
        # inside the node's ranges, but ruckig plans no such move ("-101 is not a valid Result")
        ({"task.speed": 1e-4}, r"task: the move to task.waypoints\[0\] takes at least 3e\+03 s"),
        (
            {"task.angular_speed_deg": 1e-3, "task.waypoints": [[0.0, 0.25, 10.0]]},
            r"takes at least 1e\+04 s at .* task.angular_speed_deg 0.001 deg/s, limit 600 s",
        ),
    ],
)
def test_a_move_too_slow_to_plan_is_refused(tmp_path, change, needle):
    _refused(tmp_path, PLATFORM, change, needle)


def test_ranges_are_the_nodes_parameter_ranges():
    """The planner node declares every range the loader checks a scenario value against."""
    from helpers.ros import InProcessNode

    from prr_reaction.planner_node import PlannerNode
    from prr_sim import scenario as sc

    ours = {k: (r.lo, r.hi) for k, r in sc.TASK_RANGES.items()}
    ours |= {k: (r.lo, r.hi) for k, (_, r) in sc.REACTION_RANGES.items() if k != "eps_g_factor"}
    ours |= {f"detection_{k}": (r.lo, r.hi) for k, (_, r) in sc.DETECTION_RANGES.items()}
    ours |= sc.REACTION_INTEGERS
    with InProcessNode(PlannerNode) as n:  # the ranges its parameter checks use
        declared = {k: (r.lo, r.hi) for k, r in n.node._prr_rules.items() if k in ours}
    assert declared == {k: tuple(v) for k, v in ours.items()}


def test_numbers_in_scientific_notation_load_as_ros_reads_them(tmp_path):
    """YAML 1.1 reads ``1e4`` and ``2.0e1`` as strings; ROS parameter files and this loader
    read them as numbers."""
    text = (scenario_dir() / f"{PLATFORM}.yaml").read_text()
    text += "\nduration: 2e0\n"
    raw = yaml.safe_load(text)
    raw["task"] = {**raw["task"], "jerk": "JERK", "acceleration": "ACC"}
    body = yaml.safe_dump(raw).replace("JERK", "1e4").replace("ACC", "2.0e1")
    sc = load_scenario(_write(tmp_path, body, "sci.yaml"))
    assert (sc.task.jerk, sc.task.acceleration, sc.duration) == (1e4, 20.0, 2.0)


def test_eps_g_and_its_factor_together_are_refused(tmp_path):
    change = {"reaction.eps_g": [50.0, 50.0, 5.0], "reaction.eps_g_factor": 3.0}
    _refused(tmp_path, PLATFORM, change, "give eps_g or eps_g_factor, not both")


def test_a_scenario_built_with_numpy_values_saves_and_loads_back(tmp_path):
    import dataclasses

    from prr_sim.scenario import save_scenario

    sc = load_scenario(PLATFORM)
    sc = dataclasses.replace(
        sc,
        realism=dataclasses.replace(sc.realism, seed=np.int64(5)),
        reaction={**sc.reaction, "d_react": np.float64(0.04)},
    )
    back = load_scenario(save_scenario(sc, tmp_path / "saved.yaml"))
    assert back.realism.seed == 5 and back.reaction["d_react"] == 0.04


def test_a_reaction_stiffness_above_the_impedance_limits_names_the_key(tmp_path):
    change = {"reaction.reaction_stiffness": [3000.0, 3000.0, 10000.0]}
    _refused(tmp_path, PLATFORM, change, r"reaction_stiffness: stiffness .* above the limit")
