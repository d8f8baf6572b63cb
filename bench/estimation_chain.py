"""Benchmark: CPU per sample of the estimation container's callbacks, without DDS.

    source install/setup.bash && python bench/estimation_chain.py [--samples 4000] [--repeats 3]

Builds the three nodes of ``prr_estimation`` (observer, classifier, planner with the demo
scenario's task and reaction) in one process with its intra-process bus, as
``prr_container`` does, and feeds them the joint states of a closed-loop run of the demo
scenario (``prr_experiments.loop.InProcessLoop``) by direct calls: the observer's callback,
then the bus's drain (the classifier's and the planner's callbacks). No executor, no DDS
peer: this is the Python work per sample of the estimation side, which
``bench/graph_rate.py``'s per-process CPU adds the executor and the DDS hops to. Prints
the thread CPU and wall time per sample of each repeat and ``bench/machine.py``'s
reading.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import time

from machine import calibrate

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 101)))

WARM = 200  # samples before the timing


def joint_states(samples: int, scenario: str) -> list[bytes]:
    """The serialized joint states of ``samples`` samples of the closed loop."""
    from prr_experiments.loop import InProcessLoop
    from prr_msgs_py import wire
    from prr_sim.scenario import load_scenario

    loop = InProcessLoop(load_scenario(scenario))
    out = []
    for k in range(samples):
        m, _, _ = loop.step()
        out.append(wire.joint_state_to_raw(k * 1_000_000, m.q, m.qd, m.tau))
    return out


def run(msgs: list[bytes], scenario: str) -> dict:
    """Feed ``msgs`` to the three nodes once; CPU and wall us per timed sample."""
    import rclpy
    from rclpy.parameter import Parameter

    from prr_estimation.observer_node import ObserverNode
    from prr_reaction.classifier_node import ClassifierNode
    from prr_reaction.planner_node import PlannerNode
    from prr_reaction.task import planner_parameters
    from prr_runtime import intra
    from prr_runtime.node_tools import shut_down
    from prr_sim.scenario import load_scenario

    intra.ignore_local_endpoints()
    rclpy.init(args=["estimation_chain", "--ros-args", "-p", "use_sim_time:=false"])
    bus = intra.enable(rclpy.get_default_context())
    sc = load_scenario(scenario)
    task = planner_parameters(sc.start_pose, sc.task, sc.reaction)
    nodes = [
        ObserverNode(),
        ClassifierNode(),
        PlannerNode(parameter_overrides=[Parameter(k, value=v) for k, v in task.items()]),
    ]
    try:
        bus.link(nodes)
        observe = nodes[0].on_joint_state
        for data in msgs[:WARM]:
            observe(data)
            bus.drain()
        c0, w0 = time.thread_time_ns(), time.perf_counter_ns()
        for data in msgs[WARM:]:
            observe(data)
            bus.drain()
        c1, w1 = time.thread_time_ns(), time.perf_counter_ns()
        n = len(msgs) - WARM
        return {
            "cpu_us_per_sample": round((c1 - c0) / n / 1e3, 1),
            "wall_us_per_sample": round((w1 - w0) / n / 1e3, 1),
            "planner_events": len(nodes[2].planner.events),
        }
    finally:
        shut_down(nodes, rclpy.get_default_context())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=4000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenario", default="platform_collision")
    a = ap.parse_args()
    before = calibrate()
    msgs = joint_states(a.samples, a.scenario)
    runs = [run(msgs, a.scenario) for _ in range(a.repeats)]
    cpu = statistics.median(r["cpu_us_per_sample"] for r in runs)
    print(
        json.dumps(
            {
                "runs": runs,
                "median_cpu_us_per_sample": cpu,
                "samples": a.samples - WARM,
                "scenario": a.scenario,
                "machine": {"before": before, "after": calibrate()},
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
