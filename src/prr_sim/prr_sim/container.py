"""``ros2 run prr_sim prr_container``: several prr nodes in one process, one executor.

The Python counterpart of an rclcpp component container, for a 2-core machine: the nodes keep
their names, parameters, topics and services (``ros2 node list`` shows each), but share one
process and one EventsExecutor, so a message between them costs no process wake-up and no
context switch. Each node is named by its class as ``module:Class``::

    ros2 run prr_sim prr_container prr_estimation.observer_node:ObserverNode \\
        prr_control.controller_node:ControllerNode \\
        --ros-args --params-file momentum_observer.yaml --params-file impedance_controller.yaml \\
        -p momentum_observer:gain:=[30.0,30.0,30.0]

Parameter files are keyed by node name; ``-p node:param:=value`` sets one node's parameter.
Exit code 1 (one line on stderr) if any node refuses its parameters. ``--nice N`` (first)
lowers the process's CPU priority: on two cores the estimation yields to the plant-controller
loop when both want a core.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable

from rclpy.node import Node

from prr_msgs_py.node_tools import run_nodes


def node_class(plugin: str) -> Callable[[], Node]:
    """The node class named ``module:Class``."""
    module, _, name = plugin.partition(":")
    if not module or not name:
        raise SystemExit(f"error: bad node {plugin!r}: expected module:Class")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise SystemExit(f"error: cannot load node {plugin!r}: {exc}") from None


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``[--nice N]``, node classes before ``--ros-args``, ROS arguments after."""
    argv = sys.argv if argv is None else argv
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    plugins = argv[1:cut]
    if plugins[:1] == ["--nice"]:
        try:
            nice = int(plugins[1])
        except (IndexError, ValueError):
            raise SystemExit("error: --nice needs an integer (0-19)") from None
        if not 0 <= nice <= 19:
            raise SystemExit(f"error: --nice {nice} is outside [0, 19]")
        os.nice(nice)
        plugins = plugins[2:]
    if not plugins or any(p in ("-h", "--help") for p in plugins):
        print(__doc__)
        return 0 if plugins else 2
    return run_nodes(
        [node_class(p) for p in plugins], args=[argv[0], *argv[cut:]], intra_process=True
    )


if __name__ == "__main__":
    raise SystemExit(main())
