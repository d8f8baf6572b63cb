"""Imports follow the data flow: a package imports only packages of lower layers.

The layers, lowest first (the README's "Layout" section lists them):

- ``prr_msgs``: the typed interfaces (rosidl);
- ``prr_msgs_py``: the message contract (topics, QoS, frames, conversions, commands);
- ``prr_model``: the robot model, built from the one robot parameter file;
- ``prr_runtime``: the node runtime and the pure fault rules;
- the robot side, each on its own: ``prr_estimation``, ``prr_control``, ``prr_hardware``,
  ``prr_reaction``, ``prr_fts``;
- ``prr_sim``: the MuJoCo plant, contact partners and scenarios (a scenario holds a task
  and a reaction, which it checks with the planner's own parsers);
- ``prr_viz``: markers of a live run;
- ``prr_bag``: bags, replay and animation (drawn with ``prr_viz``'s markers);
- ``prr_bringup``: the graph, its launch, the container;
- ``prr_experiments``: the in-process loop, data sets, training, campaigns and demos.
"""

import ast
from pathlib import Path

import pytest

LAYERS = [
    {"prr_msgs"},
    {"prr_msgs_py"},
    {"prr_model"},
    {"prr_runtime"},
    {"prr_estimation", "prr_control", "prr_hardware", "prr_reaction", "prr_fts"},
    {"prr_sim"},
    {"prr_viz"},
    {"prr_bag"},
    {"prr_bringup"},
    {"prr_experiments"},
]
LAYER = {pkg: i for i, layer in enumerate(LAYERS) for pkg in layer}
SRC = Path(__file__).resolve().parents[1] / "src"
ROBOT_SIDE = LAYERS[4]


def _prr_imports(pkg: str, root: Path = SRC) -> dict[str, list[str]]:
    """Every prr package ``pkg``'s modules import (lazily too), with where."""
    out: dict[str, list[str]] = {}
    for f in sorted((root / pkg / pkg).rglob("*.py")):
        for n in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            names = []
            if isinstance(n, ast.Import):
                names = [a.name for a in n.names]
            elif isinstance(n, ast.ImportFrom) and n.level == 0 and n.module:
                names = [n.module]
            for name in names:
                top = name.split(".")[0]
                if top.startswith("prr_") and top != pkg:
                    out.setdefault(top, []).append(f"{f.name}:{n.lineno}")
    return out


def test_every_package_has_a_layer():
    assert {p.parent.name for p in SRC.glob("*/package.xml")} == set(LAYER)


@pytest.mark.parametrize("pkg", sorted(LAYER))
def test_imports_only_lower_layers(pkg):
    wrong = {dep: where for dep, where in _prr_imports(pkg).items() if LAYER[dep] >= LAYER[pkg]}
    assert not wrong, f"{pkg} (layer {LAYER[pkg]}) imports against the data flow: {wrong}"


def test_the_check_finds_a_lazy_wrong_way_import(tmp_path):
    """The planner node's old task source, a simulation scenario, imported in a function."""
    mod = tmp_path / "prr_reaction" / "prr_reaction" / "planner_node.py"
    mod.parent.mkdir(parents=True)
    mod.write_text("def load():\n    from prr_sim.scenario import load_scenario\n")
    found = _prr_imports("prr_reaction", tmp_path)
    assert found == {"prr_sim": ["planner_node.py:2"]}
    assert LAYER["prr_sim"] >= LAYER["prr_reaction"]
