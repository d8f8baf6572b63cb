"""The ROS graph in lockstep reproduces the in-process loop of the same cores exactly."""

import numpy as np
import pytest
import rclpy
from helpers import ros
from rclpy.executors import SingleThreadedExecutor

from prr_bringup.bringup import start
from prr_bringup.graph import load_graph, process_of
from prr_experiments.loop import InProcessLoop
from prr_msgs_py import convert, qos, topics
from prr_sim.scenario import load_scenario

DURATION = 1.0


@pytest.fixture(scope="module", params=[True, False], ids=["composed", "separate"])
def graph_run(request):
    """Run the graph (its container, or one process per node); record the estimates."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("graph_test_recorder", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    poses, wrenches = {}, {}

    def on_pose(msg):
        s, x = convert.pose_from_msg(msg)
        poses[s] = x

    def on_wrench(msg):
        s, F = convert.wrench_from_msg(msg)
        wrenches[s] = F

    node.create_subscription(
        topics.TOPIC_TYPES[topics.EST_PLATFORM_POSE],
        topics.EST_PLATFORM_POSE,
        on_pose,
        qos.STATE_QOS,
    )
    node.create_subscription(
        topics.TOPIC_TYPES[topics.EST_EXTERNAL_WRENCH],
        topics.EST_EXTERNAL_WRENCH,
        on_wrench,
        qos.STATE_QOS,
    )
    specs = load_graph(
        "platform_collision", {"mujoco_plant": {"duration": DURATION}}, compose=request.param
    )
    plant = process_of(specs, "mujoco_plant")  # composed: the plant's container
    procs = {s.label: start(s, quiet=True) for s in specs if s is not plant}
    try:
        ros.wait_for(  # our recorder must be matched before the first sample is sent
            lambda: (
                node.count_publishers(topics.EST_PLATFORM_POSE) > 0
                and node.count_publishers(topics.EST_EXTERNAL_WRENCH) > 0
            ),
            60.0,
            lambda: ex.spin_once(timeout_sec=0.01),
            "the observer's publishers",
        )
        procs["mujoco_plant"] = start(plant, quiet=True)
        ros.wait_for(
            lambda: procs["mujoco_plant"].poll() is not None,
            240.0,
            lambda: ex.spin_once(timeout_sec=0.01),
            "the plant to finish",
        )
        ros.drain(lambda: ex.spin_once(timeout_sec=0.01), lambda: len(poses) + len(wrenches))
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(2)
        codes = {n: p.wait(20) for n, p in procs.items()}
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return poses, wrenches, codes


def test_graph_matches_in_process_loop(graph_run):
    poses, wrenches, codes = graph_run
    assert codes["mujoco_plant"] == 0
    n = round(DURATION / 1e-3)
    assert sorted(poses) == [k * 1_000_000 for k in range(n + 1)]
    log = InProcessLoop(load_scenario("platform_collision")).run(DURATION)
    x_graph = np.array([poses[k * 1_000_000] for k in range(n)])
    F_graph = np.array([wrenches[k * 1_000_000] for k in range(n)])
    dx = np.max(np.abs(x_graph - log.x_est))
    dF = np.max(np.abs(F_graph - log.F_est))
    print(f"graph vs in-process over {n} samples: max |dx| {dx:.3e}, max |dF| {dF:.3e}")
    assert np.abs(log.F_est).max() > 10.0  # the run contains the collision
    assert dx < 1e-9
    assert dF < 1e-9
