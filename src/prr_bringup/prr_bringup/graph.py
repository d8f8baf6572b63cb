"""The node graph as data (config/graph.yaml), shared by ``bringup`` and the launch file."""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import os
import tempfile
from pathlib import Path

import yaml

from prr_bringup.expand import node_parameters, parameter_names
from prr_msgs_py import topics


def namespace_of(name: str) -> str:
    """``left``, ``/left`` or ``/left/`` as a ROS namespace (``/left``); ``""`` or ``/``:
    the root, ``""``."""
    name = name.strip("/")
    return f"/{name}" if name else ""


def namespace_remaps(namespace: str) -> list[tuple[str, str]]:
    """The remappings a graph in ``namespace`` needs besides the namespace itself: its own
    clock, ``("/clock", "/NAME/clock")`` (``/clock`` is global in ROS). ``[]`` at the root."""
    ns = namespace_of(namespace)
    return [(topics.CLOCK, topics.clock_of(ns))] if ns else []


def namespace_args(namespace: str) -> list[str]:
    """ROS arguments that move a process's nodes into ``namespace``: ``-r __ns:=/NAME``
    (every relative name of ``prr_msgs_py.topics`` follows) and ``-r /clock:=/NAME/clock``
    (the graph's own clock, for its plant and every time source). ``[]`` at the root."""
    ns = namespace_of(namespace)
    if not ns:
        return []
    args = ["-r", f"__ns:={ns}"]
    for src, dst in namespace_remaps(ns):
        args += ["-r", f"{src}:={dst}"]
    return args


def _param_args(params: dict, node: str | None = None) -> list[str]:
    """``-p [node:]key:=value`` for each parameter (booleans as ROS spells them, an empty
    string quoted: a bare ``key:=`` is no value)."""
    prefix = f"{node}:" if node else ""
    out = []
    for k, v in params.items():
        if isinstance(v, bool):
            v = "true" if v else "false"
        elif v == "":
            v = '""'
        out += ["-p", f"{prefix}{k}:={v}"]
    return out


def file_parameters(spec: NodeSpec) -> dict:
    """The parameters of ``spec``'s package file (its ``ros__parameters`` under the node's
    name or ``/**``), ``{}`` without a file."""
    if spec.params_file is None:
        return {}
    data = yaml.safe_load(spec.params_file.read_text(encoding="utf-8")) or {}
    return dict((data.get(spec.executable) or data.get("/**") or {}).get("ros__parameters", {}))


RCLPY_PARAMETERS = frozenset({"use_sim_time", "start_type_description_service"})
"""Parameters every rclpy node declares itself."""


class OverrideError(ValueError):
    """An override for a node that is not in the graph, or for a parameter the node's
    parameter file does not list. ``node`` and ``param`` name it."""

    def __init__(self, message: str, node: str, param: str):
        super().__init__(message)
        self.node = node
        self.param = param


def _close(name: str, names) -> str:
    """``"; did you mean a, b?"`` for the names of ``names`` close to ``name``, or ``""``."""
    near = difflib.get_close_matches(name, sorted(names), n=3)
    return f"; did you mean {', '.join(near)}?" if near else ""


def check_parameter_names(spec: NodeSpec, overrides: dict) -> None:
    """Raise :class:`OverrideError` for a name in ``overrides`` that ``spec`` has no
    parameter of: not in its package file, not one the scenario expansion sets
    (:func:`prr_bringup.expand.parameter_names`), not rclpy's own. rcl would hand it to the
    node, which never reads it. A node without a package file (the bag recorder) is not
    checked."""
    if spec.params_file is None:
        return
    known = set(file_parameters(spec)) | parameter_names(spec.executable) | RCLPY_PARAMETERS
    for key in overrides:
        if key not in known:
            raise OverrideError(
                f"node {spec.executable} has no parameter '{key}' (not in "
                f"{spec.params_file.name}){_close(key, known)}",
                spec.executable,
                key,
            )


