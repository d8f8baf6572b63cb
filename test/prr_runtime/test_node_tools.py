"""node_tools.run_nodes: how a node process ends."""

import signal
import subprocess
import sys
import threading
import time

import pytest

BUSY_NODE = """
import time
from rclpy.node import Node
from prr_runtime import node_tools

class Busy(Node):
    def __init__(self):
        super().__init__("busy")
        self.create_timer(0.001, self.work)
        self.turns = 0

    def work(self):  # a callback the main thread is inside of most of the time
        end = time.monotonic() + 0.05
        while time.monotonic() < end:
            pass
        self.turns += 1
        if self.turns == 3:
            print("busy", flush=True)

raise SystemExit(node_tools.run_node(Busy))
"""


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_stop_signal_inside_a_callback_ends_the_process_quietly(sig):
    """Without node_tools.take_signals: a FATAL "Exception in 'timers' callback" at SIGINT
    (KeyboardInterrupt, or a publish on the context rclpy's handler had shut down)."""
    proc = subprocess.Popen(
        [sys.executable, "-c", BUSY_NODE],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    watchdog = threading.Timer(60.0, proc.kill)  # a child that never prints ends the read
    watchdog.start()
    lines = []
    while "busy" not in lines:
        line = proc.stdout.readline()
        assert line, "".join(lines)
        lines.append(line.strip())
    time.sleep(0.02)  # inside a 50 ms callback
    proc.send_signal(sig)
    t = time.monotonic()
    try:
        assert proc.wait(10.0) == 0
    finally:
        watchdog.cancel()
        proc.kill()
    assert time.monotonic() - t < 2.0  # the callback, and a 0.2 s turn at most, then exit
    out = "\n".join(lines) + proc.stdout.read()
    assert "Exception in" not in out and "Traceback" not in out, out


@pytest.fixture
def context():
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _node(context, **overrides):
    import rclpy
    from rclpy.parameter import Parameter

    return rclpy.create_node(
        "declared",
        context=context,
        parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()],
    )


def test_an_integer_for_a_double_parameter_is_taken_as_a_float(context):
    from prr_runtime.node_tools import declare

    node = _node(context, duration=0, gain=[30, 20, 10], samples=3)
    try:
        value = declare(node, "duration", -1.0, "s", -1.0, 3600.0)
        assert value == 0.0 and isinstance(value, float)
        assert node.get_parameter("duration").type_.name == "DOUBLE"
        gain = declare(node, "gain", [1.0, 1.0, 1.0], "1/s", 0.0, 100.0)
        assert gain == [30.0, 20.0, 10.0] and all(isinstance(g, float) for g in gain)
        assert declare(node, "samples", 1, "an integer stays one", 0, 10) == 3
    finally:
        node.destroy_node()


def test_a_wrong_type_names_the_parameter_and_the_cause(context):
    from prr_runtime.node_tools import ParameterError, declare

    node = _node(context, duration="abc", limit=1.5)
    try:
        with pytest.raises(ParameterError, match=r"parameter 'duration'.*STRING.*DOUBLE"):
            declare(node, "duration", -1.0, "s", -1.0, 3600.0)
        with pytest.raises(ParameterError, match=r"parameter 'limit'.*DOUBLE.*INTEGER"):
            declare(node, "limit", 1, "a double for an integer is not rounded", 0, 10)
    finally:
        node.destroy_node()


def test_shut_down_of_the_default_context_lets_rclpy_init_again():
    """The estimation-chain bench builds its nodes on the default context once per repeat."""
    import rclpy
    from rclpy.node import Node

    from prr_runtime.node_tools import shut_down

    for turn in range(2):
        rclpy.init(args=["--ros-args", "-p", "use_sim_time:=false"])
        nodes = [Node(f"turn_{turn}")]
        assert rclpy.ok()
        shut_down(nodes, rclpy.get_default_context())
        assert nodes == []
        assert not rclpy.ok()
