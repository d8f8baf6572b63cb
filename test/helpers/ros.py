"""Test helpers for the ROS graph: executables, processes, waiting for matches."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from prr_runtime.parent import child_env

ROOT = Path(__file__).resolve().parents[2]

MODULES = {("prr_sim", "mujoco_plant"): "prr_sim.plant_node"}


def executable(package: str, name: str) -> list[str]:
    """The command of ``ros2 run package name``: the colcon-installed script if there is one."""
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        exe = Path(prefix) / "lib" / package / name
        if prefix and exe.is_file():
            return [sys.executable, str(exe)]
    return [sys.executable, "-m", MODULES[(package, name)]]


def start(package: str, name: str, params: dict | None = None, log_dir: Path | None = None):
    """Start a node process with ``--ros-args -p k:=v`` parameters; stdout/stderr to a file."""
    cmd = [*executable(package, name), "--ros-args"]
    for k, v in (params or {}).items():
        if isinstance(v, bool):
            v = "true" if v else "false"
        elif v == "":
            v = '""'  # a bare k:= is no value
        cmd += ["-p", f"{k}:={v}"]
    log_dir = Path(log_dir or os.environ.get("ROS_LOG_DIR", "/tmp"))
    out = open(log_dir / f"{name}.out", "w")
    proc = subprocess.Popen(
        cmd,
        stdout=out,
        stderr=subprocess.STDOUT,
        env=child_env(),
    )
    proc.log_path = log_dir / f"{name}.out"
    return proc


def output(proc) -> str:
    """What a started process printed so far."""
    return Path(proc.log_path).read_text()


def wait_for(pred, timeout: float, spin=None, what: str = "condition") -> None:
    """Spin (if given) until ``pred()`` holds; fail after ``timeout`` wall seconds."""
    end = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > end:
            raise TimeoutError(f"timed out after {timeout} s waiting for {what}")
        if spin is not None:
            spin()
        else:
            time.sleep(0.005)


def drain(spin, count, quiet: float = 1.0, timeout: float = 60.0) -> None:
    """Spin until ``count()`` (messages heard so far) has not grown for ``quiet`` wall s:
    what a finished graph still had in flight has arrived, however far behind a loaded host
    left this listener. Fails after ``timeout`` wall s."""
    end = time.monotonic() + timeout
    last, since = count(), time.monotonic()
    while time.monotonic() - since < quiet:
        if time.monotonic() > end:
            raise TimeoutError(f"messages still arriving after {timeout} s")
        spin()
        n = count()
        if n != last:
            last, since = n, time.monotonic()


def stop(proc, timeout: float = 10.0) -> int:
    """SIGINT the process and wait for it; if it hangs, have it print its threads' stacks
    (SIGUSR1, see ``node_tools.take_signals``) into its output, then kill it."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGUSR1)
            time.sleep(1.0)
            proc.kill()
            proc.wait()
    return proc.returncode


class InProcessNode:
    """A node class built in this process with its own context; publishes are captured.

        Use as a context manager: ``with InProcessNode(ObserverNode, gain=[1.0, 1, 1]) as n:``;
        ``n.node`` is the node, ``n.sent[topic]`` the list of messages it published (``topic``: the
    graph's name, ``topics.JOINT_COMMAND``, or the resolved name of another topic); every
    publisher counts one subscriber, the capture.
    """

    def __init__(self, cls, **params):
        self.cls, self.params = cls, params
        self.sent: dict[str, list] = {}

    def __enter__(self):
        import rclpy
        from rclpy.parameter import Parameter

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        overrides = [Parameter(k, value=v) for k, v in self.params.items()]
        try:
            self.node = self.cls(context=self.ctx, parameter_overrides=overrides)
        except Exception:  # the traceback keeps the context: free its participant now
            rclpy.try_shutdown(context=self.ctx)
            self.ctx.destroy()
            raise
        import copy

        from rclpy.serialization import deserialize_message

        def capture(msg, sent, msg_type):
            if isinstance(msg, bytes):  # published serialized (prr_msgs_py.wire)
                sent.append(deserialize_message(msg, msg_type))
            else:  # nodes reuse their messages: keep a copy as DDS would serialise it
                sent.append(copy.deepcopy(msg))

        from prr_msgs_py import topics

        ns = self.node.get_namespace()
        for pub in list(self.node.publishers):  # keyed by graph name (or the resolved one)
            key = topics.graph_name(pub.topic_name, ns) or pub.topic_name
            sent = self.sent.setdefault(key, [])
            pub.publish = lambda msg, sent=sent, t=pub.msg_type: capture(msg, sent, t)
            pub.get_subscription_count = lambda: 1  # the capture listens on every topic
        return self

    def __exit__(self, *exc):
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)
        self.ctx.destroy()
        return False