def namespaced_file(spec: NodeSpec) -> Path:
    """One ``--params-file`` for ``spec`` in its namespace: its package file's parameters
    and its overrides, keyed by its fully qualified name (``/left/mujoco_plant``; at the
    root ``/mujoco_plant``). rcl matches a file's ``mujoco_plant:`` and a
    ``-p mujoco_plant:key:=value`` only in the root namespace. Named by its content, so
    concurrent graphs never share a half-written one."""
    values = file_parameters(spec)
    values.update(spec.params)
    doc = {f"{spec.namespace}/{spec.executable}": {"ros__parameters": values}}
    text = yaml.safe_dump(doc, sort_keys=False)
    digest = hashlib.sha1(text.encode()).hexdigest()[:16]
    path = (
        Path(tempfile.gettempdir())
        / f"prr_params_{os.getuid()}"
        / f"{spec.executable}-{digest}.yaml"
    )
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(path)
    return path


@dataclasses.dataclass
class NodeSpec:
    """One node of the graph: what to start and with which parameters."""

    package: str
    executable: str
    params_file: Path | None
    params: dict
    namespace: str = ""  # "" (the root) or "/NAME"

    @property
    def label(self) -> str:
        """The process's name in logs and process tables."""
        return self.executable

    @property
    def members(self) -> list[NodeSpec]:
        """The nodes of this process: this one (as :attr:`ContainerSpec.members`)."""
        return [self]

    def ros_args(self) -> list[str]:
        """``--ros-args`` for this node (namespace, parameter file, then single overrides)."""
        args = ["--ros-args", *namespace_args(self.namespace)]
        if self.namespace:
            return [*args, "--params-file", str(namespaced_file(self))]
        if self.params_file is not None:
            args += ["--params-file", str(self.params_file)]
        return args + _param_args(self.params)


@dataclasses.dataclass
class ContainerSpec:
    """Nodes composed into one ``prr_container`` process (see ``prr_bringup.container``)."""

    name: str
    members: list[NodeSpec]
    plugins: list[str]
    package: str = "prr_bringup"
    executable: str = "prr_container"
    nice: int = 0
    fifo: int = 0  # SCHED_FIFO priority, 0 for the ordinary scheduler
    namespace: str = ""  # "" (the root) or "/NAME", for every member

    @property
    def label(self) -> str:
        """The process's name in logs and process tables."""
        return self.name

    @property
    def names(self) -> list[str]:
        """The executables (node names) composed here."""
        return [m.executable for m in self.members]

    def options(self) -> list[str]:
        """The arguments before ``--ros-args``: the priority options, then the node classes."""
        args = ["--nice", str(self.nice)] if self.nice else []
        if self.fifo:
            args += ["--fifo", str(self.fifo)]
        return [*args, *self.plugins]

    def ros_args(self) -> list[str]:
        """Node classes, then ``--ros-args``: every member's file and its own overrides."""
        args = [*self.options(), "--ros-args", *namespace_args(self.namespace)]
        if self.namespace:
            return args + [
                a for m in self.members for a in ("--params-file", str(namespaced_file(m)))
            ]
        for m in self.members:
            if m.params_file is not None:
                args += ["--params-file", str(m.params_file)]
        for m in self.members:
            args += _param_args(m.params, m.executable)
        return args


def prefixes() -> list[Path]:
    """Install prefixes on AMENT_PREFIX_PATH."""
    return [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]


def share_dir(package: str) -> Path:
    """The installed share directory of a package, or its source directory."""
    for p in prefixes():
        d = p / "share" / package
        if d.is_dir():
            return d
    src = Path(__file__).resolve().parents[2] / package
    if src.is_dir():
        return src
    raise FileNotFoundError(f"package {package} not found on AMENT_PREFIX_PATH")


def executable_path(package: str, executable: str) -> Path:
    """``<prefix>/lib/<package>/<executable>``, where ``ros2 run`` finds it."""
    for p in prefixes():
        exe = p / "lib" / package / executable
        if exe.is_file():
            return exe
    raise FileNotFoundError(f"executable {package}/{executable} not installed (colcon build first)")


