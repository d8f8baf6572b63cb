"""What ``launch/prr_graph.launch.py`` starts, as data: one :class:`LaunchNode` per process.

The launch file only turns these into ``launch_ros.actions.Node`` actions (their fields are
that action's keyword arguments), so the graph it starts is tested here without ``launch``:
the same processes, namespace, clock remap and parameters as ``bringup`` (both read
:func:`prr_bringup.graph.load_graph`).
"""

from __future__ import annotations

import dataclasses

from prr_bringup.graph import (
    ContainerSpec,
    NodeSpec,
    load_graph,
    namespace_of,
    namespace_remaps,
    namespaced_file,
)

PLANT = "mujoco_plant"
"""The node whose process ends the launch when it exits (the run is over)."""


@dataclasses.dataclass(frozen=True)
class LaunchNode:
    """One process of the graph, as ``launch_ros.actions.Node`` takes it.

    ``name`` is the node's name for a lone node and None for a container (a rename would
    apply to every node it composes); ``namespace`` None at the root. ``parameters`` are
    ``--params-file`` files, one per node, keyed by the node's fully qualified name (its
    package file's values and the scenario's and the overrides'), so they apply in any
    namespace. ``arguments`` go before ``--ros-args``: a container's options and node
    classes. ``nodes``: the fully qualified names of the nodes the process runs.
    """

    package: str
    executable: str
    name: str | None
    namespace: str | None
    parameters: tuple[str, ...]
    remappings: tuple[tuple[str, str], ...]
    arguments: tuple[str, ...]
    nodes: tuple[str, ...]
    ends_launch: bool

    def node_kwargs(self) -> dict:
        """The keyword arguments of ``launch_ros.actions.Node`` but ``output`` and
        ``on_exit``."""
        return {
            "package": self.package,
            "executable": self.executable,
            "name": self.name,
            "namespace": self.namespace,
            "parameters": list(self.parameters),
            "remappings": list(self.remappings),
            "arguments": list(self.arguments),
        }


def launch_node(spec: NodeSpec | ContainerSpec) -> LaunchNode:
    """The :class:`LaunchNode` of one process of :func:`~prr_bringup.graph.load_graph`."""
    ns = namespace_of(spec.namespace)
    members = spec.members
    return LaunchNode(
        package=spec.package,
        executable=spec.executable,
        name=None if isinstance(spec, ContainerSpec) else spec.executable,
        namespace=ns or None,
        parameters=tuple(str(namespaced_file(m)) for m in members),
        remappings=tuple(namespace_remaps(ns)),
        arguments=tuple(spec.options() if isinstance(spec, ContainerSpec) else ()),
        nodes=tuple(f"{ns}/{m.executable}" for m in members),
        ends_launch=any(m.executable == PLANT for m in members),
    )


def split_only(text: str) -> list[str] | None:
    """The launch argument ``only:=a,b`` as ``load_graph``'s ``only`` (None: every process)."""
    return [p.strip() for p in text.split(",") if p.strip()] or None


def launch_nodes(
    scenario: str = "",
    namespace: str = "",
    only: str | list[str] | None = None,
    record: str = "",
    visualize: bool = False,
    overrides: dict[str, dict] | None = None,
) -> list[LaunchNode]:
    """The processes the launch file starts for its arguments: ``scenario`` (a name or a
    YAML path, ``""``: the nodes' defaults), ``namespace`` (``""``: the root), ``only``
    (comma-separated processes, as ``bringup --only``), ``record`` (a bag directory,
    ``""``: none), ``visualize`` and per-node parameter ``overrides``.

    Raises ValueError for an ``only`` that names no process (see
    :func:`prr_bringup.graph.select`)."""
    if isinstance(only, str):
        only = split_only(only)
    specs = load_graph(
        scenario or None,
        overrides,
        record=record or None,
        visualize=visualize,
        namespace=namespace,
        only=only,
    )
    return [launch_node(s) for s in specs]
