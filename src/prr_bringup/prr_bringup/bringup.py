"""``ros2 run prr_bringup bringup``: start the whole graph of config/graph.yaml here.

This machine has no ``ros2 launch``; this starts the same nodes with the same parameter
files as ``launch/prr_graph.launch.py``, waits until the plant has simulated its duration,
then stops the other nodes with SIGINT (``--timeout``: every node after that many wall s,
a normal end too). Every scenario it passes on is loaded and checked
(:func:`prr_sim.scenario.load_scenario`) before any process starts; a refused one ends
bringup with code 2, and so does a ``--set`` value of another kind than the node's
parameter file has (:func:`check_overrides`). Exit code: the plant's, or 1 when another process failed (ended with
a non-zero code or by a signal) before the plant's normal end; bringup then stops the graph
at once and names the process. The nodes listed under
``container`` in graph.yaml (the plant among them) run in one ``prr_container`` process
(``--separate``: one process per node). ``--record BAG`` adds the bag recorder to the
container: it gets every message from the first sample on. ``--namespace NAME`` moves the
whole graph into ``/NAME`` on its own clock ``/NAME/clock``, so two graphs share a ROS domain;
``--only PROCESS`` starts one container (or lone node) of it, for a graph over two machines
(without the plant it runs until Ctrl-C or ``--timeout``, exit 0 unless a process failed).

    ros2 run prr_bringup bringup --scenario platform_collision \\
        --set mujoco_plant.duration=2.0 --set momentum_observer.gain=[30.0,30.0,30.0]

With ``--hardware`` the plant is ``hardware_bridge`` (prr_hardware) talking to the real-time
target over UDP, in the plant's place in ``prr_loop`` beside the controller (``--separate``:
its own process): every node on wall time, the controller in ``sync: latest``; the graph
runs until Ctrl-C (or ``--timeout``). ``--set hardware_bridge.peer_address=...`` and friends go
to the bridge.
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import yaml

from prr_bringup.graph import (
    ContainerSpec,
    NodeSpec,
    executable_path,
    load_graph,
    process_of,
    select,
)
from prr_runtime.parent import child_env


def parse_overrides(items: list[str]) -> dict[str, dict]:
    """``node.param=value`` strings (YAML values) to {node: {param: value}}."""
    out: dict[str, dict] = {}
    for it in items:
        key, _, val = it.partition("=")
        node, _, param = key.partition(".")
        if not node or not param or not _:
            raise SystemExit(f"bad --set {it!r}: expected node.param=value")
        out.setdefault(node, {})[param] = yaml.safe_load(val)
    return out


def _pump(proc: subprocess.Popen, name: str, quiet: bool) -> None:
    from prr_runtime.node_tools import END_LINE, UP_LINE

    for line in proc.stdout:
        if UP_LINE in line:
            proc.up.set()
        if END_LINE in line:
            proc.over.set()
        if not quiet:
            sys.stdout.write(f"[{name}] {line}")
            sys.stdout.flush()
    proc.up.set()  # ended: nobody should wait for it any longer


def start(
    spec: NodeSpec | ContainerSpec, quiet: bool = False, args: list[str] | None = None
) -> subprocess.Popen:
    """Start one node process with its ROS arguments; its output is prefixed with its name.

    ``args`` go before the ROS arguments. ``proc.up`` (threading.Event) is set once the
    process has built its nodes (``node_tools.UP_LINE``) or ended; ``proc.over`` once it
    said that its run is over (``node_tools.END_LINE``, the plant at its duration's end).
    """
    exe = str(executable_path(spec.package, spec.executable))
    cmd = [sys.executable, exe, *(args or []), *spec.ros_args()]
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=child_env(),
    )
    proc.up = threading.Event()  # type: ignore[attr-defined]
    proc.over = threading.Event()  # type: ignore[attr-defined]
    threading.Thread(target=_pump, args=(proc, spec.label, quiet), daemon=True).start()
    return proc


GRACE = 0.2
"""Wall s between the plant's end of run and stopping the other processes: the messages
of its last samples are delivered by then (a node says an input is lost after 0.5 s)."""


def exit_status(code: int) -> int:
    """A process's status as a shell shows it: ``128 + n`` for death by signal n."""
    return 128 - code if code < 0 else code


def describe_exit(code: int) -> str:
    """``code`` of :meth:`subprocess.Popen.poll` in words (negative: killed by a signal)."""
    if code >= 0:
        return f"exited with code {code}"
    try:
        name = signal.Signals(-code).name
    except ValueError:
        name = f"signal {-code}"
    return f"was killed by {name}"


def _stop(procs: list[subprocess.Popen]) -> None:
    """SIGINT each running process."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)


def run_graph(
    specs: list[NodeSpec | ContainerSpec],
    plant: str = "mujoco_plant",
    timeout: float | None = None,
    quiet=False,
) -> int:
    """Start every node, wait for the plant to finish, stop the rest. Returns the plant's
    code (``128 + n`` for its death by signal n), or 1 once another process has failed: it
    ended with a non-zero code or by a signal while the plant still ran. A failure stops
    the graph at once. When the plant says its run is over (``END_LINE``) the others are
    stopped at once; at ``timeout`` every process is stopped, the plant's code is that of
    its stop (0: a normal end)."""
    if not any(s.label == plant or plant in getattr(s, "names", ()) for s in specs):
        return _run_without_plant(specs, timeout, quiet)
    procs = {s.label: start(s, quiet) for s in specs}
    plant = process_of(specs, plant).label
    failed: list[str] = []

    def reap() -> None:
        for n, p in list(procs.items()):
            code = p.poll()
            if n == plant or code is None:
                continue
            print(f"[bringup] {n} {describe_exit(code)}", flush=True)
            if code != 0:
                failed.append(n)
            procs.pop(n)

    code = 1
    try:
        deadline = None if timeout is None else time.monotonic() + timeout
        over = getattr(procs[plant], "over", None)
        stopping = False
        while procs[plant].poll() is None and not failed:
            reap()
            if failed:
                break
            if over is not None and over.is_set():  # the plant's run is over
                time.sleep(GRACE)
                stopping = True
                _stop([p for n, p in procs.items() if n != plant])
                break
            if deadline is not None and time.monotonic() > deadline:
                print("[bringup] timeout: stopping the graph", flush=True)
                stopping = True
                _stop(list(procs.values()))
                break
            time.sleep(0.05)
        if not stopping:
            reap()  # a process that failed as the plant ended failed before the normal end
        if stopping:
            try:
                procs[plant].wait(30)
            except subprocess.TimeoutExpired:
                pass
        plant_code = procs[plant].poll()
        if plant_code is not None and plant_code != 0:
            print(f"[bringup] {plant} {describe_exit(plant_code)}", flush=True)
        if failed:
            print(f"[bringup] failed: {', '.join(failed)}; stopping the graph", flush=True)
            code = exit_status(plant_code) if plant_code else 1
        else:
            code = 1 if plant_code is None else exit_status(plant_code)
    except KeyboardInterrupt:
        pass
    finally:
        _stop(list(procs.values()))
        for p in procs.values():
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
    return code


def _run_without_plant(specs: list[NodeSpec | ContainerSpec], timeout: float | None, quiet) -> int:
    """Part of a graph whose plant runs elsewhere (``--only``): until Ctrl-C, ``timeout``
    or the end of every process. 0, or 1 when a process failed (a non-zero code or a
    signal) before it was stopped."""
    procs = {s.label: start(s, quiet) for s in specs}
    failed: list[str] = []
    deadline = None if timeout is None else time.monotonic() + timeout
    try:
        while procs and not failed:
            for n, p in list(procs.items()):
                code = p.poll()
                if code is None:
                    continue
                print(f"[bringup] {n} {describe_exit(code)}", flush=True)
                if code != 0:
                    failed.append(n)
                procs.pop(n)
            if deadline is not None and time.monotonic() > deadline:
                print("[bringup] timeout: stopping the graph", flush=True)
                break
            time.sleep(0.05)
    except KeyboardInterrupt:
        pass
    finally:
        _stop(list(procs.values()))
        for n, p in procs.items():
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
                failed.append(n)
    if failed:
        print(f"[bringup] failed: {', '.join(failed)}", flush=True)
    return 1 if failed else 0


def check_scenarios(scenario: str | None, overrides: dict[str, dict]) -> str | None:
    """Why a scenario that bringup would pass to a node is refused, or None.

    ``scenario`` is ``--scenario``; ``overrides`` may set a node's ``scenario`` too.
    """
    from prr_sim.scenario import ScenarioError, load_scenario

    names = [scenario] if scenario else []
    names += [str(v["scenario"]) for v in overrides.values() if v.get("scenario")]
    for name in dict.fromkeys(names):
        try:
            load_scenario(name)
        except ScenarioError as exc:
            return str(exc)
    return None


def _kind(value) -> str:
    """A YAML value's ROS parameter kind, as rcl parses it."""
    if isinstance(value, bool):
        return "a bool"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    return type(value).__name__


def check_overrides(specs: list[NodeSpec | ContainerSpec]) -> str | None:
    """Why an override cannot reach its node, or None.

    A ``--set`` value of another kind than the node's parameter file gives (a string for a
    double, an array for a scalar) is dropped by rcl without a word, so the node would run
    with the file's value; an integer for a double is fine (the node takes it as a float).
    """
    nodes = [m for s in specs for m in s.members]
    for n in nodes:
        if n.params_file is None:
            continue
        data = yaml.safe_load(n.params_file.read_text(encoding="utf-8")) or {}
        known = (data.get(n.executable) or data.get("/**") or {}).get("ros__parameters", {})
        for key, value in n.params.items():
            if key not in known:
                continue
            want, got = _kind(known[key]), _kind(value)
            if want != got:
                return (
                    f"--set {n.executable}.{key}={value!r}: parameter '{key}' is {want} "
                    f"({n.params_file.name}: {known[key]!r}), not {got}"
                )
    return None


def _unknown_process(specs: list[NodeSpec | ContainerSpec], only: list[str] | None) -> str | None:
    """Why ``--only`` names no process of ``specs``, or None."""
    try:
        select(specs, only)
    except ValueError as exc:
        return f"--only: {exc}"
    return None


def dump_params(specs: list[NodeSpec], directory: str | Path) -> list[Path]:
    """Each node's parameters, the ones bring-up gives it on the command line, as a
    ``--params-file`` YAML ``DIR/<node>.yaml`` (its package's file still comes first; in a
    namespace keyed by the node's full name, and the package's file must be too)."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for spec in specs:
        path = out / f"{spec.executable}.yaml"
        key = f"{spec.namespace}/{spec.executable}" if spec.namespace else spec.executable
        doc = {key: {"ros__parameters": dict(spec.params)}}  # as rcl matches it
        path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
        paths.append(path)
    return paths


def main(argv=None) -> int:
    """Entry point of ``ros2 run prr_bringup bringup``."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--scenario", default=None, help="scenario name or YAML path for every node that takes one"
    )
    ap.add_argument(
        "--set", action="append", default=[], metavar="NODE.PARAM=VALUE", help="parameter override"
    )
    ap.add_argument(
        "--graph", default=None, help="graph description (default: prr_bringup's config/graph.yaml)"
    )
    ap.add_argument(
        "--timeout", type=float, default=None, help="wall s before the graph is stopped"
    )
    ap.add_argument("--quiet", action="store_true", help="do not echo node output")
    ap.add_argument(
        "--separate",
        action="store_true",
        help="every node in its own process (default: the graph's container composes some)",
    )
    ap.add_argument("--record", default=None, metavar="BAG", help="record every topic to BAG")
    ap.add_argument(
        "--visualize",
        action="store_true",
        help="also start the visualizer (/prr/visualization for RViz and Foxglove)",
    )
    ap.add_argument(
        "--hardware",
        action="store_true",
        help="hardware_bridge instead of mujoco_plant: wall time, controller sync latest",
    )
    ap.add_argument(
        "--namespace",
        default="",
        metavar="NAME",
        help="run the graph in namespace /NAME (its topics, services and nodes), on its own "
        "clock /NAME/clock: two graphs side by side on one ROS domain",
    )
    ap.add_argument(
        "--only",
        action="append",
        default=None,
        metavar="PROCESS",
        help="start only this container (prr_loop, prr_estimation) or lone node (with "
        "--separate: any node); repeatable. The rest of the graph runs elsewhere on the "
        "same ROS domain, e.g. on another machine (README: a graph over two machines)",
    )
    ap.add_argument(
        "--dump-params",
        default=None,
        metavar="DIR",
        help="write each node's parameters (the scenario's and --set) to DIR/<node>.yaml and "
        "start nothing: for starting the nodes by hand with --params-file (with --only: the "
        "nodes of those processes)",
    )
    a = ap.parse_args(argv)
    overrides = parse_overrides(a.set)
    if a.record and a.separate:
        ap.error("--record records inside the container; with --separate run prr_bag record")
    refused = check_scenarios(a.scenario, overrides)
    if refused is not None:
        print(f"[bringup] refused, nothing started: {refused}", file=sys.stderr, flush=True)
        return 2
    if a.dump_params:
        processes = load_graph(
            a.scenario,
            overrides,
            a.graph,
            compose=not a.separate,
            visualize=True,
            namespace=a.namespace,
        )
        if a.only:
            refused = _unknown_process(processes, a.only)
            if refused is not None:
                print(f"[bringup] refused: {refused}", file=sys.stderr, flush=True)
                return 2
            processes = select(processes, a.only)
        specs = [n for s in processes for n in s.members]
        for path in dump_params(specs, a.dump_params):
            print(path)
        return 0
    if not a.hardware:
        specs = load_graph(
            a.scenario,
            overrides,
            a.graph,
            compose=not a.separate,
            record=a.record,
            visualize=a.visualize,
            namespace=a.namespace,
        )
        refused = check_overrides(specs) or _unknown_process(specs, a.only)
        if refused is not None:
            print(f"[bringup] refused, nothing started: {refused}", file=sys.stderr, flush=True)
            return 2
        return run_graph(select(specs, a.only), timeout=a.timeout, quiet=a.quiet)
    bridge = overrides.pop("hardware_bridge", {})
    overrides.setdefault("impedance_controller", {}).setdefault("sync", "latest")
    overrides.setdefault("reactive_planner", {}).setdefault("sync", "latest")
    specs = load_graph(
        a.scenario,
        overrides,
        a.graph,
        compose=not a.separate,
        record=a.record,
        namespace=a.namespace,
        hardware=bridge,
    )
    refused = check_overrides(specs) or _unknown_process(specs, a.only)
    if refused is not None:
        print(f"[bringup] refused, nothing started: {refused}", file=sys.stderr, flush=True)
        return 2
    specs = select(specs, a.only)
    return run_graph(specs, plant="hardware_bridge", timeout=a.timeout, quiet=a.quiet)


if __name__ == "__main__":
    raise SystemExit(main())
