"""``ros2 run prr_bringup bringup``: start the whole graph of config/graph.yaml here.

This machine has no ``ros2 launch``; this starts the same nodes with the same parameter
files as ``launch/prr_graph.launch.py``, waits until the plant has simulated its duration,
then stops the other nodes with SIGINT (``--timeout``: every node after that many wall s).
Before any process starts, every scenario it passes on is loaded and checked
(:func:`prr_sim.scenario.load_scenario`), and every ``--set`` must name a node of the graph
and a parameter of that node's parameter file (or one the scenario expansion sets, or
rclpy's ``use_sim_time``), with a value of the kind the file has (:func:`check_overrides`).

Exit codes:
  0  the plant simulated its duration, or ``--timeout`` stopped a graph that has no end
     of its own (without the plant, ``--only``; the hardware bridge; a plant with
     ``duration`` 0, forever); every process ended cleanly
  1  a process other than the plant failed (ended with a non-zero code or by a signal)
     before the plant's normal end; bringup then stops the graph at once and names it
  2  refused, nothing started: a scenario, a ``--set`` of an unknown node or parameter
     (the line names it and close matches) or of another kind, an unknown ``--only``
  3  the graph stopped before the plant had simulated its duration: the run is cut short
     by ``--timeout`` ("timeout after T s: the plant had not finished") or by a signal to
     the plant from elsewhere ("stopped before its run was over")
  N  the plant's own non-zero code (``128 + n`` for its death by signal n), before all
  130  Ctrl-C stopped a plant that had a duration still to run (0 for one without an end
     of its own: the hardware bridge, ``duration`` 0)

The nodes listed under ``container`` in graph.yaml (the plant among them) run in one
``prr_container`` process (``--separate``: one process per node). ``--record BAG`` adds the
bag recorder to the container: it gets every message from the first sample on.
``--namespace NAME`` moves the whole graph into ``/NAME`` on its own clock ``/NAME/clock``,
so two graphs share a ROS domain; ``--only PROCESS`` starts one container (or lone node) of
it, for a graph over two machines (without the plant it runs until Ctrl-C or ``--timeout``,
exit 0 unless a process failed).

    ros2 run prr_bringup bringup --scenario platform_collision \\
        --set mujoco_plant.duration=2.0 --set momentum_observer.gain=[30.0,30.0,30.0]

With ``--hardware`` the plant is ``hardware_bridge`` (prr_hardware) talking to the real-time
target over UDP, in the plant's place in ``prr_loop`` beside the controller (``--separate``:
its own process): every node on wall time, the controller in ``sync: latest``; the graph
runs until Ctrl-C (or ``--timeout``, exit 0 unless a process failed).
``--set hardware_bridge.peer_address=...`` and friends go to the bridge.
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
    OverrideError,
    executable_path,
    file_parameters,
    load_graph,
    process_of,
    select,
)
from prr_runtime.parent import child_env


def parse_overrides(items: list[str]) -> dict[str, dict]:
    """``node.param=value`` strings (YAML values) to {node: {param: value}}. Raises
    ValueError for one without a node, a parameter or ``=``."""
    out: dict[str, dict] = {}
    for it in items:
        key, eq, val = it.partition("=")
        node, _, param = key.partition(".")
        if not node or not param or not eq:
            raise ValueError(f"bad --set {it!r}: expected node.param=value")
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
    proc.pump = threading.Thread(  # type: ignore[attr-defined]
        target=_pump, args=(proc, spec.label, quiet), daemon=True
    )
    proc.pump.start()  # type: ignore[attr-defined]
    return proc


GRACE = 0.2
"""Wall s between the plant's end of run and stopping the other processes: the messages
of its last samples are delivered by then (a node says an input is lost after 0.5 s)."""


TIMEOUT_EXIT = 3
"""bringup's exit code when ``--timeout`` stopped the graph before the plant had simulated
its duration (a cut run; every process stopped cleanly)."""


INTERRUPTED_EXIT = 130
"""bringup's exit code when Ctrl-C stopped a graph whose plant had a duration still to run
(128 + SIGINT, as a shell reports an interrupted command)."""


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


def run_exit_code(plant_code: int | None, failed: bool, cut: bool) -> int:
    """bringup's exit code for a run with the plant: the plant's status when it failed
    (``plant_code`` non-zero, ``128 + n`` for its death by signal n); 1 when another
    process ``failed`` or the plant did not stop (``plant_code`` None); else
    :data:`TIMEOUT_EXIT` when the run was ``cut`` (``--timeout`` stopped it before the
    plant had finished); else 0."""
    if plant_code:
        return exit_status(plant_code)
    if failed or plant_code is None:
        return 1
    return TIMEOUT_EXIT if cut else 0


def runs_until_stopped(spec: NodeSpec | ContainerSpec, plant: str) -> bool:
    """True when the ``plant`` node of ``spec`` (it, or the container it runs in) has no
    end of its own: its ``duration`` (simulated s, from its overrides or its parameter
    file) is 0 (forever), or it has none (the hardware bridge). A ``--timeout`` is then
    its normal end."""
    node = next((m for m in spec.members if m.executable == plant), None)
    if node is None:
        return True
    duration = node.params.get("duration", file_parameters(node).get("duration"))
    return duration is None or duration == 0


def _stop(procs: list[subprocess.Popen]) -> None:
    """SIGINT each running process."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)


