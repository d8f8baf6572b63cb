"""Benchmark: wall-clock rate of the graph in lockstep vs a bare ring, in the same run.

    source install/setup.bash && python bench/graph_rate.py [--seconds 20] [--repeats 3]

- whole graph as shipped: its two ``prr_container`` processes (plant, controller, FTS
  evaluator; observer, classifier, planner and the bag recorder; ``prr_experiments.demo.run_demo``) on the demo
  scenario for ``--seconds`` simulated seconds: real-time factor = simulated s per wall s of
  stepping (the plant's own count);
- its floor: ``bench/ring.py --full`` in the same 2 processes (plant, controller and FTS
  evaluator; observer, classifier, planner and recorder) with the same hops, no work, the
  roles of one process talking through DDS as rclpy does (the faster floor: its messages
  are objects, which our intra-process delivery serializes), and with ``--intra``;
- the same whole graph with one process per node (7 processes) and its 7-process ring;
- the 4 control-loop nodes as 4 processes, the 4-process ring, and that ring on rclpy's
  stock executor, for reference.

Alternates the runs so all see the same machine state; reports medians, the ratios, the
machine's state before and after (``bench/machine.py``), and writes
``results/bench_graph.json``.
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
from proc_cpu import CpuWatch

HERE = Path(__file__).resolve().parent
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 101)))
os.environ.setdefault("ROS_LOG_DIR", tempfile.mkdtemp(prefix="prr_bench_"))


FOUR = ("mujoco_plant", "momentum_observer", "reactive_planner", "impedance_controller")


def graph_file(four: bool) -> str:
    """The graph description to run: the shipped one, or its 4 control-loop nodes."""
    import yaml

    from prr_bringup.graph import share_dir

    src = share_dir("prr_bringup") / "config" / "graph.yaml"
    if not four:
        return str(src)
    g = yaml.safe_load(src.read_text())
    g["nodes"] = [n for n in g["nodes"] if n["executable"] in FOUR]
    g.pop("containers", None)  # 4 processes, as before the containers
    path = Path(tempfile.mkdtemp()) / "graph4.yaml"
    path.write_text(yaml.safe_dump(g))
    return str(path)


CONTAINERS = {"prr_loop": "prr_sim.plant_node:PlantNode", "prr_estimation": "ObserverNode"}
"""The shipped graph's two processes, by a text of their command lines."""
NODES = {
    "mujoco_plant": "lib/prr_sim/mujoco_plant",
    "momentum_observer": "lib/prr_estimation/momentum_observer",
    "clamping_classifier": "lib/prr_reaction/clamping_classifier",
    "reactive_planner": "lib/prr_reaction/reactive_planner",
    "impedance_controller": "lib/prr_control/impedance_controller",
    "fts_evaluator": "lib/prr_fts/fts_evaluator",
    "recorder": "lib/prr_bag/prr_bag record",
}
"""The graph's nodes as separate processes, by a text of their command lines."""


def _cpu(watch: CpuWatch, rate: float, samples: int) -> dict[str, float | None]:
    """CPU ms per sample of each watched process, in the same window of the stepping."""
    loop = "prr_loop" if "prr_loop" in watch.series else "mujoco_plant"
    end = watch.busy_until(loop)
    out = {}
    for name in watch.series:
        v = watch.per_sample(name, rate, samples, end)
        out[name] = None if v is None else round(v * 1e3, 4)
    return out


def graph_rate(seconds: float, scenario: str, four: bool = True, cpu: dict | None = None) -> float:
    """Steps per wall s of the graph without a recorder (``four``: its 4 control-loop
    nodes, each its own process; else the shipped graph); ``cpu``, if given, gets the CPU
    ms per sample of each process (the shipped graph's two containers)."""
    with CpuWatch(CONTAINERS if not four else {}) as watch:
        out = _bringup(seconds, scenario, four)
    m = re.search(r"([0-9.]+) steps per wall s", out)
    if not m:
        raise RuntimeError("no rate in the plant's summary:\n" + out[-2000:])
    if cpu is not None:
        cpu.update(_cpu(watch, float(m.group(1)), int(seconds * 1000)))
    return float(m.group(1))


def _bringup(seconds: float, scenario: str, four: bool) -> str:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "prr_bringup.bringup",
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


def full_graph_rate(
    seconds: float, scenario: str, compose: bool = True, cpu: dict | None = None
) -> float:
    """Steps per wall s of the whole graph with recorder (from the plant's log file);
    ``cpu``, if given, gets the CPU ms per sample of each of its processes."""
    from prr_experiments.demo import run_demo

    log_dir = tempfile.mkdtemp(prefix="prr_bench_log_")
    os.environ["ROS_LOG_DIR"] = log_dir
    out = Path(tempfile.mkdtemp(prefix="prr_bench_bag_")) / "bag"
    with CpuWatch(CONTAINERS if compose else NODES) as watch:
        run_demo(scenario, seconds, out, compose=compose)
    for f in Path(log_dir).glob("*.log"):
        m = re.findall(r"([0-9.]+) steps per wall s", f.read_text())
        if m:
            rate = float(m[-1])
            if cpu is not None:
                cpu.update(_cpu(watch, rate, int(seconds * 1000)))
            return rate
    raise RuntimeError(f"no rate in the plant's log under {log_dir}")


