"""The composed graph's subscriptions are DDS readers, as rclcpp's intra-process ones are.

The graph runs in its two containers. This test process, an outside tool, finds every
composed node and its subscriptions with the rclpy calls ``ros2 node list`` and ``ros2
topic info`` make, and a message it publishes to a topic that a composed node reads reaches
that node: the plant rejects the outsider's malformed torque command (one with positions,
which only the outsider sends), ignores commands while a second publisher is on its
command topic, and says so on /diagnostics at ERROR.
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from helpers import ros
from helpers.graph import SeparateGraph

from prr_msgs_py import convert, topics

IGNORED = "torque command ignored: a stranger publishes commands"
REJECTED = "rejected torque command"


def _subscribers(node, topic: str) -> list[str]:
    return sorted(i.node_name for i in node.get_subscriptions_info_by_topic(topic))


def test_composed_nodes_are_in_dds_and_hear_other_processes(tmp_path):
    with SeparateGraph(tmp_path, "free_motion", compose=True) as g:
        assert sorted(p for p in g.procs) == ["prr_estimation", "prr_loop"]
        g.wait_commands(100)
        composed = {
            "mujoco_plant",
            "impedance_controller",
            "fts_evaluator",
            "momentum_observer",
            "clamping_classifier",
            "reactive_planner",
        }
        ros.wait_for(
            lambda: composed <= {n for n, _ in g.node.get_node_names_and_namespaces()},
            30.0,
            g.spin,
            "the composed nodes in the graph",
        )
        expect = {
            topics.JOINT_COMMAND: ["mujoco_plant"],  # from the controller, in its process
            topics.JOINT_STATES: ["impedance_controller", "momentum_observer", "outside_tool"],
            topics.EST_ESTIMATE: ["clamping_classifier", "reactive_planner"],
            topics.DESIRED_TRAJECTORY: ["impedance_controller"],
            topics.CLASSIFICATION: ["reactive_planner"],
        }
        for topic, names in expect.items():
            ros.wait_for(
                lambda t=topic, n=names: set(n) <= set(_subscribers(g.node, t)),
                30.0,
                g.spin,
                f"the subscribers of {topic}",
            )
            subs = [n for n in _subscribers(g.node, topic) if n != "outside_tool"]
            assert subs == [n for n in names if n != "outside_tool"], topic  # each once
        plant_subs = dict(g.node.get_subscriber_names_and_types_by_node("mujoco_plant", "/"))
        assert topics.resolve(topics.JOINT_COMMAND) in plant_subs

        diag: list[DiagnosticStatus] = []
        g.node.create_subscription(
            DiagnosticArray,
            "/diagnostics",
            lambda m: diag.extend(
                s for s in m.status if s.name == "/mujoco_plant: prr_sim/mujoco_plant"
            ),
            10,
        )
        pub = g.node.create_publisher(
            topics.TOPIC_TYPES[topics.JOINT_COMMAND],
            topics.JOINT_COMMAND,
            topics.TOPIC_QOS[topics.JOINT_COMMAND],
        )
        # matched: the plant's reader, and the listener's of this process
        ros.wait_for(lambda: pub.get_subscription_count() == 2, 30.0, g.spin, "the plant")

        def count(reason: str) -> int:
            vals = [{k.key: k.value for k in s.values} for s in diag]
            return max((int(v.get(reason, 0)) for v in vals), default=0)

        def send_and_spin() -> None:
            stamp = g.cmds[-1][1] + 1_000_000 if g.cmds else 0
            pub.publish(convert.torque_command_to_msg(stamp, np.zeros(3)))
            marked = convert.torque_command_to_msg(stamp, np.zeros(3))
            marked.position = [0.0, 0.0, 0.0]  # only the outsider sends this: rejected
            pub.publish(marked)
            g.spin()

        ros.wait_for(
            lambda: count(IGNORED) > 0 and count(REJECTED) > 0,
            60.0,
            send_and_spin,
            "the plant to hear the outsider",
        )
        errors = [s for s in diag if s.level == DiagnosticStatus.ERROR]
        assert errors and "second publisher" in errors[-1].message
        assert "a stranger publishes" in g.log("mujoco_plant")
        assert REJECTED in g.log("mujoco_plant")
        assert g.unreadable  # this listener heard the marked commands as well
