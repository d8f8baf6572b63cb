"""``make demo``: the whole graph on the MuJoCo plant, then a summary of what happened.

Starts the graph of config/graph.yaml (plant, observer, planner, controller) on a
scenario in lockstep, listens to the ground-truth contact force and the estimated
external wrench, and prints the contact: start, first sample over eps_r, peak force.

    ros2 run prr_sim demo --scenario platform_collision --duration 2.0
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor

from prr_msgs_py import convert, qos, topics

from .bringup import start
from .graph import load_graph

EPS_R = np.array([10.0, 10.0, 1.0])  # the paper's reaction thresholds (N, N, N m)


def main(argv=None) -> int:
    """Run the demo; exit 0 when the graph ran its duration."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--scenario", default="platform_collision")
    ap.add_argument("--duration", type=float, default=2.0, help="simulated s")
    a = ap.parse_args(argv)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("prr_demo", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    force: dict[int, float] = {}
    est: dict[int, np.ndarray] = {}
    node.create_subscription(
        topics.TOPIC_TYPES[topics.GT_CONTACT_WRENCH],
        topics.GT_CONTACT_WRENCH,
        lambda m: force.__setitem__(*_force(m)),
        qos.STATE_QOS,
    )
    node.create_subscription(
        topics.TOPIC_TYPES[topics.EST_EXTERNAL_WRENCH],
        topics.EST_EXTERNAL_WRENCH,
        lambda m: est.__setitem__(*convert.wrench_from_msg(m)),
        qos.STATE_QOS,
    )
    specs = load_graph(a.scenario, {"mujoco_plant": {"duration": a.duration}})
    print(
        f"starting {', '.join(s.executable for s in specs)} on scenario '{a.scenario}'", flush=True
    )
    t0 = time.monotonic()
    procs = {s.executable: start(s, quiet=True) for s in specs}
    plant = procs["mujoco_plant"]
    try:
        while plant.poll() is None and time.monotonic() - t0 < 600:
            ex.spin_once(timeout_sec=0.05)
        for _ in range(50):
            ex.spin_once(timeout_sec=0.01)
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(2)
        for p in procs.values():
            p.wait(20)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    wall = time.monotonic() - t0
    code = plant.returncode
    print(report(force, est, a.duration, wall))
    return 0 if code == 0 and force else 1


def _force(msg) -> tuple[int, float]:
    stamp, w = convert.wrench6_from_msg(msg)
    return stamp, float(np.hypot(w[0], w[1]))


def report(
    force: dict[int, float], est: dict[int, np.ndarray], duration: float, wall: float
) -> str:
    """A few lines about the run's contact (times in ms of simulated time)."""
    lines = [f"simulated {duration:.3f} s in {wall:.1f} s wall ({len(force)} samples received)"]
    ks = sorted(force)
    f = np.array([force[k] for k in ks])
    if not len(f) or f.max() <= 0:
        lines.append("no contact")
        return "\n".join(lines)
    i0 = int(np.argmax(f > 0))
    t = np.array(ks) * 1e-6
    det = [k for k in sorted(est) if k >= ks[i0] and np.any(np.abs(est[k]) >= EPS_R)]
    lines.append(f"contact start   {t[i0]:8.1f} ms")
    if det:
        lines.append(
            f"detection       {det[0] * 1e-6:8.1f} ms  (|F^_ext| over eps_r = 10 N, 10 N, 1 N m)"
        )
    ip = int(np.argmax(f))
    lines.append(f"peak force      {f[ip]:8.1f} N at {t[ip]:.1f} ms")
    after = np.nonzero(f[i0:] == 0)[0]
    if len(after):
        lines.append(f"contact ended   {t[i0 + after[0]]:8.1f} ms")
    else:
        lines.append("contact did not end (no reaction strategy yet: the platform keeps pushing)")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