RECORDER = "prr_bag_recorder"
"""Node name of the composed bag recorder (``prr_bag.recorder:RecorderNode``)."""


def process_of(specs: list[NodeSpec | ContainerSpec], executable: str) -> NodeSpec | ContainerSpec:
    """The process (node or container) that runs ``executable``."""
    for s in specs:
        if s.label == executable or (isinstance(s, ContainerSpec) and executable in s.names):
            return s
    raise KeyError(f"{executable} is not in the graph")


def load_graph(
    scenario: str | None = None,
    overrides: dict[str, dict] | None = None,
    path: str | os.PathLike | None = None,
    use_sim_time: bool = True,
    compose: bool = True,
    record: str | os.PathLike | None = None,
    visualize: bool = False,
    namespace: str = "",
    only: list[str] | None = None,
    hardware: dict | None = None,
) -> list[NodeSpec | ContainerSpec]:
    """The graph's nodes with their parameter files, scenario and per-node overrides.

    With ``compose`` the nodes of each of the file's ``containers`` are one
    :class:`ContainerSpec`, in the place of the first of them; without, every node is its own
    process.
    ``record``: a bag directory; the recorder joins the container (``compose`` only).
    ``visualize``: also the nodes marked ``optional`` (the visualizer), each its own process.
    ``namespace``: every node's (``left``: ``/left/prr/joint_states``, ``/left/clock``).
    ``only``: just these processes (container names, or the nodes that run alone), for a
    graph split over machines (:func:`select`).
    ``hardware``: the real robot: the file's ``hardware`` node (``hardware_bridge``) with
    these parameters takes the place of the node it ``replaces`` (the plant), in its
    container too; the graph then runs on wall time whatever ``use_sim_time`` says.
    Raises :class:`OverrideError` (a ValueError) for ``overrides`` or ``hardware`` of a node
    not in the graph or of a parameter its node does not have (:func:`check_parameter_names`).
    """
    ns = namespace_of(namespace)
    path = Path(path) if path else share_dir("prr_bringup") / "config" / "graph.yaml"
    raw = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    optional = {n["executable"] for n in raw["nodes"] if n.get("optional")}
    if not visualize:
        raw["nodes"] = [n for n in raw["nodes"] if not n.get("optional")]
    if hardware is not None:
        hw = raw["hardware"]
        raw["nodes"] = [
            {k: v for k, v in hw.items() if k != "replaces"}
            if n["executable"] == hw["replaces"]
            else n
            for n in raw["nodes"]
        ]
        for box in raw.get("containers") or []:
            box["nodes"] = [hw["executable"] if m == hw["replaces"] else m for m in box["nodes"]]
        overrides = {**(overrides or {}), hw["executable"]: dict(hardware)}
        use_sim_time = False
    if record is not None:
        box = next((b for b in raw.get("containers") or [] if b.get("record")), None)
        if not compose or box is None:
            raise ValueError("record= needs the composed graph (start prr_bag record otherwise)")
        raw["nodes"].append(
            {
                "package": "prr_bag",
                "executable": RECORDER,
                "plugin": "prr_bag.recorder:RecorderNode",
            }
        )
        box["nodes"] = [*box["nodes"], RECORDER]
    overrides = dict(overrides or {})
    if record is not None:
        overrides[RECORDER] = {"output": str(record), **overrides.get(RECORDER, {})}
    out = []
    for n in raw["nodes"]:
        pkg, exe = n["package"], n["executable"]
        params_file = share_dir(pkg) / "config" / f"{exe}.yaml"
        params = {}
        if exe not in ("mujoco_plant", "hardware_bridge"):
            params["use_sim_time"] = use_sim_time
        if scenario and n.get("scenario"):
            params.update(node_parameters(scenario, exe))
        params.update(overrides.get(exe, {}))
        file = params_file if params_file.is_file() else None
        out.append(NodeSpec(pkg, exe, file, params, ns))
    _check_overrides(out, overrides, optional, raw.get("hardware"), record is not None)
    boxes = raw.get("containers") or []
    if not compose or not boxes:
        return select(_clock_readers(out, overrides, use_sim_time, optional), only)
    plugins = {n["executable"]: n.get("plugin") for n in raw["nodes"]}
    for box in boxes:
        members = [s for s in out if s.executable in box["nodes"]]
        members.sort(key=lambda s: box["nodes"].index(s.executable))  # the container's order
        missing = sorted(set(box["nodes"]) - {s.executable for s in members})
        if missing or any(not plugins[s.executable] for s in members):
            raise ValueError(
                f"container nodes not in the graph or without a plugin: {box['nodes']}"
            )
        first = out.index(members[0])
        rest = [s for s in out if s not in members]
        spec = ContainerSpec(
            box["name"],
            members,
            [plugins[s.executable] for s in members],
            nice=box.get("nice", 0),
            fifo=box.get("fifo", 0),
            namespace=ns,
        )
        out = rest[:first] + [spec] + rest[first:]
    return select(_clock_readers(out, overrides, use_sim_time, optional), only)


