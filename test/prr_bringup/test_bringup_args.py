"""bringup's refusals before anything starts (a ``--set`` of an unknown node or parameter)
and its exit code for a run that ``--timeout`` cut short; no process is started."""

import re
from pathlib import Path

import pytest

from prr_bringup import bringup
from prr_bringup.expand import node_parameters
from prr_bringup.graph import (
    RECORDER,
    OverrideError,
    check_parameter_names,
    load_graph,
    process_of,
)


@pytest.fixture
def nothing_starts(monkeypatch):
    """Fail the test if bringup starts a process or a graph."""

    def refuse(*args, **kwargs):
        raise AssertionError("bringup started something")

    monkeypatch.setattr(bringup, "start", refuse)
    monkeypatch.setattr(bringup, "run_graph", refuse)


def _refusal(capsys, argv: list[str]) -> str:
    """bringup's one line on stderr for ``argv``, which it must refuse with exit code 2."""
    assert bringup.main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("[bringup] refused, nothing started: ")
    return err[0]


@pytest.mark.usefixtures("nothing_starts")
def test_an_unknown_parameter_is_refused_naming_node_and_parameter(capsys):
    said = _refusal(capsys, ["--set", "mujoco_plant.no_such=1"])
    assert "--set mujoco_plant.no_such: node mujoco_plant has no parameter 'no_such'" in said
    assert "(not in mujoco_plant.yaml)" in said


@pytest.mark.usefixtures("nothing_starts")
def test_a_parameter_typo_is_refused_with_close_matches(capsys):
    argv = ["--scenario", "free_motion", "--set", "reactive_planner.eps_rr=[1,1,1]"]
    said = _refusal(capsys, argv)
    assert "node reactive_planner has no parameter 'eps_rr'" in said
    assert "did you mean eps_r" in said


@pytest.mark.usefixtures("nothing_starts")
def test_an_unknown_node_is_refused_in_one_line(capsys):
    said = _refusal(capsys, ["--set", "nosuchnode.x=1"])
    assert "--set nosuchnode.x: node nosuchnode is not in the graph" in said
    assert "mujoco_plant" in said  # the graph's nodes are listed
    said = _refusal(capsys, ["--set", "mujoco_plnt.duration=1"])
    assert said.endswith("did you mean mujoco_plant?")


@pytest.mark.usefixtures("nothing_starts")
def test_a_node_of_another_mode_says_how_to_have_it(capsys):
    said = _refusal(capsys, ["--set", "hardware_bridge.peer_address=10.0.0.2"])
    assert "(bringup --hardware)" in said
    said = _refusal(capsys, ["--hardware", "--set", "mujoco_plant.duration=1"])
    assert "hardware_bridge runs in its place" in said
    said = _refusal(capsys, ["--hardware", "--set", "hardware_bridge.prot=1"])
    assert "node hardware_bridge has no parameter 'prot'" in said and "port" in said
    said = _refusal(capsys, ["--set", "visualizer.rate=10"])
    assert "(bringup --visualize)" in said


@pytest.mark.usefixtures("nothing_starts")
def test_a_set_without_a_value_is_refused(capsys):
    said = _refusal(capsys, ["--set", "mujoco_plant.duration"])
    assert "expected node.param=value" in said


@pytest.mark.usefixtures("nothing_starts")
def test_the_refusal_comes_before_dump_params_writes_anything(capsys, tmp_path):
    _refusal(capsys, ["--set", "fts_evaluator.output=x", "--dump-params", str(tmp_path)])
    assert not list(tmp_path.iterdir())


def test_load_graph_refuses_unknown_names_with_a_value_error():
    with pytest.raises(OverrideError, match=r"has no parameter 'eps_rr'.*did you mean eps_r"):
        load_graph("free_motion", {"reactive_planner": {"eps_rr": [1.0, 1.0, 1.0]}})
    with pytest.raises(ValueError, match="not in the graph"):
        load_graph(overrides={"nobody": {"x": 1}})
    with pytest.raises(ValueError, match="hardware_bridge has no parameter 'prot'"):
        load_graph(hardware={"prot": 1})


