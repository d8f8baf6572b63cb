"""Benchmark: the hardware path at 1 kHz, against the lockstep graph, with its targets.

    source install/setup.bash && python bench/bridge_realtime.py [--repeats 3]

Each repeat runs ``prr_experiments.bridge_demo``'s comparison of the demo scenario:
``udp_device`` + ``hardware_bridge`` (composed into ``prr_loop`` beside the controller, as
``bringup --hardware`` runs it) + the graph at time scale 1, against the lockstep graph on
``mujoco_plant`` run just before it. Prints, per run, every contact metric beside the
reference and the target's zero-torque steps; then the targets (every metric within 5 % or
one sample, no zero-torque step) for the median run, with the reading of
``bench/machine.py``; writes ``results/bench_bridge_realtime.json``. ``--separate`` runs the
bridge in its own process (every node its own), ``--time-scale S`` the target S times
slower than real time (the targets are for 1).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import tempfile
from pathlib import Path

from graph_rate import print_targets
from machine import calibrate

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 101)))


def main() -> None:
    from prr_experiments.bridge_demo import compare, run_bridge, run_reference, table

    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scenario", default="platform_collision")
    ap.add_argument("--duration", type=float, default=1.5, help="simulated s")
    ap.add_argument("--time-scale", type=float, default=1.0, help="wall s per simulated s")
    ap.add_argument("--separate", action="store_true", help="every node its own process")
    ap.add_argument("--out", type=Path, default=Path("results/bench_bridge_realtime.json"))
    a = ap.parse_args()
    before = calibrate()
    runs = []
    for _ in range(a.repeats):
        work = Path(tempfile.mkdtemp(prefix="prr_bridge_rt_"))
        ref = run_reference(a.scenario, a.duration, work)
        got = run_bridge(
            a.scenario, a.duration, work, time_scale=a.time_scale, compose=not a.separate
        )
        rows = compare(ref, got, 0.05)
        dev = got.get("device", {})
        print(table(rows))
        print(
            f"device: overruns {dev.get('overruns')}, zero-torque steps "
            f"{dev.get('zero_torque_steps')}, command age p50 {dev.get('command_age_p50')} "
            f"p99 {dev.get('command_age_p99')} samples, round trip at the target p50 "
            f"{dev.get('round_trip_us', {}).get('p50', float('nan')):.0f} us\n{got.get('bridge', '')}",
            flush=True,
        )
        runs.append(
            {
                "within": sum(r["ok"] for r in rows),
                "metrics": len(rows),
                "rows": rows,
                "zero_torque_steps": dev.get("zero_torque_steps"),
                "command_age_p99": dev.get("command_age_p99"),
                "overruns": dev.get("overruns"),
                "round_trip_us": dev.get("round_trip_us"),
            }
        )
    res = {
        "runs": runs,
        "scenario": a.scenario,
        "machine": {"before": before, "after": calibrate()},
    }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(res, indent=2, default=str))
    within = statistics.median(r["within"] for r in runs)
    zero = [r["zero_torque_steps"] for r in runs]
    zero_med = statistics.median(z if z is not None else float("inf") for z in zero)
    print_targets(
        res["machine"],
        [
            (
                f"bridge at time scale {a.time_scale:g}: contact metrics within 5 % of lockstep (of {runs[0]['metrics']}; "
                f"each run: {[r['within'] for r in runs]})",
                within,
                f"= {runs[0]['metrics']}",
                within == runs[0]["metrics"],
            ),
            (
                f"bridge at time scale {a.time_scale:g}: zero-torque steps at the target (each run: {zero})",
                zero_med,
                "= 0",
                zero_med == 0,
            ),
        ],
    )


if __name__ == "__main__":
    main()