def run_graph(
    specs: list[NodeSpec | ContainerSpec],
    plant: str = "mujoco_plant",
    timeout: float | None = None,
    quiet: bool = False,
) -> int:
    """Start every node, wait for the plant to finish, stop the rest; the exit code of
    :func:`run_exit_code`. A process other than the plant that ends with a non-zero code or
    by a signal while the plant still runs has failed: that stops the graph at once. When
    the plant says its run is over (``END_LINE``) the others are stopped at once. At
    ``timeout`` (wall s) every process is stopped: a cut run (:data:`TIMEOUT_EXIT`) unless
    the plant runs until stopped (:func:`runs_until_stopped`: the timeout is its normal end,
    0)."""
    if not any(s.label == plant or plant in getattr(s, "names", ()) for s in specs):
        return _run_without_plant(specs, timeout, quiet)
    endless = runs_until_stopped(process_of(specs, plant), plant)
    procs: dict[str, subprocess.Popen] = {}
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
        for s in specs:
            procs[s.label] = start(s, quiet)
        deadline = None if timeout is None else time.monotonic() + timeout
        over = getattr(procs[plant], "over", None)
        stopping = timed_out = False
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
                if endless:
                    print("[bringup] timeout: stopping the graph", flush=True)
                else:
                    print(
                        f"[bringup] timeout after {timeout:g} s: the plant had not finished; "
                        "stopping the graph",
                        flush=True,
                    )
                stopping = timed_out = True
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
        # cut: stopped before the plant said its run is over, by the timeout or by a signal
        # to the plant from elsewhere (a plant stopped so ends with 0 too)
        cut = not endless and not _said_over(procs[plant]) and (timed_out or plant_code == 0)
        if cut and not timed_out:
            print(f"[bringup] {plant} stopped before its run was over", flush=True)
        code = run_exit_code(plant_code, bool(failed), cut)
    except KeyboardInterrupt:  # Ctrl-C: the normal end of a graph without one of its own
        done = plant in procs and _said_over(procs[plant])
        code = 0 if endless or done else INTERRUPTED_EXIT
    finally:
        _stop(list(procs.values()))
        for p in procs.values():
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
    return code


def _said_over(proc: subprocess.Popen) -> bool:
    """True when ``proc`` said its run is over (``END_LINE``), once its output is read to
    the end (at most 1 wall s more): the line may have come just as the timeout did."""
    pump = getattr(proc, "pump", None)
    if pump is not None and proc.poll() is not None:
        pump.join(1.0)
    over = getattr(proc, "over", None)
    return over is not None and over.is_set()


