"""One namespace moves the whole graph; ``--only`` starts one container of it.

Two lockstep graphs (``bringup --namespace a`` and ``--namespace b``, two processes, one ROS
domain) give the same contact metrics and torque commands as one graph alone, with no
cross-talk: no source guard sees a stranger, each plant steps its own samples on its own
clock, and nothing reaches the root topics. On the shared, absolute ``/diagnostics`` each
graph's statuses carry its namespace (name and hardware_id). ``--only`` starts just the
named container,
and the graph split into two ``--only`` processes (as on two machines) is the same graph.
The test process listens from the root namespace, where ``topics.resolve`` names the
graphs' topics.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from helpers import ros
from rclpy.executors import SingleThreadedExecutor

from prr_bringup.graph import executable_path
from prr_msgs_py import convert, topics, wire

SCENARIO = "platform_collision"
DURATION = 1.0
STEPS = round(DURATION * 1000)
# The listener's joint-state reader is one more the plant waits for (observer, controller):
# it is matched before the first sample, so it hears every command.
MIN_SUBSCRIBERS = 3


class Listener:
    """Commands, contact metrics and clock ticks of the graphs in ``namespaces``, heard by
    a node at the root."""

    def __init__(self, namespaces: list[str]):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node("namespace_test", context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.cmds: dict[str, dict[int, tuple]] = {}
        self.metrics: dict[str, list[dict]] = {}
        self.clock: dict[str, int] = {}
        self.diag: dict[str, str] = {}  # status name: hardware_id, as heard on /diagnostics
        self.node.create_subscription(
            DiagnosticArray,
            "/diagnostics",
            lambda m: self.diag.update({s.name: s.hardware_id for s in m.status}),
            50,
        )
        for ns in namespaces:
            self.cmds[ns], self.metrics[ns], self.clock[ns] = {}, [], 0
            self._sub(topics.JOINT_COMMAND, ns, self._on_cmd, raw=True)
            self._sub(topics.CONTACT_METRICS, ns, lambda m, ns=ns: self.metrics[ns].append(m))
            self._sub(topics.JOINT_STATES, ns, lambda m: None)
            self.node.create_subscription(
                topics.TOPIC_TYPES[topics.CLOCK],
                topics.clock_of(ns),
                lambda m, ns=ns: self.clock.__setitem__(ns, self.clock[ns] + 1),
                topics.TOPIC_QOS[topics.CLOCK],
            )

    def _sub(self, topic: str, ns: str, callback, raw: bool = False) -> None:
        def on(msg):
            callback(msg, ns) if topic == topics.JOINT_COMMAND else callback(msg)

        self.node.create_subscription(
            topics.TOPIC_TYPES[topic],
            topics.resolve(topic, ns),
            on,
            topics.TOPIC_QOS[topic],
            raw=raw,
        )

    def _on_cmd(self, data: bytes, ns: str) -> None:
        stamp, tau = convert.torque_command_from_msg(wire.TORQUE_COMMAND.message(data))
        self.cmds[ns][stamp] = tuple(float(t) for t in tau)

    def spin(self) -> None:
        self.ex.spin_once(timeout_sec=0.01)

    def count(self) -> int:
        """Commands, metrics and clock ticks heard so far."""
        return (
            sum(map(len, self.cmds.values()))
            + sum(map(len, self.metrics.values()))
            + sum(self.clock.values())
        )

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def _bringup(log: Path, *args: str) -> subprocess.Popen:
    cmd = [sys.executable, str(executable_path("prr_bringup", "bringup"))]
    over = ["--set", f"mujoco_plant.duration={DURATION}"]
    over += ["--set", f"mujoco_plant.min_subscribers={MIN_SUBSCRIBERS}"]
    proc = subprocess.Popen(
        [*cmd, "--scenario", SCENARIO, *over, *args],
        stdout=open(log, "w"),
        stderr=subprocess.STDOUT,
        env=os.environ.copy(),
    )
    proc.log_path = log  # type: ignore[attr-defined]
    return proc


def _run(tmp_path: Path, runs: dict[str, list[str]], namespaces: list[str]) -> tuple:
    """Start every bringup of ``runs`` ({log name: args}) at once; wait for them all."""
    listen = Listener(namespaces)
    procs = {}
    try:
        procs = {n: _bringup(tmp_path / f"{n}.log", *a) for n, a in runs.items()}
        ros.wait_for(
            lambda: all(p.poll() is not None for p in procs.values()),
            400.0,
            listen.spin,
            "the graphs to finish",
        )
        ros.drain(listen.spin, listen.count)
    finally:
        codes = {n: ros.stop(p) for n, p in procs.items()}
        listen.close()
    logs = {n: ros.output(p) for n, p in procs.items()}
    return listen, codes, logs


def _metrics(msgs: list) -> list[dict]:
    return [convert.metrics_from_msg(m) for m in msgs]


def _steps(log: str) -> tuple[int, int]:
    m = re.findall(r"simulated [\d.]+ s in (\d+) steps, .* lockstep misses (\d+)", log)
    assert m, log[-3000:]
    return int(m[-1][0]), int(m[-1][1])


@pytest.fixture(scope="module")
def alone(tmp_path_factory):
    """The graph alone, at the root: the reference."""
    listen, codes, logs = _run(tmp_path_factory.mktemp("alone"), {"root": []}, ["/"])
    assert codes == {"root": 0}, logs["root"][-3000:]
    return listen.cmds["/"], _metrics(listen.metrics["/"]), logs["root"]


def test_two_graphs_in_two_namespaces_on_one_domain_do_not_talk(alone, tmp_path):
    ref_cmds, ref_metrics, ref_log = alone
    assert len(ref_cmds) == STEPS, len(ref_cmds)
    assert ref_metrics and ref_metrics[0]["detection"] is not None  # a contact, detected
    assert _steps(ref_log) == (STEPS, 0)
    runs = {"a": ["--namespace", "a"], "b": ["--namespace", "/b"]}
    listen, codes, logs = _run(tmp_path, runs, ["/a", "/b", "/"])
    assert codes == {"a": 0, "b": 0}, logs
    for n in ("a", "b"):
        ns = f"/{n}"
        assert "stranger" not in logs[n].lower(), logs[n][-3000:]
        assert _steps(logs[n]) == (STEPS, 0), n  # its own samples, none missed
        assert f"[{n}.mujoco_plant]" in logs[n]  # the nodes are in the namespace
        assert listen.cmds[ns] == ref_cmds, n  # every command, bit for bit
        assert _metrics(listen.metrics[ns]) == ref_metrics, n
        assert listen.clock[ns] > 0
    assert listen.cmds["/"] == {} and listen.metrics["/"] == [] and listen.clock["/"] == 0
    by_ns: dict[str, set[str]] = {"a": set(), "b": set()}
    for name, hw in listen.diag.items():
        node, _, task = name.partition(": ")
        ns, _, local = node.strip("/").partition("/")
        assert ns in by_ns and hw == f"prr/{ns}", (name, hw)
        by_ns[ns].add(f"{local}: {task}")
    for ns in by_ns:  # the plant's status at its last step, and what else came in time
        assert "mujoco_plant: prr_sim/mujoco_plant" in by_ns[ns], sorted(listen.diag)


def test_the_recorder_in_a_namespace_records_the_resolved_names(tmp_path):
    from prr_bag.reader import read_bag

    bag = tmp_path / "bag"
    _, codes, logs = _run(tmp_path, {"rec": ["--namespace", "r", "--record", str(bag)]}, [])
    assert codes == {"rec": 0}, logs["rec"][-3000:]
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        names = {c.topic for c in reader.connections}
    assert names == {topics.clock_of("/r")} | {
        topics.resolve(t, "/r") for t in topics.RECORDED if t != topics.CLOCK
    }
    msgs = read_bag(bag, [topics.JOINT_STATES, topics.CLOCK], namespace="/r")
    # the initial state and every step (a sample the plant sent again is recorded again)
    stamps_ = {
        m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in msgs[topics.JOINT_STATES]
    }
    assert stamps_ == {k * 1_000_000 for k in range(STEPS + 1)}
    assert msgs[topics.CLOCK]


def _node_names(node) -> set[str]:
    return {f"{ns.rstrip('/')}/{n}" for n, ns in node.get_node_names_and_namespaces()}


def test_only_starts_the_named_container(tmp_path):
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("only_test", context=ctx)
    proc = _bringup(tmp_path / "only.log", "--namespace", "m1", "--only", "prr_estimation")
    want = {"/m1/momentum_observer", "/m1/clamping_classifier", "/m1/reactive_planner"}
    try:
        ros.wait_for(lambda: want <= _node_names(node), 120.0, None, "the estimation nodes")
        time.sleep(1.0)  # anything else started with them would be discovered by now
        assert {n for n in _node_names(node) if n.startswith("/m1/")} == want
        assert proc.poll() is None  # no plant here: it runs until stopped
    finally:
        code = ros.stop(proc, 30.0)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    log = ros.output(proc)
    assert code == 0, log[-3000:]
    assert "[prr_estimation]" in log and "[prr_loop]" not in log


def test_the_graph_split_in_two_only_processes_is_the_same_graph(alone, tmp_path):
    # As on two machines: each runs one container, the same namespace and domain.
    ref_cmds, ref_metrics, _ = alone
    est = _bringup(tmp_path / "est.log", "--namespace", "split", "--only", "prr_estimation")
    try:
        runs = {"loop": ["--namespace", "split", "--only", "prr_loop"]}
        listen, codes, logs = _run(tmp_path, runs, ["/split"])
    finally:
        est_code = ros.stop(est, 30.0)
    assert codes == {"loop": 0} and est_code == 0, logs["loop"][-3000:] + ros.output(est)[-3000:]
    assert _steps(logs["loop"]) == (STEPS, 0)
    assert listen.cmds["/split"] == ref_cmds
    assert _metrics(listen.metrics["/split"]) == ref_metrics
