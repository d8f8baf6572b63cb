"""``ros2 run prr_experiments bridge_demo``: the demo scenario through the hardware bridge.

Runs the demo scenario twice and compares the contact metrics of the FTS evaluator:

1. reference: the simulated plant, the lockstep graph of ``config/graph.yaml``
   (``mujoco_plant`` on sim time);
2. bridge: ``udp_device`` (the same plant behind the UDP protocol, stepping on the wall
   clock, ``--start-on-command``) + ``hardware_bridge`` in the plant's place, with the
   observer, the controller (``sync: latest``), the classifier, the planner and the FTS
   evaluator on wall time (``use_sim_time: false``).

Metrics compared: contact start (from sample 0), detection, reaction start and end (each
after contact start), end after detection and after reaction start, and the peak force.
A metric passes within ``--tolerance`` (relative) of the reference or within one sample.
Exit code 0 when every metric passes.

``--time-scale S`` runs the target S times slower than real time (a sample every S ms of
wall time; the bridge's timeouts scaled alike) for a machine on which the graph cannot
keep 1 kHz; ``--drop`` and ``--jitter`` emulate the network (see ``udp_device``).

    ros2 run prr_experiments bridge_demo [--scenario platform_collision] [--time-scale 1.0] \\
        [--out results/bridge_demo] [--reference results/bridge_demo/reference.json]
"""

from __future__ import annotations

import argparse
import json
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from prr_bringup.graph import (
    NodeSpec,
    executable_path,
    load_graph,
    process_of,
)
from prr_runtime.parent import child_env

METRICS = (
    ("start", "contact start", lambda c: c["start"]),
    ("detection_delay", "detection after start", lambda c: c["detection_delay"]),
    (
        "reaction_delay",
        "reaction start after start",
        lambda c: _sub(c["reaction_start"], c["start"]),
    ),
    ("end_after_detection", "end after detection", lambda c: c["end_after_detection"]),
    ("end_after_reaction", "end after reaction start", lambda c: c["end_after_reaction"]),
    ("duration", "contact duration", lambda c: c["duration"]),
    ("peak_force", "peak force", lambda c: c["peak_force"]),
)
SAMPLE = 1e-3
FIRST_SAMPLE = "stamp epoch"
"""What the bridge logs with the target's first sample (then the epoch in ns)."""


def _sub(a, b):
    return None if a is None or b is None else a - b


def free_ports(n: int) -> list[int]:
    """``n`` UDP ports on loopback that are free right now."""
    socks = []
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        socks.append(s)
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def start_logged(cmd: list[str], log: Path) -> subprocess.Popen:
    """Start a process with stdout and stderr to ``log``."""
    log.parent.mkdir(parents=True, exist_ok=True)
    out = open(log, "w")
    proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=child_env())
    proc.log_path = log
    return proc


def node_cmd(spec: NodeSpec) -> list[str]:
    """The command line of a node of the graph."""
    return [sys.executable, str(executable_path(spec.package, spec.executable)), *spec.ros_args()]


def stop_all(procs, timeout: float = 20.0) -> None:
    """SIGINT every process still running, then wait (kill what hangs)."""
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def device_cmd(scenario: str, port: int, peer_port: int, **opts) -> list[str]:
    """The ``udp_device`` command line; ``opts`` are its options (``time_scale=10`` ...)."""
    cmd = [
        sys.executable,
        str(executable_path("prr_sim", "udp_device")),
        "--scenario",
        scenario,
        "--port",
        str(port),
        "--peer-port",
        str(peer_port),
    ]
    for k, v in opts.items():
        flag = "--" + k.replace("_", "-")
        if v is True:
            cmd.append(flag)
        elif v is not False and v is not None:
            cmd += [flag, str(v)]
    return cmd


