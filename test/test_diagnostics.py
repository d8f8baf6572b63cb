"""Every robot-side node reports its counters and state on /diagnostics (1 Hz)."""

import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor

from prr_control.controller_node import ControllerNode
from prr_estimation.observer_node import ObserverNode
from prr_fts.fts_node import FtsNode
from prr_reaction.classifier_node import ClassifierNode
from prr_reaction.planner_node import PlannerNode

EXPECTED = {
    "prr_estimation/momentum_observer": "samples",
    "prr_control/impedance_controller": "safe_state_commands",
    "prr_reaction/reactive_planner": "phase",
    "prr_reaction/clamping_classifier": "last_stamp_ns",
    "prr_fts/fts_evaluator": "contacts",
}


def test_every_node_publishes_its_diagnostics():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        ex = SingleThreadedExecutor(context=ctx)
        nodes = [
            c(context=ctx)
            for c in (ObserverNode, ControllerNode, PlannerNode, ClassifierNode, FtsNode)
        ]
        listener = rclpy.create_node("diag_listener", context=ctx)
        seen: dict[str, dict] = {}

        def on(msg):
            for st in msg.status:
                seen[st.name] = {kv.key: kv.value for kv in st.values}

        listener.create_subscription(DiagnosticArray, "/diagnostics", on, 50)
        for n in (*nodes, listener):
            ex.add_node(n)
        deadline = time.monotonic() + 15.0
        while set(EXPECTED) - set(seen) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        assert set(EXPECTED) <= set(seen), sorted(seen)
        for name, key in EXPECTED.items():
            assert key in seen[name], (name, seen[name])
        assert seen["prr_reaction/reactive_planner"]["phase"] == "task"
        for n in (*nodes, listener):
            n.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
