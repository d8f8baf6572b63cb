"""Benchmark: the graph in real time, plant on the wall clock at 1 kHz.

    source install/setup.bash && python bench/realtime_latency.py [--seconds 60] [--repeats 1]

Runs the graph of config/graph.yaml (plant, observer, controller, classifier, planner, FTS
evaluator) with ``mujoco_plant.mode=realtime`` and ``impedance_controller.sync=latest`` on
the demo scenario. The plant measures, per sample, the wall time from publishing the joint
state to receiving the torque command stamped with that sample, and counts a deadline
miss for each step taken without its own sample's command. Writes
``results/bench_realtime.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import subprocess
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 101)))

PATTERN = re.compile(
    r"command latency p50 ([0-9.]+) ms p99 ([0-9.]+) ms, deadline misses (\d+) \(([0-9.]+) %\)"
)


def run(seconds: float, scenario: str) -> dict:
    """One real-time run; the plant's latency figures."""
    env = dict(os.environ, ROS_LOG_DIR=tempfile.mkdtemp(prefix="prr_rt_"))
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "prr_sim.bringup",
            "--scenario",
            scenario,
            "--set",
            f"mujoco_plant.duration={seconds}",
            "--set",
            "mujoco_plant.mode=realtime",
            "--set",
            "mujoco_plant.min_subscribers=2",
            "--set",
            "impedance_controller.sync=latest",
        ],
        capture_output=True,
        text=True,
        timeout=seconds * 3 + 120,
        env=env,
    ).stdout
    m = PATTERN.findall(out)
    if not m:
        raise RuntimeError("no latency in the plant's summary:\n" + out[-3000:])
    p50, p99, misses, share = m[-1]
    return {
        "latency_p50_ms": float(p50),
        "latency_p99_ms": float(p99),
        "deadline_misses": int(misses),
        "deadline_miss_percent": float(share),
        "samples": round(seconds * 1000),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--scenario", default="platform_collision")
    ap.add_argument("--out", type=Path, default=Path("results/bench_realtime.json"))
    a = ap.parse_args()
    res = {"runs": [run(a.seconds, a.scenario) for _ in range(a.repeats)], "scenario": a.scenario}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(res, indent=2))
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