def _log_tails(procs, lines: int = 8) -> str:
    """The last ``lines`` lines of each started process's log, for an error message."""
    said = []
    for p in procs:
        path = getattr(p, "log_path", None)
        if path is not None and Path(path).exists():
            tail = Path(path).read_text(errors="replace").splitlines()[-lines:]
            said.append(f"\n--- {Path(path).name}:\n" + "\n".join(tail))
    return "".join(said)


def wait_graph_ready(
    timeout: float, needs: dict[str, int], procs=(), publishers: dict[str, int] | None = None
) -> None:
    """Wait until every topic in ``needs`` has that many subscribers and every topic in
    ``publishers`` that many publishers (wall s)."""
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bridge_demo_probe", context=ctx)
    try:
        end = time.monotonic() + timeout
        while True:
            missing = {t: n for t, n in needs.items() if node.count_subscribers(t) < n}
            missing.update(
                {
                    f"publishers of {t}": n
                    for t, n in (publishers or {}).items()
                    if node.count_publishers(t) < n
                }
            )
            if not missing:
                return
            dead = [p for p in procs if p.poll() is not None]
            if dead:
                raise RuntimeError(f"a node exited while starting: {[p.args for p in dead]}")
            if time.monotonic() > end:
                raise TimeoutError(
                    f"graph not ready after {timeout} s: {missing}{_log_tails(procs)}"
                )
            time.sleep(0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _contacts(path: Path) -> list[dict]:
    return json.loads(path.read_text())["contacts"] if path.exists() else []


def run_reference(scenario: str, duration: float, out: Path) -> dict:
    """The lockstep graph on ``mujoco_plant``; the FTS evaluator's contacts."""
    metrics = out / "reference_contacts.json"
    metrics.unlink(missing_ok=True)
    specs = load_graph(
        scenario,
        {
            "mujoco_plant": {"duration": duration, "min_subscribers": 2},
            "fts_evaluator": {"output_json": str(metrics)},
        },
    )
    plant = process_of(specs, "mujoco_plant")
    others = [s for s in specs if s is not plant]
    procs = [start_logged(node_cmd(s), out / "logs" / f"ref_{s.label}.log") for s in others]
    t0 = time.monotonic()
    p_plant = start_logged(node_cmd(plant), out / "logs" / f"ref_{plant.label}.log")
    try:
        p_plant.wait(timeout=600)
    finally:
        stop_all([*procs, p_plant])
    return {
        "wall_s": time.monotonic() - t0,
        "code": p_plant.returncode,
        "contacts": _contacts(metrics),
        "epoch_s": 0.0,
    }


def run_bridge(
    scenario: str,
    duration: float,
    out: Path,
    time_scale: float = 1.0,
    drop: float = 0.0,
    jitter: float = 0.0,
    stamp_origin: str = "wall",
    ready_timeout: float = 120.0,
    timeout: float | None = None,
    compose: bool = True,
    start_timeout: float = 60.0,
) -> dict:
    """The graph with ``hardware_bridge`` + ``udp_device``; contacts, summaries, logs.

    ``timeout`` is the bridge's watchdog and maximum age (wall s; default 20 ms times the
    time scale). ``compose``: the graph's containers, the bridge in the plant's place beside
    the controller (as ``bringup --hardware``); else one process per node.
    ``ready_timeout``: wall s for the graph's readers and writers to match before the device
    starts (a graph not ready by then is stopped, and the error gives its logs).
    ``start_timeout``: wall s for the bridge to take the target's first sample once the
    device runs; past it every process dumps its threads' stacks to its log (SIGUSR1) and
    the run stops with an error that names the logs.
    """
    metrics = out / "bridge_contacts.json"
    metrics.unlink(missing_ok=True)
    dev_port, br_port = free_ports(2)
    s = time_scale
    specs = load_graph(
        scenario,
        {
            "impedance_controller": {"sync": "latest", "setpoint_timeout": 0.5 * s},
            "reactive_planner": {"sync": "latest", "classifier_timeout": 0.2 * s},
            "fts_evaluator": {"output_json": str(metrics)},
        },
        compose=compose,
        hardware={
            "port": br_port,
            "peer_port": dev_port,
            "timeout": 0.02 * s if timeout is None else timeout,
            "max_age": 0.02 * s if timeout is None else timeout,
            "safe_period": min(0.01 * s, 1.0),
            "stamp_origin": stamp_origin,
            "time_scale": float(s),
            "min_subscribers": 2,  # observer, controller
        },
    )
    bridge = process_of(specs, "hardware_bridge").label
    from prr_msgs_py import topics

    summary = out / "device_summary.json"
    procs: dict = {}
    dev = None
    try:  # every process started is stopped, however this ends
        for n in specs:
            procs[n.label] = start_logged(node_cmd(n), out / "logs" / f"{n.label}.log")
        wait_graph_ready(
            ready_timeout,
            {
                topics.JOINT_STATES: 2,  # observer, controller
                topics.JOINT_COMMAND: 1,  # bridge
                topics.DESIRED_TRAJECTORY: 1,  # controller
                topics.GT_CONTACT_WRENCH: 1,  # FTS evaluator
                topics.PLANNER_EVENTS: 1,  # FTS evaluator
            },
            procs.values(),
            # planner and classifier get the estimates inside their container (no DDS
            # readers): the planner's set-point publisher says that container is up
            publishers={topics.DESIRED_TRAJECTORY: 1, topics.CLASSIFICATION: 1},
        )
        dev = start_logged(
            device_cmd(
                scenario,
                dev_port,
                br_port,
                duration=duration,
                start_on_command=True,
                time_scale=s,
                drop=drop,
                jitter=jitter,
                summary=str(summary),
                log=str(out / "device_log.npz"),
            ),
            out / "logs" / "udp_device.log",
        )
        t0 = time.monotonic()
        _wait_first_sample(procs[bridge], dev, [*procs.values()], start_timeout)
        dev.wait(timeout=600 + 10 * duration * s)
        time.sleep(0.2)
    finally:
        stop_all([p for p in (dev, *procs.values()) if p is not None])
    text = Path(procs[bridge].log_path).read_text()
    m = re.search(FIRST_SAMPLE + r" (\d+) ns", text)
    epoch = int(m.group(1)) * 1e-9 if m else 0.0
    line = next((ln for ln in text.splitlines() if "hardware_bridge: " in ln), "")
    return {
        "wall_s": time.monotonic() - t0,
        "code": dev.returncode,
        "contacts": _contacts(metrics),
        "epoch_s": epoch,
        "device": json.loads(summary.read_text()) if summary.exists() else {},
        "bridge": line,
    }


def _wait_first_sample(bridge, dev, procs: list, timeout: float) -> None:
    """Wait (wall s) until the bridge's log says it took the target's first sample, or the
    device has ended; else dump every process's stacks and raise."""
    end = time.monotonic() + timeout
    log = Path(bridge.log_path)
    while FIRST_SAMPLE not in log.read_text():
        if dev.poll() is not None:
            return  # its exit code and summary say what happened
        if time.monotonic() > end:
            for p in (dev, *procs):
                if p.poll() is None:
                    p.send_signal(signal.SIGUSR1)  # faulthandler: all threads' stacks
            time.sleep(2.0)
            logs = ", ".join(str(p.log_path) for p in (dev, *procs))
            raise RuntimeError(
                f"hardware_bridge took no sample from udp_device within {timeout:.0f} s of "
                f"the device's start; every process's stacks are in its log: {logs}"
            )
        time.sleep(0.1)


def compare(ref: dict, got: dict, tolerance: float) -> list[dict]:
    """One row per metric: reference, bridge, difference, relative difference, pass."""
    rows = []
    rc = ref["contacts"][0] if ref["contacts"] else None
    gc = got["contacts"][0] if got["contacts"] else None
    for key, label, f in METRICS:
        a = None if rc is None else f(rc)
        b = None if gc is None else f(gc)
        if key == "start":
            a = None if a is None else a - ref.get("epoch_s", 0.0)
            b = None if b is None else b - got.get("epoch_s", 0.0)
        row = {"metric": key, "label": label, "reference": a, "bridge": b}
        if a is None or b is None:
            row |= {"diff": None, "rel": None, "ok": a is None and b is None}
        else:
            diff = b - a
            rel = abs(diff) / abs(a) if a else (0.0 if diff == 0 else float("inf"))
            floor = 0.0 if key == "peak_force" else SAMPLE + 1e-9
            row |= {"diff": diff, "rel": rel, "ok": rel <= tolerance or abs(diff) <= floor}
        rows.append(row)
    return rows


def table(rows: list[dict]) -> str:
    """The comparison as text (ms for times, N for the force)."""

    def fmt(v, key):
        if v is None:
            return "      -"
        return f"{v:7.1f}" if key == "peak_force" else f"{v * 1e3:7.1f}"

    out = [f"{'metric':28s} {'lockstep':>9s} {'bridge':>9s} {'diff':>8s} {'rel':>7s}"]
    for r in rows:
        unit = "N " if r["metric"] == "peak_force" else "ms"
        rel = "      -" if r["rel"] is None else f"{r['rel'] * 100:6.1f}%"
        out.append(
            f"{r['label']:28s} {fmt(r['reference'], r['metric'])} {unit}"
            f"{fmt(r['bridge'], r['metric'])} {unit}{fmt(r['diff'], r['metric'])} {rel}"
            f"  {'ok' if r['ok'] else 'OUT'}"
        )
    return "\n".join(out)


def main(argv=None) -> int:
    """Run the comparison and print it."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--scenario", default="platform_collision")
    ap.add_argument("--duration", type=float, default=1.5, help="simulated s")
    ap.add_argument("--time-scale", type=float, default=1.0, help="wall s per simulated s")
    ap.add_argument("--drop", type=float, default=0.0)
    ap.add_argument("--jitter", type=float, default=0.0, help="s")
    ap.add_argument("--tolerance", type=float, default=0.05, help="relative")
    ap.add_argument("--out", type=Path, default=Path("results/bridge_demo"))
    ap.add_argument(
        "--reference", type=Path, default=None, help="reuse a reference.json of an earlier run"
    )
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    if a.reference is not None and a.reference.exists():
        ref = json.loads(a.reference.read_text())
        print(f"bridge_demo: reference from {a.reference}", flush=True)
    else:
        print(f"bridge_demo: reference, lockstep graph on mujoco_plant, {a.duration} s", flush=True)
        ref = run_reference(a.scenario, a.duration, a.out)
        (a.out / "reference.json").write_text(json.dumps(ref, indent=1))
    print(
        f"bridge_demo: udp_device + hardware_bridge, time scale {a.time_scale:g}, drop "
        f"{a.drop:g}, jitter {a.jitter * 1e3:g} ms",
        flush=True,
    )
    got = run_bridge(a.scenario, a.duration, a.out, a.time_scale, a.drop, a.jitter)
    rows = compare(ref, got, a.tolerance)
    result = {"reference": ref, "bridge": got, "rows": rows, "args": {**vars(a), "out": str(a.out)}}
    result["args"]["reference"] = str(a.reference) if a.reference else None
    (a.out / "comparison.json").write_text(json.dumps(result, indent=1, default=str))
    dev = got.get("device", {})
    print(table(rows))
    print(
        f"device: {dev.get('steps_per_wall_s', 0):.0f} steps per wall s, overruns "
        f"{dev.get('overruns')}, zero-torque steps {dev.get('zero_torque_steps')}, command age "
        f"p50 {dev.get('command_age_p50')} p99 {dev.get('command_age_p99')} samples"
    )
    print(got.get("bridge", ""))
    ok = bool(rows) and all(r["ok"] for r in rows)
    print(f"bridge_demo: {'within' if ok else 'NOT within'} {a.tolerance * 100:g} % (or 1 sample)")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
