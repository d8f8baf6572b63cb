"""Benchmark: the graph in real time, plant on the wall clock at 1 kHz.

    source install/setup.bash && python bench/realtime_latency.py [--seconds 60] [--repeats 3]

Runs the graph of config/graph.yaml (plant, observer, controller, classifier, planner, FTS
evaluator) with ``mujoco_plant.mode=realtime`` and ``impedance_controller.sync=latest`` on
the demo scenario. The plant measures, per sample, the wall time from publishing the joint
state to receiving the torque command stamped with that sample, and counts a deadline
miss for each step taken without its own sample's command. ``--fifo P`` runs the
``prr_loop`` container under SCHED_FIFO at priority P (graph.yaml ``fifo:``); ``--nice N``
runs ``prr_estimation`` at nice N instead of the shipped value (graph.yaml ``nice:``).
Each repeat runs the whole graph and then, as its reference in the same minutes, the
``prr_loop`` container alone (plant, controller, FTS evaluator): without a planner the
controller answers every sample with the safe state, so this times the plant's in-process
path to the controller and back without the estimation's load on the other core.
``--loop-only`` runs only that. Prints the targets (whole graph: misses at most 1.5 times
the loop alone's, p99 under 1 ms) beside the medians, and writes
``results/bench_realtime.json`` with the machine's state before and after
(``bench/machine.py``).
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

from machine import calibrate

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 101)))

PATTERN = re.compile(
    r"command latency p50 ([0-9.]+) ms p99 ([0-9.]+) ms, deadline misses (\d+) \(([0-9.]+) %\)"
)


def edited_graph(fifo: int, loop_only: bool, nice: int | None = None) -> str:
    """The shipped graph.yaml with ``prr_loop`` under SCHED_FIFO at ``fifo`` (if not 0),
    ``prr_estimation`` at ``nice`` (if given), and (``loop_only``) without the other
    containers and their nodes."""
    import yaml

    from prr_bringup.graph import share_dir

    g = yaml.safe_load((share_dir("prr_bringup") / "config" / "graph.yaml").read_text())
    loop = next(c for c in g["containers"] if c["name"] == "prr_loop")
    if fifo:
        loop["fifo"] = fifo
    if nice is not None:
        next(c for c in g["containers"] if c["name"] == "prr_estimation")["nice"] = nice
    if loop_only:
        g["containers"] = [loop]
        g["nodes"] = [n for n in g["nodes"] if n["executable"] in loop["nodes"]]
    path = Path(tempfile.mkdtemp(prefix="prr_rt_graph_")) / "graph.yaml"
    path.write_text(yaml.safe_dump(g))
    return str(path)


def run(
    seconds: float, scenario: str, fifo: int = 0, loop_only: bool = False, nice: int | None = None
) -> dict:
    """One real-time run; the plant's latency figures."""
    env = dict(os.environ, ROS_LOG_DIR=tempfile.mkdtemp(prefix="prr_rt_"))
    edited = fifo or loop_only or nice is not None
    graph = ["--graph", edited_graph(fifo, loop_only, nice)] if edited else []
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "prr_bringup.bringup",
            *graph,
            "--scenario",
            scenario,
            "--set",
            f"mujoco_plant.duration={seconds}",
            "--set",
            "mujoco_plant.mode=realtime",
            "--set",
            f"mujoco_plant.min_subscribers={1 if loop_only else 2}",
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
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenario", default="platform_collision")
    ap.add_argument("--fifo", type=int, default=0, help="SCHED_FIFO priority of prr_loop")
    ap.add_argument("--nice", type=int, default=None, help="nice of prr_estimation (0-19)")
    ap.add_argument("--loop-only", action="store_true", help="the prr_loop container alone")
    ap.add_argument("--out", type=Path, default=Path("results/bench_realtime.json"))
    a = ap.parse_args()
    before = calibrate()
    kinds = ["loop_only"] if a.loop_only else ["graph", "loop_only"]
    runs: dict[str, list[dict]] = {k: [] for k in kinds}
    for _ in range(a.repeats):  # alternating: both see the same machine
        for kind in kinds:
            runs[kind].append(run(a.seconds, a.scenario, a.fifo, kind == "loop_only", a.nice))
    keys = ("latency_p50_ms", "latency_p99_ms", "deadline_miss_percent")
    med = {k: {key: statistics.median(r[key] for r in v) for key in keys} for k, v in runs.items()}
    res = {
        "runs": runs,
        "median": med,
        "scenario": a.scenario,
        "seconds": a.seconds,
        "fifo": a.fifo,
        "nice": a.nice,
        "machine": {"before": before, "after": calibrate()},
    }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(res, indent=2))
    print(json.dumps(res, indent=2))
    if a.loop_only:
        return
    from graph_rate import print_targets

    g, ref = med["graph"], med["loop_only"]
    ratio = g["deadline_miss_percent"] / max(ref["deadline_miss_percent"], 1e-9)
    print_targets(
        res["machine"],
        [
            (
                f"real time, whole graph: deadline misses / the loop alone's ({g['deadline_miss_percent']:.2f}"
                f" / {ref['deadline_miss_percent']:.2f} %)",
                ratio,
                "<= 1.5",
                g["deadline_miss_percent"] <= 1.5 * ref["deadline_miss_percent"],
            ),
            (
                f"real time, whole graph: p99 joint state to command, ms (the loop alone: {ref['latency_p99_ms']:.3f})",
                g["latency_p99_ms"],
                "< 1",
                g["latency_p99_ms"] < 1.0,
            ),
        ],
    )


if __name__ == "__main__":
    main()