COMPOSED = ["observer,classifier,planner,recorder"]
"""The shipped graph's processes besides the plant's (config/graph.yaml ``containers``)."""
COMPOSED_PLANT = "plant,controller,fts"
SEPARATE = ["observer", "planner", "controller", "classifier", "fts", "recorder"]


def ring_rate(
    samples: int,
    full: bool = False,
    executor: str = "events",
    roles: list[str] | None = None,
    plant: str = "plant",
    intra: bool = False,
) -> float:
    """Rate of the bare ring; ``roles``: one entry per process besides the plant's
    (``plant``: the roles of that one); ``intra``: composed roles get the graph's
    intra-process delivery, else rclpy's (DDS inside the process)."""
    roles = roles or ["observer", "planner", "controller"]
    extra = ["--executor", executor] + (["--full"] if full else [])
    if intra:
        extra.append("--intra")
    procs = [
        subprocess.Popen([sys.executable, str(HERE / "ring.py"), "--role", r, *extra])
        for r in roles
    ]
    try:
        out = subprocess.run(
            [
                sys.executable,
                str(HERE / "ring.py"),
                "--role",
                plant,
                "--samples",
                str(samples),
                *extra,
            ],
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
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated s per graph run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenario", default="platform_collision")
    ap.add_argument("--out", type=Path, default=Path("results/bench_graph.json"))
    a = ap.parse_args()
    keys = (
        "full_graph",
        "full_ring",
        "full_ring_intra",
        "graph",
        "separate_graph",
        "separate_ring",
        "graph_4",
        "ring_4",
    )
    runs: dict[str, list[float]] = {k: [] for k in (*keys, "ring_4_stock")}
    cpus: dict[str, list[dict]] = {"full_graph": [], "graph": [], "separate_graph": []}
    n = int(a.seconds * 1000)
    before = calibrate()
    for _ in range(a.repeats):
        for key, run in (
            ("full_graph", lambda c: full_graph_rate(a.seconds, a.scenario, cpu=c)),
            ("graph", lambda c: graph_rate(a.seconds, a.scenario, four=False, cpu=c)),
            (
                "separate_graph",
                lambda c: full_graph_rate(a.seconds, a.scenario, compose=False, cpu=c),
            ),
        ):
            cpus[key].append({})
            runs[key].append(run(cpus[key][-1]))
        runs["full_ring"].append(ring_rate(n, full=True, roles=COMPOSED, plant=COMPOSED_PLANT))
        runs["full_ring_intra"].append(
            ring_rate(n, full=True, roles=COMPOSED, plant=COMPOSED_PLANT, intra=True)
        )
        runs["separate_ring"].append(ring_rate(n, full=True, roles=SEPARATE))
        runs["graph_4"].append(graph_rate(a.seconds, a.scenario))
        runs["ring_4"].append(ring_rate(n))
        runs["ring_4_stock"].append(ring_rate(n, executor="single"))
    med = {k: statistics.median(v) for k, v in runs.items()}
    cpu_med = {
        key: {
            name: statistics.median(v)
            for name in sorted({n for d in dicts for n in d})
            if (v := [d[name] for d in dicts if d.get(name) is not None])
        }
        for key, dicts in cpus.items()
    }
    res = {
        "samples_per_wall_s": {k: {"median": med[k], "all": v} for k, v in runs.items()},
        "cpu_ms_per_sample": {k: {"median": cpu_med[k], "all": v} for k, v in cpus.items()},
        "full_graph_real_time_factor": med["full_graph"] / 1000.0,
        "ratio_full_ring_over_full_graph": med["full_ring"] / med["full_graph"],
        "ratio_full_ring_intra_over_full_graph": med["full_ring_intra"] / med["full_graph"],
        "ratio_separate_ring_over_separate_graph": med["separate_ring"] / med["separate_graph"],
        "ratio_ring_4_over_graph_4": med["ring_4"] / med["graph_4"],
        "simulated_s": a.seconds,
        "scenario": a.scenario,
        "machine": {"before": before, "after": calibrate()},  # bench/machine.py
    }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(res, indent=2))
    print(json.dumps(res, indent=2))
    est = cpu_med["graph"].get("prr_estimation")
    print_targets(
        res["machine"],
        [
            (
                "lockstep real-time factor, whole graph + recorder",
                med["full_graph"] / 1000.0,
                ">= 1.0",
                med["full_graph"] / 1000.0 >= 1.0,
            ),
            (
                "its bare ring (same processes and hops) / the graph",
                res["ratio_full_ring_over_full_graph"],
                "<= 1.3",
                res["ratio_full_ring_over_full_graph"] <= 1.3,
            ),
            (
                "estimation side (prr_estimation, no recorder), CPU ms per sample",
                est,
                "<= 0.4",
                est is not None and est <= 0.4,
            ),
        ],
    )


def print_targets(machine: dict, rows: list[tuple]) -> None:
    """The issue's targets beside this run's figures and the machine's reading."""
    b, e = machine["before"], machine["after"]
    print(
        f"machine (bench/machine.py): one core alone {b['spin_alone_ms']} / {e['spin_alone_ms']} ms, "
        f"second-core slowdown {b['second_core_slowdown']} / {e['second_core_slowdown']} "
        "(before / after)"
    )
    for what, value, target, met in rows:
        shown = "n/a" if value is None else f"{value:.3f}"
        print(f"  {what}: {shown} (target {target}) {'met' if met else 'NOT MET'}")


if __name__ == "__main__":
    main()
