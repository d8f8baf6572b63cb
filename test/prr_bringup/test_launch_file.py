"""``launch/prr_graph.launch.py`` without ``launch`` and ``launch_ros`` (no wheels): it imports
them only when ``ros2 launch`` calls it, and its Node actions are the ones
``prr_bringup.launch_nodes`` describes, checked with minimal fakes of both packages that
record what the file builds."""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

import pytest

from prr_bringup import launch_nodes as ln

LAUNCH_FILE = Path(__file__).resolve().parents[2] / "src/prr_bringup/launch/prr_graph.launch.py"
SCENARIO = "platform_collision"


def _load():
    spec = importlib.util.spec_from_file_location("prr_graph_launch", LAUNCH_FILE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class _Recorded:
    """A fake launch action: keeps its arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class _Config:
    def __init__(self, name: str):
        self.name = name

    def perform(self, context) -> str:
        return context.launch_configurations[self.name]


@pytest.fixture
def fake_launch(monkeypatch):
    """``launch``, ``launch.actions``, ``launch.substitutions``, ``launch_ros`` and
    ``launch_ros.actions`` as modules of recording fakes."""
    mods = {
        "launch": {"LaunchDescription": type("LaunchDescription", (_Recorded,), {})},
        "launch.actions": {
            "DeclareLaunchArgument": type("DeclareLaunchArgument", (_Recorded,), {}),
            "OpaqueFunction": type("OpaqueFunction", (_Recorded,), {}),
            "Shutdown": type("Shutdown", (_Recorded,), {}),
        },
        "launch.substitutions": {"LaunchConfiguration": _Config},
        "launch_ros": {},
        "launch_ros.actions": {"Node": type("Node", (_Recorded,), {})},
    }
    for name, attrs in mods.items():
        m = types.ModuleType(name)
        m.__dict__.update(attrs)
        monkeypatch.setitem(sys.modules, name, m)
    return mods


def test_the_launch_file_imports_without_launch(monkeypatch):
    for name in ("launch", "launch.actions", "launch_ros", "launch_ros.actions"):
        monkeypatch.setitem(sys.modules, name, None)  # any import of them fails
    mod = _load()
    assert mod.launch_nodes is ln.launch_nodes
    with pytest.raises(ImportError):
        mod.generate_launch_description()


def _launch(mod, **args) -> list:
    ld = mod.generate_launch_description()
    (entities,) = ld.args
    declared = {e.args[0]: e.kwargs["default_value"] for e in entities[:-1]}
    assert set(declared) == {"scenario", "namespace", "only", "record", "visualize"}
    opaque = entities[-1]
    context = types.SimpleNamespace(launch_configurations={**declared, **args})
    return opaque.kwargs["function"](context)


@pytest.mark.parametrize(
    "namespace, only",
    [("", ""), ("left", ""), ("left", "prr_loop"), ("/m2", "prr_estimation")],
)
def test_its_nodes_are_the_launch_descriptions(fake_launch, monkeypatch, namespace, only):
    mod = _load()
    calls = []

    def spy(*args, **kwargs):
        calls.append((args, kwargs))
        return ln.launch_nodes(*args, **kwargs)

    monkeypatch.setattr(mod, "launch_nodes", spy)
    nodes = _launch(mod, scenario=SCENARIO, namespace=namespace, only=only)
    assert calls == [((SCENARIO, namespace, only), {"record": "", "visualize": False})]
    want = ln.launch_nodes(SCENARIO, namespace, only)
    assert [type(n).__name__ for n in nodes] == ["Node"] * len(want)
    for n, w in zip(nodes, want, strict=True):
        kw = dict(n.kwargs)
        on_exit = kw.pop("on_exit")
        assert kw.pop("output") == "screen"
        assert kw == w.node_kwargs()
        assert (type(on_exit).__name__ == "Shutdown") == w.ends_launch
        assert on_exit is None or w.ends_launch
    ns = namespace.strip("/")
    assert all(n.kwargs["namespace"] == (f"/{ns}" if ns else None) for n in nodes)
    if only:
        assert len(nodes) == 1


def test_record_and_visualize_arguments_reach_the_graph(fake_launch, tmp_path):
    bag = str(tmp_path / "bag")
    nodes = _launch(_load(), scenario=SCENARIO, record=bag, visualize="true")
    want = ln.launch_nodes(SCENARIO, record=bag, visualize=True)
    assert len(nodes) == 3
    assert [n.kwargs["executable"] for n in nodes] == [w.executable for w in want]
    assert [n.kwargs["parameters"] for n in nodes] == [list(w.parameters) for w in want]