def _run_without_plant(
    specs: list[NodeSpec | ContainerSpec], timeout: float | None, quiet: bool
) -> int:
    """Part of a graph whose plant runs elsewhere (``--only``): until Ctrl-C, ``timeout``
    (wall s: the intended end, not a cut run) or the end of every process. 0, or 1 when a
    process failed (a non-zero code or a signal) before it was stopped."""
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
        known = file_parameters(n)
        for key, value in n.params.items():
            if key not in known:
                continue
            want, got = _kind(known[key]), _kind(value)
            if want != got:
                return (
                    f"--set {n.executable}.{key}={value!r}: parameter '{key}' is {want} "
                    f"({n.params_file.name}: {known[key]!r}), not {got}"
                )
    return _clock_problem(nodes)


def _value(n: NodeSpec, key: str):
    """A node's parameter as it starts: its override, else its parameter file's (or None)."""
    return n.params.get(key, file_parameters(n).get(key) if n.params_file else None)


def _clock_problem(nodes: list[NodeSpec]) -> str | None:
    """Why a node's ``future_tolerance`` would refuse samples between two of the plant's
    ``/clock`` messages (s), or None: it must exceed the clock period."""
    from prr_model.params import load_params

    plant = next((n for n in nodes if n.executable == "mujoco_plant"), None)
    period = None if plant is None else _value(plant, "clock_period")
    if period is None:
        return None
    seconds = period * load_params().sample_time
    for n in nodes:
        tol = _value(n, "future_tolerance")
        if tol is not None and not tol > seconds:
            return (
                f"{n.executable}.future_tolerance {tol} s must exceed the plant's /clock "
                f"period, {seconds:g} s (mujoco_plant.clock_period {period} samples)"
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
        "--timeout",
        type=float,
        default=None,
        help="wall s before the graph is stopped; exit 3 if the plant had not finished yet",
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
    if a.record and a.separate:
        ap.error("--record records inside the container; with --separate run prr_bag record")
    if a.visualize and a.hardware:
        ap.error("--visualize starts the visualizer of the simulated plant, not with --hardware")
    try:
        overrides = parse_overrides(a.set)
    except ValueError as exc:
        return _refuse(str(exc))
    refused = check_scenarios(a.scenario, overrides)
    if refused is not None:
        return _refuse(refused)
    bridge = None
    if a.hardware:
        bridge = overrides.pop("hardware_bridge", {})
        overrides.setdefault("impedance_controller", {}).setdefault("sync", "latest")
        overrides.setdefault("reactive_planner", {}).setdefault("sync", "latest")
    try:
        specs = load_graph(
            a.scenario,
            overrides,
            a.graph,
            compose=not a.separate,
            record=None if a.dump_params else a.record,
            visualize=bool(a.dump_params) or a.visualize,
            namespace=a.namespace,
            hardware=bridge,
        )
    except OverrideError as exc:
        return _refuse(f"--set {exc.node}.{exc.param}: {exc}")
    refused = _unknown_process(specs, a.only)
    if a.dump_params:
        if refused is not None:
            return _refuse(refused)
        nodes = [n for s in select(specs, a.only) for n in s.members]
        for path in dump_params(nodes, a.dump_params):
            print(path)
        return 0
    refused = check_overrides(specs) or refused
    if refused is not None:
        return _refuse(refused)
    plant = "mujoco_plant" if bridge is None else "hardware_bridge"
    return run_graph(select(specs, a.only), plant=plant, timeout=a.timeout, quiet=a.quiet)


def _refuse(why: str) -> int:
    """Say on stderr why bringup starts nothing; its exit code, 2."""
    print(f"[bringup] refused, nothing started: {why}", file=sys.stderr, flush=True)
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
