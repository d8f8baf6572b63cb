"""Replaying a bag: into another domain for inspection, never into the live graph.

``prr_bag play`` runs as its own process, as a user would start it. Into the domain of a
running graph it refuses (exit 2) and the graph runs on untouched; into another domain a
listener there hears the recorded joint states with their recorded stamps.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import rclpy
from helpers import ros
from helpers.graph import SeparateGraph
from rclpy.executors import SingleThreadedExecutor

from prr_bag.reader import read_bag
from prr_bringup.graph import executable_path
from prr_msgs_py import stamps, topics

BAG = Path(__file__).resolve().parents[2] / "bags" / "example"


def _play(*args: str, domain: int | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    if domain is not None:
        env["ROS_DOMAIN_ID"] = str(domain)
    cmd = [sys.executable, str(executable_path("prr_bag", "prr_bag")), "play", *args]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)


def test_a_replay_into_the_live_domain_is_refused_and_the_graph_runs_on(tmp_path):
    with SeparateGraph(tmp_path, "free_motion") as g:
        g.wait_commands(100)
        done = _play(str(BAG), "--rate", "10")
        assert done.returncode == 2, done.stderr
        assert "a prr graph runs on ROS domain" in done.stderr
        n0 = len(g.cmds)
        g.wait_commands(n0 + 300)
        steps = np.diff([s for _, s, _ in g.cmds[n0:]])
        assert np.all(steps == steps[0]) and g.safe_commands(n0) == 0, g.logs()
        assert "a stranger publishes" not in g.logs()


def test_a_replay_into_another_domain_carries_the_recorded_stamps():
    domain = int(os.environ["ROS_DOMAIN_ID"]) % 101 + 1
    recorded = [
        stamps.stamp_to_ns(m.header.stamp)
        for _, m in read_bag(BAG, [topics.JOINT_STATES])[topics.JOINT_STATES]
    ]
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    heard: list[int] = []
    try:
        node = rclpy.create_node("replay_listener", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        node.create_subscription(
            topics.TOPIC_TYPES[topics.JOINT_STATES],
            topics.JOINT_STATES,
            lambda m: heard.append(stamps.stamp_to_ns(m.header.stamp)),
            topics.TOPIC_QOS[topics.JOINT_STATES],
        )
        proc = subprocess.Popen(
            [
                sys.executable,
                str(executable_path("prr_bag", "prr_bag")),
                "play",
                str(BAG),
                "--domain",
                str(domain),
                "--rate",
                "5",
                "--topics",
                topics.JOINT_STATES,
                "--wait",
                "30",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        ros.wait_for(lambda: proc.poll() is not None, 120.0, lambda: ex.spin_once(timeout_sec=0.01))
        ros.drain(lambda: ex.spin_once(timeout_sec=0.01), lambda: len(heard))
        out = proc.stdout.read()
    finally:
        rclpy.try_shutdown(context=ctx)
    assert proc.returncode == 0, out
    assert f"played {len(recorded)} messages" in out
    # the player waits for this listener to match before its first message
    assert len(heard) == len(recorded)
    assert set(heard) <= set(recorded) and heard == sorted(heard)
