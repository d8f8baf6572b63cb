"""``ros2 run prr_bringup prr_container``: several prr nodes in one process, one executor.

The Python counterpart of an rclcpp component container, for a 2-core machine: the nodes keep
their names, parameters, topics and services (``ros2 node list`` shows each, ``ros2 node
info`` their subscriptions, which hear other processes as ever), but share one process and
one EventsExecutor, so a message between them costs no process wake-up and no context
switch, and arrives once (:mod:`prr_runtime.intra`). Each node is named by its class as ``module:Class``::

    ros2 run prr_bringup prr_container prr_estimation.observer_node:ObserverNode \\
        prr_control.controller_node:ControllerNode \\
        --ros-args --params-file momentum_observer.yaml --params-file impedance_controller.yaml \\
        -p momentum_observer:gain:=[30.0,30.0,30.0]

Parameter files are keyed by node name; ``-p node:param:=value`` sets one node's parameter.
Exit code 1 (one line on stderr) if any node refuses its parameters. Options before the node
classes set the process's CPU priority, for two cores where both processes want one:

- ``--nice N`` (0-19) lowers it: the estimation yields to the plant-controller loop;
- ``--fifo P`` (1-99) runs the process under SCHED_FIFO at priority P, as a real-time loop on
  a PREEMPT_RT target would: it preempts every ordinary process the moment its sample comes
  in. Every thread started later (the executor's, DDS's) inherits it. Without the privilege
  (CAP_SYS_NICE, or root) it prints one warning and runs at the ordinary priority. The loop
  sleeps between samples (the plant waits in the executor), so it cannot starve the machine,
  and the kernel keeps 5 % of each second for ordinary processes anyway.
"""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable

from rclpy.node import Node

from prr_runtime.node_tools import run_nodes


def node_class(plugin: str) -> Callable[[], Node]:
    """The node class named ``module:Class``."""
    module, _, name = plugin.partition(":")
    if not module or not name:
        raise SystemExit(f"error: bad node {plugin!r}: expected module:Class")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise SystemExit(f"error: cannot load node {plugin!r}: {exc}") from None


PRIORITY_OPTIONS = {"--nice": (0, 19), "--fifo": (1, 99)}


def set_priority(option: str, value: int) -> None:
    """Apply ``--nice N`` or ``--fifo P`` to this process (see the module docstring)."""
    if option == "--nice":
        os.nice(value)
        return
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(value))
    except (PermissionError, AttributeError) as exc:
        print(
            f"prr_container: --fifo {value} not applied ({exc}): ordinary priority", file=sys.stderr
        )


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``[--nice N] [--fifo P]``, node classes, ``--ros-args`` and ROS arguments."""
    argv = sys.argv if argv is None else argv
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    plugins = argv[1:cut]
    while plugins[:1] and plugins[0] in PRIORITY_OPTIONS:
        option, (low, high) = plugins[0], PRIORITY_OPTIONS[plugins[0]]
        try:
            value = int(plugins[1])
        except (IndexError, ValueError):
            raise SystemExit(f"error: {option} needs an integer ({low}-{high})") from None
        if not low <= value <= high:
            raise SystemExit(f"error: {option} {value} is outside [{low}, {high}]")
        set_priority(option, value)
        plugins = plugins[2:]
    if not plugins or any(p in ("-h", "--help") for p in plugins):
        print(__doc__)
        return 0 if plugins else 2
    return run_nodes(
        [node_class(p) for p in plugins], args=[argv[0], *argv[cut:]], intra_process=True
    )


if __name__ == "__main__":
    raise SystemExit(main())
