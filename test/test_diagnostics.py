"""Every robot-side node reports its counters and state on /diagnostics (1 Hz), under a
status name and hardware_id that tell graphs in different namespaces apart."""

import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor

from prr_control.controller_node import ControllerNode
from prr_estimation.observer_node import ObserverNode
from prr_fts.fts_node import FtsNode
from prr_reaction.classifier_node import ClassifierNode
from prr_reaction.planner_node import PlannerNode

CLASSES = (ObserverNode, ControllerNode, PlannerNode, ClassifierNode, FtsNode)
EXPECTED = {
    "/momentum_observer: prr_estimation/momentum_observer": "samples",
    "/impedance_controller: prr_control/impedance_controller": "safe_state_commands",
    "/reactive_planner: prr_reaction/reactive_planner": "phase",
    "/clamping_classifier: prr_reaction/clamping_classifier": "last_stamp_ns",
    "/fts_evaluator: prr_fts/fts_evaluator": "contacts",
}


def _listen(namespaces: list[str], want: int) -> dict[str, tuple[str, dict]]:
    """Every node of CLASSES in each of ``namespaces``; ``{status name: (hardware_id,
    values)}`` heard on the absolute /diagnostics once ``want`` names were heard."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        ex = SingleThreadedExecutor(context=ctx)
        nodes = [c(context=ctx, namespace=ns) for ns in namespaces for c in CLASSES]
        listener = rclpy.create_node("diag_listener", context=ctx, namespace="/elsewhere")
        seen: dict[str, tuple[str, dict]] = {}

        def on(msg):
            for st in msg.status:
                seen[st.name] = (st.hardware_id, {kv.key: kv.value for kv in st.values})

        listener.create_subscription(DiagnosticArray, "/diagnostics", on, 50)
        for n in (*nodes, listener):
            ex.add_node(n)
        deadline = time.monotonic() + 15.0
        while len(seen) < want and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        for n in (*nodes, listener):
            n.destroy_node()
        return seen
    finally:
        rclpy.try_shutdown(context=ctx)


def test_every_node_publishes_its_diagnostics():
    seen = _listen(["/"], len(EXPECTED))
    assert set(seen) == set(EXPECTED), sorted(seen)
    for name, key in EXPECTED.items():
        assert seen[name][0] == "prr", name
        assert key in seen[name][1], (name, seen[name])
    assert seen["/reactive_planner: prr_reaction/reactive_planner"][1]["phase"] == "task"


def test_two_namespaces_on_the_shared_topic_have_distinct_statuses():
    seen = _listen(["/left", "right"], 2 * len(EXPECTED))
    want = {f"/{ns}{name}" for ns in ("left", "right") for name in EXPECTED}
    assert set(seen) == want, sorted(seen)
    for name, (hw, _) in seen.items():
        assert hw == ("prr/left" if name.startswith("/left/") else "prr/right"), name
