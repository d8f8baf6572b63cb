"""The graph with the visualizer: /prr/visualization, received in this process, shows the
robot where the forward kinematics of the received joint states puts it."""

import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from visualization_msgs.msg import Marker, MarkerArray

from prr_bag.reader import read_bag
from prr_bringup.bringup import start
from prr_bringup.graph import RECORDER, load_graph, process_of
from prr_model.kinematics import Kinematics, unit
from prr_msgs_py import convert, topics, wire
from prr_msgs_py.names import FRAME_WORLD
from prr_runtime.node_tools import subscription
from prr_sim.scenario import load_scenario
from prr_viz import markers

TOL = 1e-6  # m
SCENARIO = "platform_collision"
DURATION = 1.2  # simulated s


def _ns(m):
    return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("visualization_listener", context=ctx)
    joints: dict[int, np.ndarray] = {}
    arrays: list[tuple[float, MarkerArray]] = []

    def on_js(data):
        stamp, q, _, _ = convert.joint_state_from_msg(wire.JOINT_STATE.message(data))
        joints[stamp] = q

    subscription(node, topics.JOINT_STATES, on_js, raw=True)
    node.create_subscription(
        MarkerArray,
        topics.VISUALIZATION,
        lambda m: arrays.append((time.monotonic(), m)),
        topics.VISUALIZATION_QOS,
    )
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    # the plant waits for the joint-state readers: observer, controller, recorder,
    # visualizer, us; the recorder (in its container) keeps joint states and markers
    bag_dir = tmp_path_factory.mktemp("viz") / "bag"
    overrides = {
        "mujoco_plant": {"duration": DURATION, "min_subscribers": 5},
        RECORDER: {"topics": str([topics.JOINT_STATES, topics.VISUALIZATION])},
    }
    specs = load_graph(SCENARIO, overrides, visualize=True, record=bag_dir)
    assert [s.label for s in specs][-1] == "visualizer"
    procs = {}
    try:
        for s in specs:
            procs[s.label] = start(s, quiet=True)
        plant = procs[process_of(specs, "mujoco_plant").label]
        deadline = time.monotonic() + 240
        while plant.poll() is None and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.01)
        end = time.monotonic() + 1.0  # the last frames in flight
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.01)
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(2)
        for p in procs.values():
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert plant.returncode == 0
    return joints, arrays, bag_dir


def test_link_endpoints_are_the_forward_kinematics_of_the_joint_states(run, params):
    joints, arrays, _ = run
    kin = Kinematics(params)
    checked = 0
    for _, arr in arrays:
        by_ns = {m.ns.removeprefix("prr/"): m for m in arr.markers}
        assert list(by_ns) == list(markers.NAMESPACES)
        link1, link2 = by_ns["link1"], by_ns["link2"]
        stamp = _ns(link1)
        assert link1.header.frame_id == FRAME_WORLD and link1.type == Marker.LINE_LIST
        q = joints[stamp]  # we heard every joint state the visualizer drew
        qa, qp = q[:3], q[3:]
        B = params.bases + kin.l1[:, None] * unit(kin.psi + qa)
        C = kin.coupling_points(kin.forward(qa, qp))
        p1 = np.array([[p.x, p.y, p.z] for p in link1.points])
        p2 = np.array([[p.x, p.y, p.z] for p in link2.points])
        np.testing.assert_allclose(p1[0::2, :2], params.bases, atol=TOL)
        np.testing.assert_allclose(p1[1::2, :2], B, atol=TOL)
        np.testing.assert_allclose(p2[0::2, :2], B, atol=TOL)
        np.testing.assert_allclose(p2[1::2, :2], C, atol=TOL)
        # the serial chains close on the platform: link 2 ends l2 from the elbow
        np.testing.assert_allclose(np.linalg.norm(C - B, axis=1), kin.l2, atol=TOL)
        tri = np.array([[p.x, p.y] for p in by_ns["platform"].points])
        np.testing.assert_allclose(tri, C, atol=TOL)
        checked += 1
    print(f"{checked} marker arrays checked against {len(joints)} joint states")
    assert checked >= 10
    assert len(joints) == round(DURATION / 1e-3) + 1


