"""What the launch file starts (``prr_bringup.launch_nodes``) for its ``namespace:=`` and
``only:=`` arguments, and that it is what ``bringup`` would start."""

from pathlib import Path

import pytest
import yaml

from prr_bringup import bringup
from prr_bringup.graph import load_graph, share_dir
from prr_bringup.launch_nodes import LaunchNode, launch_nodes, split_only

SCENARIO = "platform_collision"


def _params(file: str) -> tuple[str, dict]:
    doc = yaml.safe_load(Path(file).read_text(encoding="utf-8"))
    ((key, body),) = doc.items()
    return key, body["ros__parameters"]


def _package_params(package: str, executable: str) -> dict:
    f = share_dir(package) / "config" / f"{executable}.yaml"
    if not f.is_file():
        return {}
    data = yaml.safe_load(f.read_text(encoding="utf-8")) or {}
    return dict((data.get(executable) or data.get("/**") or {}).get("ros__parameters", {}))


def test_the_root_graph_is_two_containers_without_a_namespace():
    loop, est = launch_nodes(SCENARIO)
    for n in (loop, est):
        assert n.package == "prr_bringup" and n.executable == "prr_container"
        assert n.name is None and n.namespace is None and n.remappings == ()
    assert loop.arguments == (
        "prr_sim.plant_node:PlantNode",
        "prr_control.controller_node:ControllerNode",
        "prr_fts.fts_node:FtsNode",
    )
    assert est.arguments[:2] == ("--nice", "5") and len(est.arguments) == 5
    assert loop.nodes == ("/mujoco_plant", "/impedance_controller", "/fts_evaluator")
    assert est.nodes == ("/momentum_observer", "/clamping_classifier", "/reactive_planner")
    assert loop.ends_launch and not est.ends_launch
    assert [_params(f)[0] for f in loop.parameters] == list(loop.nodes)


def test_a_namespace_moves_every_node_and_remaps_its_clock():
    for ns in ("left", "/left", "/left/"):
        nodes = launch_nodes(SCENARIO, ns)
        assert [n.namespace for n in nodes] == ["/left", "/left"]
        assert all(n.remappings == (("/clock", "/left/clock"),) for n in nodes)
        for n in nodes:
            assert all(name.startswith("/left/") for name in n.nodes)
            assert [_params(f)[0] for f in n.parameters] == list(n.nodes)


def test_only_starts_the_named_processes():
    assert split_only("") is None and split_only(" a, b ,") == ["a", "b"]
    (loop,) = launch_nodes(SCENARIO, "m1", "prr_loop")
    assert loop.nodes == ("/m1/mujoco_plant", "/m1/impedance_controller", "/m1/fts_evaluator")
    (est,) = launch_nodes(SCENARIO, "m2", "prr_estimation")
    assert est.nodes[0] == "/m2/momentum_observer" and not est.ends_launch
    both = launch_nodes(SCENARIO, "", "prr_estimation,prr_loop")
    assert [n.nodes for n in both] == [n.nodes for n in launch_nodes(SCENARIO)]
    with pytest.raises(ValueError, match="runs in container prr_loop"):
        launch_nodes(SCENARIO, "", "impedance_controller")


def test_record_and_visualize_join_as_bringup_places_them(tmp_path):
    nodes = launch_nodes(SCENARIO, "r", record=str(tmp_path / "bag"), visualize=True)
    assert [n.nodes[-1] for n in nodes if n.name is None] == [
        "/r/fts_evaluator",
        "/r/prr_bag_recorder",
    ]
    (viz,) = [n for n in nodes if n.name is not None]
    assert (viz.package, viz.executable, viz.name) == ("prr_viz", "visualizer", "visualizer")
    assert viz.namespace == "/r" and viz.arguments == ()
    rec = next(n for n in nodes if "/r/prr_bag_recorder" in n.nodes)
    i = rec.nodes.index("/r/prr_bag_recorder")
    assert _params(rec.parameters[i])[1]["output"] == str(tmp_path / "bag")


@pytest.mark.parametrize("only", ["prr_estimation", "prr_loop"])
def test_it_agrees_with_what_bringup_dumps_for_namespace_and_only(tmp_path, only, capsys):
    ns, over = "west", "mujoco_plant.duration=1.5"
    argv = ["--scenario", SCENARIO, "--namespace", ns, "--only", only, "--set", over]
    assert bringup.main([*argv, "--dump-params", str(tmp_path)]) == 0
    dumped = {}
    for f in sorted(tmp_path.glob("*.yaml")):
        dumped.update([_params(str(f))])
    (proc,) = launch_nodes(SCENARIO, ns, only, overrides=bringup.parse_overrides([over]))
    assert set(dumped) == set(proc.nodes)  # the same nodes, keyed by the same full names
    (spec,) = load_graph(SCENARIO, bringup.parse_overrides([over]), namespace=ns, only=[only])
    args = spec.ros_args()
    files = [args[i + 1] for i, a in enumerate(args) if a == "--params-file"]
    assert list(proc.parameters) == files  # the very files bringup passes
    cut = args.index("--ros-args")
    assert list(proc.arguments) == args[:cut]
    assert args[cut + 1 : cut + 5] == ["-r", f"__ns:=/{ns}", "-r", f"/clock:=/{ns}/clock"]
    for file, member in zip(proc.parameters, spec.members, strict=True):
        key, values = _params(file)
        assert values == {**_package_params(member.package, member.executable), **dumped[key]}
    if only == "prr_loop":
        assert dumped[f"/{ns}/mujoco_plant"]["duration"] == 1.5


def test_node_kwargs_are_launch_ros_node_arguments():
    n = LaunchNode(
        "p", "e", "e", "/x", ("f.yaml",), (("/clock", "/x/clock"),), (), ("/x/e",), False
    )
    assert n.node_kwargs() == {
        "package": "p",
        "executable": "e",
        "name": "e",
        "namespace": "/x",
        "parameters": ["f.yaml"],
        "remappings": [("/clock", "/x/clock")],
        "arguments": [],
    }