def _check_overrides(
    out: list[NodeSpec], overrides: dict, optional: set[str], hw: dict | None, recording: bool
) -> None:
    """Raise :class:`OverrideError` for an override of a node not in ``out`` (saying how to
    have it when it is the graph's ``optional``, ``hardware`` or recorder node) or of a
    parameter its node does not have (:func:`check_parameter_names`)."""
    nodes = {s.executable: s for s in out}
    hw = hw or {}
    for name, params in overrides.items():
        if name in nodes:
            continue
        if name in optional:
            how = "; it is optional: visualize=True (bringup --visualize)"
        elif name == hw.get("executable"):
            how = "; it runs only on the real robot: hardware= (bringup --hardware)"
        elif name == hw.get("replaces") and hw.get("executable") in nodes:
            how = f"; {hw['executable']} runs in its place"
        elif name == RECORDER and not recording:
            how = "; it records: record= (bringup --record)"
        else:
            how = _close(name, nodes)
        raise OverrideError(
            f"node {name} is not in the graph (nodes: {', '.join(nodes)}){how}",
            name,
            next(iter(params), ""),
        )
    for spec in out:
        check_parameter_names(spec, overrides.get(spec.executable, {}))


def _clock_readers(
    out: list[NodeSpec | ContainerSpec], overrides: dict, use_sim_time: bool, optional: set[str]
) -> list[NodeSpec | ContainerSpec]:
    """``out`` with the plant's ``min_clock_subscribers`` set to the number of the other
    sim-time nodes (a container's own time sources are DDS readers of its ``/clock`` too, fed
    through the bus; the ``optional`` nodes are not waited for), unless ``overrides`` set it."""
    if not use_sim_time or "min_clock_subscribers" in overrides.get("mujoco_plant", {}):
        return out
    try:
        plant = process_of(out, "mujoco_plant")
    except KeyError:
        return out
    nodes = [n for s in out for n in s.members]
    readers = sum(1 for n in nodes if n.params.get("use_sim_time") and n.executable not in optional)
    (node,) = [n for n in plant.members if n.executable == "mujoco_plant"]
    node.params["min_clock_subscribers"] = readers
    return out


def select(
    specs: list[NodeSpec | ContainerSpec], only: list[str] | None
) -> list[NodeSpec | ContainerSpec]:
    """The processes of ``specs`` labelled in ``only`` (all for None), in graph order.
    Raises ValueError for a name that is no process (a composed node names its container).
    """
    if only is None:
        return specs
    labels = [s.label for s in specs]
    for name in only:
        if name in labels:
            continue
        box = next((s.label for s in specs if isinstance(s, ContainerSpec) and name in s.names), "")
        where = f"; it runs in container {box}" if box else ""
        raise ValueError(f"no process {name!r} in the graph{where}; processes: {labels}")
    return [s for s in specs if s.label in only]
