"""A second controller on the domain: the plant takes no command from it.

The graph runs in lockstep, every node its own process, or composed in its containers
(where the plant's command reader is a DDS reader too, as rclcpp's are). This test process becomes a
competing controller: it answers every joint state with 2 N m on every joint, stamped with
the sample, as fast as it can. Before, the plant applied whichever command of its sample
came first. Now it sees two writers on its command topic, says so (log and /diagnostics at
ERROR), and steps with zero torque, a lockstep timeout per sample, for as long as the
stranger is there: the measured
motor torque is never the stranger's. Once it leaves, the graph's own controller
commands again.
"""

from __future__ import annotations

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from helpers import ros
from helpers.graph import SeparateGraph

from prr_msgs_py import convert, stamps, topics

STRANGE = 2.0  # N m


@pytest.mark.parametrize("compose", [False, True], ids=["separate", "composed"])
def test_a_second_controller_never_drives_the_plant(tmp_path, compose):
    over = {"mujoco_plant": {"lockstep_timeout": 0.05}}  # zero-torque steps at 20 per s
    with SeparateGraph(tmp_path, "free_motion", over, compose=compose) as g:
        diag: list[DiagnosticStatus] = []
        g.node.create_subscription(
            DiagnosticArray,
            "/diagnostics",
            lambda m: diag.extend(
                s for s in m.status if s.name == "/mujoco_plant: prr_sim/mujoco_plant"
            ),
            10,
        )
        efforts: list[np.ndarray] = []
        competing = [True]

        def compete(msg):
            stamp, _, _, tau = convert.joint_state_from_msg(msg)
            efforts.append(tau[:3])
            if competing[0]:
                pub.publish(convert.torque_command_to_msg(stamp, np.full(3, STRANGE)))

        g.wait_commands(200)
        pub = g.node.create_publisher(
            topics.TOPIC_TYPES[topics.JOINT_COMMAND],
            topics.JOINT_COMMAND,
            topics.TOPIC_QOS[topics.JOINT_COMMAND],
        )
        g.node.create_subscription(
            topics.TOPIC_TYPES[topics.JOINT_STATES],
            topics.JOINT_STATES,
            compete,
            topics.TOPIC_QOS[topics.JOINT_STATES],
        )
        ros.wait_for(lambda: len(efforts) > 100, 60.0, g.spin, "100 samples with a stranger")
        ros.wait_for(
            lambda: any(s.level == DiagnosticStatus.ERROR for s in diag),
            10.0,
            g.spin,
            "the plant's /diagnostics at ERROR",
        )
        assert "a stranger publishes" in g.log("mujoco_plant"), g.logs()
        strange = [e for e in efforts if np.allclose(e, STRANGE)]
        assert not strange, f"{len(strange)} samples applied the stranger's torque"
        competing[0] = False
        g.node.destroy_publisher(pub)
        ros.wait_for(
            lambda: "one publisher again" in g.log("mujoco_plant"), 30.0, g.spin, "it to leave"
        )
        n0 = len(g.cmds)
        g.wait_commands(n0 + 300)
        last = stamps.stamp_to_ns(g.joint_state.header.stamp)
        assert last > g.cmds[n0][1], "the loop must run on once the stranger left"