def test_contact_is_drawn_with_partner_force_and_reaction(run):
    _, arrays, _ = run
    obstacle = load_scenario(SCENARIO).partner
    last = {m.ns.removeprefix("prr/"): m for m in arrays[-1][1].markers}
    partner = last["partner"]
    assert partner.type == Marker.CYLINDER and partner.action == Marker.ADD
    assert (partner.pose.position.x, partner.pose.position.y) == pytest.approx(obstacle.center)
    assert partner.scale.x == pytest.approx(2 * obstacle.radius)
    forces = [
        m
        for _, arr in arrays
        for m in arr.markers
        if m.ns == "prr/force" and m.action == Marker.ADD
    ]
    assert forces, "no force arrow during the contact"
    texts = [m.text for _, arr in arrays for m in arr.markers if m.ns == "prr/status"]
    reacting = ("planner: detection", "planner: reaction_start", "planner: line_refined")
    assert any(r in t for t in texts for r in reacting)
    assert any("planner: task" in t for t in texts)


def test_rate_is_the_parameter_and_no_faster(run):
    _, arrays, _ = run
    t = np.array([a[0] for a in arrays])
    dt = np.diff(t)
    mean_rate = (len(t) - 1) / (t[-1] - t[0])
    print(
        f"{len(t)} marker arrays, median interval {np.median(dt) * 1e3:.1f} ms, "
        f"mean {mean_rate:.1f} Hz over {t[-1] - t[0]:.1f} s (parameter 30 Hz)"
    )
    # a frame per timer tick while the plant runs; none when no new joint state came
    assert 0.9 / 30 < np.median(dt) < 2.0 / 30
    assert mean_rate < 31.5


def test_yaml_holds_the_declared_defaults_and_rate_applies_live():
    import yaml
    from helpers.ros import InProcessNode
    from rclpy.parameter import Parameter

    from prr_bringup.graph import share_dir
    from prr_viz.visualizer_node import VisualizerNode

    raw = yaml.safe_load((share_dir("prr_viz") / "config" / "visualizer.yaml").read_text())
    values = raw["visualizer"]["ros__parameters"]
    with InProcessNode(VisualizerNode) as n:
        node = n.node
        declared = {p: node.get_parameter(p).value for p in node._parameters}
        assert set(declared) - {"start_type_description_service"} == set(values)
        assert all(declared[k] == v for k, v in values.items() if k != "use_sim_time")
        assert node.timer.timer_period_ns == round(1e9 / 30.0)
        (ok,) = node.set_parameters([Parameter("rate", value=10.0)])
        assert ok.successful and node.timer.timer_period_ns == round(1e9 / 10.0)
        (bad,) = node.set_parameters([Parameter("rate", value=500.0)])
        assert not bad.successful and "range" in bad.reason
        (ro,) = node.set_parameters([Parameter("min_force", value=2.0)])
        assert not ro.successful
        assert node.timer.timer_period_ns == round(1e9 / 10.0)


def test_visualizer_imports_no_plotting_simulator_or_training_library():
    heavy = ("mujoco", "torch", "matplotlib")
    code = (
        f"import sys, prr_viz.visualizer_node; print(*[m for m in {heavy!r} if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == []


def test_the_bag_holds_the_markers_for_foxglove(run, params):
    _, arrays, bag_dir = run
    msgs = read_bag(bag_dir)  # rosbags' Jazzy types: what Foxglove and ros2 bag read
    recorded = msgs[topics.VISUALIZATION]
    assert len(recorded) >= len(arrays) - 2  # the recorder may stop before the last frames
    joints = {_ns(m): np.array(m.position) for _, m in msgs[topics.JOINT_STATES]}
    kin = Kinematics(params)
    for _, arr in recorded:
        link2 = next(m for m in arr.markers if m.ns == "prr/link2")
        q = joints[_ns(link2)]
        C = kin.coupling_points(kin.forward(q[:3], q[3:]))
        p2 = np.array([[p.x, p.y] for p in link2.points])
        np.testing.assert_allclose(p2[1::2], C, atol=TOL)
        assert link2.header.frame_id == FRAME_WORLD
