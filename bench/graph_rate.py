"""Benchmark: wall-clock rate of the 4-node graph in lockstep vs a bare ring, same run.

    source install/setup.bash && python bench/graph_rate.py [--seconds 10] [--repeats 3]

Alternates graph and ring runs so both see the same machine state; reports medians and
the ratio ring / graph.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 101)))
os.environ.setdefault("ROS_LOG_DIR", tempfile.mkdtemp(prefix="prr_bench_"))


FOUR = ("mujoco_plant", "momentum_observer", "reactive_planner", "impedance_controller")


def graph_file(four: bool) -> str:
    """The graph description to run: the shipped one, or its 4 control-loop nodes."""
    import yaml

    from prr_sim.graph import share_dir

    src = share_dir("prr_sim") / "config" / "graph.yaml"
    if not four:
        return str(src)
    g = yaml.safe_load(src.read_text())
    g["nodes"] = [n for n in g["nodes"] if n["executable"] in FOUR]
    path = Path(tempfile.mkdtemp()) / "graph4.yaml"
    path.write_text(yaml.safe_dump(g))
    return str(path)


def graph_rate(seconds: float, scenario: str, four: bool = True) -> float:
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "prr_sim.bringup",
            "--graph",
            graph_file(four),
            "--scenario",
            scenario,
            "--set",
            f"mujoco_plant.duration={seconds}",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    ).stdout
    m = re.search(r"([0-9.]+) steps per wall s", out)
    if not m:
        raise RuntimeError("no rate in the plant's summary:\n" + out[-2000:])
    return float(m.group(1))


def ring_rate(samples: int) -> float:
    roles = ["observer", "planner", "controller"]
    procs = [subprocess.Popen([sys.executable, str(HERE / "ring.py"), "--role", r]) for r in roles]
    try:
        out = subprocess.run(
            [sys.executable, str(HERE / "ring.py"), "--role", "plant", "--samples", str(samples)],
            capture_output=True,
            text=True,
            timeout=600,
        ).stdout
    finally:
        for p in procs:
            p.send_signal(2)
            p.wait(10)
    return float(re.search(r"ring rate ([0-9.]+)", out).group(1))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per graph run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenario", default="free_motion")
    a = ap.parse_args()
    g, r, full = [], [], []
    for _ in range(a.repeats):
        g.append(graph_rate(a.seconds, a.scenario))
        r.append(ring_rate(int(a.seconds * 1000)))
        full.append(graph_rate(a.seconds, a.scenario, four=False))
    res = {
        "graph_4_nodes_samples_per_wall_s": {"median": statistics.median(g), "all": g},
        "graph_all_nodes_samples_per_wall_s": {"median": statistics.median(full), "all": full},
        "ring_samples_per_wall_s": {"median": statistics.median(r), "all": r},
        "ratio_ring_over_graph": statistics.median(r) / statistics.median(g),
    }
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
