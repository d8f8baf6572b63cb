"""The graph of config/graph.yaml with every node in its own process (or composed in its
containers), and a listener.

``with SeparateGraph(tmp_path, "free_motion") as g:`` starts the nodes (the plant last,
once the others are up; ``compose=True``: the containers, the plant's last), and ``g.cmds`` collects every torque command heard as
``(monotonic s, stamp ns, tau)``. ``g.spin()`` serves the listener; ``g.logs()`` gives each
node's output. The test process is a second process on the graph's domain, like any tool.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor

from helpers import ros
from prr_bringup.graph import executable_path, load_graph, process_of
from prr_msgs_py import convert, topics, wire
from prr_runtime.node_tools import UP_LINE
from prr_runtime.parent import child_env


class SeparateGraph:
    """Every node of the graph in its own process (``compose``: the graph's containers),
    and a listener node in this one. Processes are named by their label (a node, or a
    container); :meth:`log` takes a node name too."""

    def __init__(
        self,
        log_dir: Path,
        scenario: str,
        overrides: dict | None = None,
        compose: bool = False,
        listen: dict | None = None,
    ):
        """``listen``: ``{topic: callback}`` subscribed (typed, the topic's QoS) before the
        nodes start; topics that nodes other than the plant publish (the plant starts once
        each has matched a publisher)."""
        self.listen = dict(listen or {})
        self.log_dir = Path(log_dir)
        over = {"mujoco_plant": {"duration": 0.0, "min_subscribers": 2}}
        for name, params in (overrides or {}).items():
            over[name] = {**over.get(name, {}), **params}
        self.specs = load_graph(scenario, over, compose=compose)
        self.plant = process_of(self.specs, "mujoco_plant")
        self.procs: dict[str, subprocess.Popen] = {}
        self.cmds: list[tuple[float, int, np.ndarray]] = []
        self.unreadable: list[str] = []  # torque commands heard that do not convert
        self.joint_state = None  # the last joint-state message heard
        self.heard = 0  # messages heard on every topic

    def __enter__(self) -> SeparateGraph:
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node("outside_tool", context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.node.create_subscription(
            topics.TOPIC_TYPES[topics.JOINT_COMMAND],
            topics.JOINT_COMMAND,
            self._on_cmd,
            topics.TOPIC_QOS[topics.JOINT_COMMAND],
            raw=True,
        )
        self.node.create_subscription(
            topics.TOPIC_TYPES[topics.JOINT_STATES],
            topics.JOINT_STATES,
            self._counted(lambda m: setattr(self, "joint_state", m)),
            topics.TOPIC_QOS[topics.JOINT_STATES],
        )
        listened = [
            self.node.create_subscription(
                topics.TOPIC_TYPES[topic], topic, self._counted(callback), topics.TOPIC_QOS[topic]
            )
            for topic, callback in self.listen.items()
        ]
        try:
            for s in self.specs:
                if s is not self.plant:
                    self.procs[s.label] = self._start(s)
            ros.wait_for(
                lambda: all(UP_LINE in self.log(n) for n in self.procs),
                120.0,
                self.spin,
                "the nodes to come up",
            )
            # a listened topic's first samples reach the listener only once it has matched
            # the publisher; the plant, started last, sends sample 0
            ros.wait_for(
                lambda: all(sub.get_publisher_count() > 0 for sub in listened),
                60.0,
                self.spin,
                "the listened topics' publishers",
            )
            self.procs[self.plant.label] = self._start(self.plant)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def __exit__(self, *exc) -> None:
        for p in self.procs.values():
            ros.stop(p)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)

    def _start(self, spec) -> subprocess.Popen:
        cmd = [sys.executable, str(executable_path(spec.package, spec.executable))]
        path = self.log_dir / f"{spec.label}.out"
        return subprocess.Popen(
            [*cmd, *spec.ros_args()],
            stdout=open(path, "w"),
            stderr=subprocess.STDOUT,
            env=child_env(),
        )

    def _counted(self, callback):
        def counted(msg):
            self.heard += 1
            callback(msg)

        return counted

    def _on_cmd(self, data: bytes) -> None:
        try:
            stamp, tau = convert.torque_command_from_msg(wire.TORQUE_COMMAND.message(data))
        except convert.MessageError as exc:  # a malformed command, e.g. a test's own
            self.unreadable.append(str(exc))
            return
        self.cmds.append((time.monotonic(), stamp, tau))
        self.heard += 1

    def spin(self) -> None:
        """Serve the listener once (up to 10 ms)."""
        self.ex.spin_once(timeout_sec=0.01)

    def log(self, name: str) -> str:
        """Everything the process of node (or container) ``name`` wrote so far."""
        return (self.log_dir / f"{process_of(self.specs, name).label}.out").read_text()

    def logs(self) -> str:
        """Every node's output, for a failure message."""
        return "\n".join(f"--- {n}\n{self.log(n)}" for n in self.procs)

    def drain(self) -> None:
        """Serve the listener until what the graph sent has all arrived (:func:`ros.drain`)."""
        ros.drain(self.spin, lambda: self.heard)

    def wait_commands(self, n: int, timeout: float = 120.0) -> None:
        """Until ``n`` commands have been heard in all (a timeout names every node's output)."""
        try:
            ros.wait_for(lambda: len(self.cmds) >= n, timeout, self.spin, f"{n} commands")
        except TimeoutError as exc:
            raise TimeoutError(f"{exc}; {len(self.cmds)} heard\n{self.logs()}") from None

    def safe_commands(self, since: int = 0) -> int:
        """Safe-state (zero-torque) commands heard from index ``since`` on."""
        return sum(bool(np.all(tau == 0.0)) for _, _, tau in self.cmds[since:])
