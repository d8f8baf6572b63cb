"""The graph's namespace and its split into processes (``--namespace``, ``--only``)."""

import pytest
from rosgraph_msgs.msg import Clock

from prr_bringup.graph import ContainerSpec, load_graph, namespace_args, namespace_of, select
from prr_msgs_py import topics


def test_namespace_spelling():
    assert namespace_of("left") == namespace_of("/left/") == "/left"
    assert namespace_of("") == namespace_of("/") == ""
    assert namespace_args("") == []
    assert namespace_args("left") == ["-r", "__ns:=/left", "-r", "/clock:=/left/clock"]


def test_every_process_gets_the_namespace_and_its_own_clock():
    for compose in (True, False):
        specs = load_graph("platform_collision", namespace="left", compose=compose)
        assert specs
        for s in specs:
            args = s.ros_args()
            cut = args.index("--ros-args")
            ros = args[cut + 1 : cut + 5]
            assert ros == ["-r", "__ns:=/left", "-r", "/clock:=/left/clock"], s.label
    for s in load_graph("platform_collision"):  # the root: no remapping at all
        assert "-r" not in s.ros_args()


def test_only_starts_the_named_processes():
    specs = load_graph("platform_collision", only=["prr_loop"])
    assert [s.label for s in specs] == ["prr_loop"]
    assert isinstance(specs[0], ContainerSpec)
    assert specs[0].names == ["mujoco_plant", "impedance_controller", "fts_evaluator"]
    both = load_graph("platform_collision", only=["prr_estimation", "prr_loop"])
    assert [s.label for s in both] == [s.label for s in load_graph("platform_collision")]
    alone = load_graph("platform_collision", compose=False, only=["reactive_planner"])
    assert [s.label for s in alone] == ["reactive_planner"]


def test_only_refuses_what_is_no_process():
    with pytest.raises(ValueError, match="runs in container prr_loop"):
        load_graph("platform_collision", only=["impedance_controller"])
    with pytest.raises(ValueError, match="no process 'nothing'"):
        select(load_graph("platform_collision"), ["nothing"])


def test_parameters_reach_the_nodes_in_their_namespace():
    # rcl matches `mujoco_plant:` (file) and `-p mujoco_plant:key:=v` only at the root: in a
    # namespace each node gets one file keyed by its fully qualified name.
    import yaml

    over = {"mujoco_plant": {"duration": 1.0}, "reactive_planner": {"sync": "latest"}}
    (loop, est) = load_graph("platform_collision", over, namespace="left")
    for box in (loop, est):
        args = box.ros_args()
        assert "-p" not in args
        files = [args[i + 1] for i, a in enumerate(args) if a == "--params-file"]
        docs = [yaml.safe_load(open(f)) for f in files]
        assert [next(iter(d)) for d in docs] == [f"/left/{n}" for n in box.names]
    plant = yaml.safe_load(open(loop.ros_args()[loop.ros_args().index("--params-file") + 1]))
    values = plant["/left/mujoco_plant"]["ros__parameters"]
    assert values["duration"] == 1.0 and values["scenario"] == "platform_collision"
    assert values["expected_command_publisher"] == "impedance_controller"  # the package file


def test_the_time_source_follows_the_clock_remap():
    # rclpy's time source subscribes to the absolute /clock: the remap of namespace_args
    # moves it to the graph's own clock, as the plant's publisher.
    import rclpy
    from rclpy.parameter import Parameter

    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=["--ros-args", *namespace_args("left")])
    try:
        node = rclpy.create_node(
            "n", context=ctx, parameter_overrides=[Parameter("use_sim_time", value=True)]
        )
        assert node.get_namespace() == "/left"
        assert [s.topic_name for s in node.subscriptions] == ["/left/clock"]
        assert node.create_publisher(Clock, topics.CLOCK, 1).topic_name == "/left/clock"
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
