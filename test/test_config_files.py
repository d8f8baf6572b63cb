"""Every node's config/<node>.yaml holds exactly the node's declared defaults."""

from pathlib import Path

import pytest
import yaml
from helpers.ros import InProcessNode

from prr_bringup.graph import RECORDER, ContainerSpec, load_graph, process_of, share_dir
from prr_control.controller_node import ControllerNode
from prr_estimation.observer_node import ObserverNode
from prr_fts.fts_node import FtsNode
from prr_reaction.classifier_node import ClassifierNode
from prr_reaction.planner_node import PlannerNode
from prr_sim.plant_node import PlantNode

NODES = {
    ("prr_sim", "mujoco_plant"): PlantNode,
    ("prr_estimation", "momentum_observer"): ObserverNode,
    ("prr_control", "impedance_controller"): ControllerNode,
    ("prr_reaction", "reactive_planner"): PlannerNode,
    ("prr_reaction", "clamping_classifier"): ClassifierNode,
    ("prr_fts", "fts_evaluator"): FtsNode,
}


UNLISTED = {"reactive_planner": {"start_pose", "waypoints"}}
"""Parameters a node's YAML only names in a comment: the default start pose is the robot's
home pose (robot.yaml), and the default task has no waypoints (an unset array)."""


@pytest.mark.parametrize("pkg, name", sorted(NODES))
def test_yaml_matches_declared_defaults(pkg, name):
    raw = yaml.safe_load((share_dir(pkg) / "config" / f"{name}.yaml").read_text())
    values = raw[name]["ros__parameters"]
    with InProcessNode(NODES[(pkg, name)]) as n:
        declared = {p: v.value for p, v in n.node._parameters.items()}  # None: not set
    for key, value in values.items():
        assert key in declared, f"{name}.yaml sets unknown parameter {key}"
        if key == "use_sim_time":
            continue
        assert declared[key] == value, f"{name}.yaml: {key} = {value}, node default {declared[key]}"
    missing = set(declared) - set(values) - {"use_sim_time", "start_type_description_service"}
    missing -= UNLISTED.get(name, set())
    assert not missing, f"{name}.yaml does not list {sorted(missing)}"


def test_graph_lists_every_node_with_its_parameter_file():
    specs = load_graph("platform_collision", {"mujoco_plant": {"duration": 1.0}}, compose=False)
    assert {(s.package, s.executable) for s in specs} == set(NODES)
    plant = next(s for s in specs if s.executable == "mujoco_plant")
    # the plant waits for the /clock readers of the five other nodes
    assert plant.params == {
        "scenario": "platform_collision",
        "duration": 1.0,
        "min_clock_subscribers": 5,
    }
    assert all(s.params_file is not None and s.params_file.is_file() for s in specs)
    args = plant.ros_args()
    assert args[:2] == ["--ros-args", "--params-file"] and "scenario:=platform_collision" in args
    with pytest.raises(ValueError, match="not in the graph"):
        load_graph(overrides={"nobody": {"x": 1}})


