"""A joint state stamped in the future, published by an outside tool, leaves the loop running.

The graph runs in lockstep on sim time, every node in its own process. This test process
publishes copies of a real joint state stamped (a) with the wall clock, as ``ros2 topic
pub`` with ``stamp: now`` does, and (b) 5 s of sim time ahead. Every node must reject them
before they change any state. While this second publisher exists the controller commands
the safe state (it cannot tell whose samples it gets, see ``prr_runtime.sources``); once
it is gone the loop runs on with real commands, none of them the safe state, and the
controller and the observer say what they ignored. Before the gate, the first message
made every later real sample look stale, and the loop stopped for good.
"""

from __future__ import annotations

import copy
import time

import numpy as np
from helpers import ros
from helpers.graph import SeparateGraph

from prr_model.params import load_params
from prr_msgs_py import qos, stamps, topics

SAMPLE_NS = round(load_params().sample_time * 1e9)


def test_future_stamped_joint_states_do_not_wedge_the_loop(tmp_path):
    with SeparateGraph(tmp_path, "free_motion") as g:
        pub = g.node.create_publisher(
            topics.TOPIC_TYPES[topics.JOINT_STATES],
            topics.JOINT_STATES,
            topics.TOPIC_QOS[topics.JOINT_STATES],
        )
        ros.wait_for(
            lambda: pub.get_subscription_count() >= 2 and g.joint_state is not None,
            60.0,
            g.spin,
            "the controller and the observer to match",
        )
        g.wait_commands(300)
        real = stamps.stamp_to_ns(g.joint_state.header.stamp)
        for ahead in (time.time_ns(), real + 5_000_000_000):
            fake = copy.deepcopy(g.joint_state)
            stamps.ns_to_stamp(ahead, fake.header.stamp)
            pub.publish(fake)
        ros.wait_for(  # both, before the publisher goes: its unread samples go with it
            lambda: all(
                "future joint state ignored" in g.log(n)
                for n in ("impedance_controller", "momentum_observer")
            ),
            30.0,
            g.spin,
            "the controller and the observer to see the future samples",
        )
        g.node.destroy_publisher(pub)
        ros.wait_for(
            lambda: "one publisher again" in g.log("impedance_controller"),
            30.0,
            g.spin,
            "the controller to see the stranger gone",
        )
        assert "a stranger publishes" in g.log("impedance_controller")
        # the safe-state commands still in flight when it left end at the first real one;
        # a reliable reader holds at most the writer's history of them
        gone = len(g.cmds)
        ros.wait_for(
            lambda: g.safe_commands(gone) < len(g.cmds) - gone, 60.0, g.spin, "a real command"
        )
        n0 = gone + next(i for i, (_, _, tau) in enumerate(g.cmds[gone:]) if np.any(tau != 0.0))
        assert n0 - gone <= qos.DEPTH, g.logs()
        g.wait_commands(n0 + 500, timeout=60.0)
        after = g.cmds[n0:]
        steps = np.diff([s for _, s, _ in after])
        assert np.all(steps == SAMPLE_NS), f"the loop skipped or repeated samples\n{g.logs()}"
        assert g.safe_commands(n0) == 0, g.logs()
        for node in ("impedance_controller", "momentum_observer"):
            assert "future joint state ignored" in g.log(node), g.logs()