def test_every_legitimate_name_is_accepted():
    load_graph(
        None,  # no scenario: a task by hand, with the parameters its expansion would set
        {
            "reactive_planner": {"start_pose": [0.0, 0.0, 0.0], "waypoints": [], "speed": 0.1},
            "mujoco_plant": {"use_sim_time": False, "duration": 1.0, "scenario": "free_motion"},
            "fts_evaluator": {"output_json": "/tmp/contacts.json", "body_region": "hand"},
            RECORDER: {"topics": ["/prr/joint_states"]},  # no parameter file: not checked
        },
        record="/tmp/never_written_bag",
    )
    load_graph(  # the bridge's parameters, as bridge_demo gives them
        "free_motion",
        {"impedance_controller": {"sync": "latest", "setpoint_timeout": 1.0}},
        hardware={"port": 47000, "peer_port": 47001, "time_scale": 2.0, "min_subscribers": 2},
    )


ROOT = Path(__file__).resolve().parents[2]
SET = re.compile(r"--set ([a-z_]+\.[a-z_]+=\S+)")


def _documented_sets() -> list[tuple[str, bool]]:
    """Each ``--set NODE.PARAM=VALUE`` of the README and docs (but the placeholder
    ``node.param=value``), and whether its line says ``--hardware``."""
    out = []
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("**/*.md"))]:
        for line in doc.read_text(encoding="utf-8").splitlines():
            sets = [m for m in SET.findall(line) if not m.startswith("node.param=")]
            out += [(m, "--hardware" in line) for m in sets]
    return sorted(set(out))


def test_the_docs_have_sets_to_check():
    assert len(_documented_sets()) >= 3


@pytest.mark.parametrize("item, hardware", _documented_sets())
def test_every_documented_set_is_accepted(item, hardware):
    overrides = bringup.parse_overrides([item])
    bridge = overrides.pop("hardware_bridge", {}) if hardware else None
    load_graph("free_motion", overrides, hardware=bridge)


@pytest.mark.parametrize("scenario", ["platform_collision", "clamp_chain1_open"])
def test_what_a_scenario_expands_to_passes_the_name_check(scenario):
    for spec in load_graph(scenario, compose=False, visualize=True):
        check_parameter_names(spec, node_parameters(scenario, spec.executable))


@pytest.mark.parametrize(
    "plant_code, failed, cut, code",
    [
        (0, False, False, 0),  # the plant's normal end
        (0, False, True, bringup.TIMEOUT_EXIT),  # the timeout came first
        (0, True, False, 1),  # another process failed
        (0, True, True, 1),  # ... and a failure counts before the cut
        (None, False, True, 1),  # the plant did not stop
        (-11, False, True, 128 + 11),  # the plant's own failure is its code
        (4, True, False, 4),
    ],
)
def test_run_exit_code(plant_code, failed, cut, code):
    assert bringup.run_exit_code(plant_code, failed, cut) == code


def test_a_timeout_ends_only_a_plant_that_runs_until_stopped():
    def endless(overrides=None, **kw) -> bool:
        specs = load_graph("free_motion", overrides, **kw)
        plant = "hardware_bridge" if "hardware" in kw else "mujoco_plant"
        return bringup.runs_until_stopped(process_of(specs, plant), plant)

    assert not endless()  # the scenario's duration (mujoco_plant.yaml: -1)
    assert not endless({"mujoco_plant": {"duration": 60}})
    assert endless({"mujoco_plant": {"duration": 0.0}})  # forever
    assert endless(compose=False, hardware={})  # the bridge has no duration


def test_a_clock_period_beyond_a_nodes_future_tolerance_is_refused(capsys):
    code = bringup.main(
        ["--scenario", "free_motion", "--set", "mujoco_plant.clock_period=500", "--timeout", "1"]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert "future_tolerance 0.2 s must exceed the plant's /clock period, 0.5 s" in err, err


def test_visualize_with_hardware_is_refused(capsys):
    with pytest.raises(SystemExit) as exc:
        bringup.main(["--hardware", "--visualize"])
    assert exc.value.code == 2
    assert "not with --hardware" in capsys.readouterr().err
