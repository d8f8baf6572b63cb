"""Benchmark: the mujoco_plant node in lockstep with an echoing command node.

Reports steps per wall second (median over repeats) and the in-process cost of one
plant sample (step + measure + ground truth), median and p99 in microseconds.

    source install/setup.bash && python bench/plant_lockstep.py [--seconds 5] [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 101)))
os.environ.setdefault("ROS_LOG_DIR", tempfile.mkdtemp(prefix="prr_bench_"))


def plant_core(samples: int, scenario: str | None = None) -> dict:
    """One plant sample in process; ``scenario``: with its contact partner (the contact test
    runs every step) and realism."""
    from prr_model.params import load_params
    from prr_sim.plant import Plant
    from prr_sim.scenario import load_scenario

    if scenario is None:
        plant = Plant(load_params())
    else:
        sc = load_scenario(scenario)
        plant = Plant(load_params(), sc.realism, sc.partner)
        plant.reset(sc.start_pose)
    times = []
    for _ in range(samples):
        t0 = time.perf_counter_ns()
        plant.step(np.zeros(3))
        plant.measure()
        plant.ground_truth()
        times.append((time.perf_counter_ns() - t0) / 1e3)
    return {"median_us": statistics.median(times), "p99_us": float(np.percentile(times, 99))}


def lockstep(seconds: float) -> float:
    import rclpy
    from helpers import ros
    from rclpy.executors import SingleThreadedExecutor

    from prr_msgs_py import convert, qos, topics

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bench_echo", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    pub = node.create_publisher(
        topics.TOPIC_TYPES[topics.JOINT_COMMAND], topics.JOINT_COMMAND, qos.COMMAND_QOS
    )
    cmd = topics.TOPIC_TYPES[topics.JOINT_COMMAND]()
    zero = np.zeros(3)
    seen = []

    def on_state(msg):
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        seen.append((stamp, time.perf_counter()))
        pub.publish(convert.torque_command_to_msg(stamp, zero, cmd))

    node.create_subscription(
        topics.TOPIC_TYPES[topics.JOINT_STATES], topics.JOINT_STATES, on_state, qos.STATE_QOS
    )
    proc = ros.start(
        "prr_sim", "mujoco_plant", {"scenario": "free_motion", "duration": seconds + 0.5}
    )
    try:
        while proc.poll() is None:
            ex.spin_once(timeout_sec=0.05)
    finally:
        ros.stop(proc)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    # skip the first 0.5 s of simulated time (start-up, JIT-free warm-up)
    pts = [(s, t) for s, t in seen if s >= 500_000_000]
    (s0, t0), (s1, t1) = pts[0], pts[-1]
    return (s1 - s0) / 1e6 / (t1 - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    core = plant_core(5000)
    with_partner = plant_core(5000, "platform_collision")
    rates = [lockstep(a.seconds) for _ in range(a.repeats)]
    out = {
        "plant_core_us": core,
        "plant_core_with_obstacle_us": with_partner,
        "lockstep_steps_per_wall_s": {"median": statistics.median(rates), "all": rates},
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