def test_composed_graph_gives_each_node_its_own_file_and_overrides():
    specs = load_graph(
        "platform_collision",
        {"momentum_observer": {"gain": [30.0, 30.0, 30.0]}, "mujoco_plant": {"duration": 1.0}},
    )
    assert all(isinstance(s, ContainerSpec) for s in specs)
    assert [s.label for s in specs] == ["prr_loop", "prr_estimation"]
    assert {m.executable for s in specs for m in s.members} == {e for _, e in NODES}
    loop, est = specs
    assert process_of(specs, "mujoco_plant") is loop
    assert process_of(specs, "reactive_planner") is est
    classes = {s.label: [p.split(":")[1] for p in s.plugins] for s in specs}
    assert est.ros_args()[:3] == ["--nice", "5", est.plugins[0]]  # yields to the loop
    assert loop.ros_args()[0] == loop.plugins[0]
    fifo = ContainerSpec(loop.name, loop.members, loop.plugins, nice=2, fifo=40)
    assert fifo.ros_args()[:5] == ["--nice", "2", "--fifo", "40", loop.plugins[0]]
    assert classes == {  # delivery order: the controller hears each joint state first
        "prr_loop": ["PlantNode", "ControllerNode", "FtsNode"],
        "prr_estimation": ["ObserverNode", "ClassifierNode", "PlannerNode"],
    }
    for box in specs:
        args = box.ros_args()
        files = [args[i + 1] for i, a in enumerate(args) if a == "--params-file"]
        assert [Path(f).stem for f in files] == [m.executable for m in box.members]
    args = est.ros_args()
    assert "momentum_observer:gain:=[30.0, 30.0, 30.0]" in args
    assert "reactive_planner:speed:=0.25" in args  # the task from the scenario
    assert any(a.startswith("reactive_planner:waypoints:=[") for a in args)
    assert "momentum_observer:use_sim_time:=true" in args
    assert "mujoco_plant:duration:=1.0" in loop.ros_args()


def test_recording_puts_the_recorder_into_the_estimation_container(tmp_path):
    specs = load_graph("platform_collision", record=tmp_path / "bag")
    est = process_of(specs, RECORDER)
    assert est.label == "prr_estimation" and est.names[-1] == RECORDER
    assert f"{RECORDER}:output:={tmp_path / 'bag'}" in est.ros_args()
    assert "prr_bag.recorder:RecorderNode" in est.ros_args()
    with pytest.raises(ValueError, match="composed"):
        load_graph("platform_collision", record=tmp_path / "bag", compose=False)


def test_separate_graph_is_one_process_per_node():
    specs = load_graph("platform_collision", compose=False)
    assert sorted(s.label for s in specs) == sorted(e for _, e in NODES)


def test_hardware_graph_puts_the_bridge_in_the_plants_place():
    specs = load_graph(
        "platform_collision",
        {"impedance_controller": {"sync": "latest"}},
        hardware={"peer_address": "127.0.0.1"},
    )
    assert sorted(s.label for s in specs) == ["prr_estimation", "prr_loop"]
    loop = process_of(specs, "hardware_bridge")
    assert loop.label == "prr_loop"
    # the bridge first, where the plant was, beside the controller; the plugin is its class
    assert loop.names == ["hardware_bridge", "impedance_controller", "fts_evaluator"]
    assert loop.plugins[0] == "prr_hardware.bridge_node:BridgeNode"
    bridge = loop.members[0]
    assert bridge.package == "prr_hardware" and bridge.params == {"peer_address": "127.0.0.1"}
    assert bridge.params_file.name == "hardware_bridge.yaml"
    args = specs[0].ros_args() + specs[1].ros_args()
    assert "impedance_controller:sync:=latest" in args
    assert "momentum_observer:use_sim_time:=false" in args
    assert "impedance_controller:use_sim_time:=false" in args
    separate = load_graph("platform_collision", compose=False, hardware={})
    assert "hardware_bridge" in [s.label for s in separate]
    assert "mujoco_plant" not in [s.label for s in separate]


def test_the_plant_waits_for_the_clock_readers_of_the_other_processes(tmp_path):
    def readers(**kw) -> int:
        specs = load_graph("free_motion", **kw)
        box = process_of(specs, "mujoco_plant")
        (plant,) = [m for m in box.members if m.executable == "mujoco_plant"]
        return plant.params.get("min_clock_subscribers")

    assert readers() == 5  # observer, controller, classifier, planner, FTS evaluator
    assert readers(record=tmp_path / "bag") == 6  # and the recorder
    assert readers(visualize=True) == 5  # the optional visualizer is not waited for
    assert readers(compose=False, visualize=True) == 5
    assert readers(overrides={"mujoco_plant": {"min_clock_subscribers": 1}}) == 1
    assert readers(use_sim_time=False) is None  # wall time: no /clock
