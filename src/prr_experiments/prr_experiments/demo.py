"""``make demo``: the whole graph on the MuJoCo plant: collide, react, let go.

Starts plant, observer, classifier, planner, controller (config/graph.yaml), the FTS
evaluator and the bag recorder (as shipped: the graph's two container processes, the
recorder composed into one); the platform moves toward a person's lower arm at 0.25 m/s,
collides, retracts along the estimated line of action and holds. Then it prints
the contact metrics beside the paper's, and leaves the bag, a PNG plot and a GIF
animation of it under bags/ (``bags/demo/``, ``bags/demo.png``, ``bags/demo.gif``).
Exit code 0 only if the contact was detected and terminated.

    ros2 run prr_experiments demo [--scenario platform_collision] [--duration 2.0] [--out bags/demo]
"""

from __future__ import annotations

import argparse
import json
import shutil
import signal
import subprocess
import time
from pathlib import Path

from prr_bringup.bringup import start
from prr_bringup.graph import NodeSpec, load_graph, process_of

PAPER = {  # the paper's V-C collision result, 0.25 m/s, K~ = 2 N/mm
    "retraction": {"reaction_to_end_ms": 74.0},
    "zero_g": {"reaction_to_end_ms": 34.0},
}


RECORDER = NodeSpec("prr_bag", "prr_bag", None, {"use_sim_time": True})


def start_recorder(out: Path, timeout: float = 60.0) -> subprocess.Popen:
    """``prr_bag record -o out`` of every graph topic, returned once its readers exist
    (its nodes-up line comes after it subscribed; its output is echoed).

    Start it once the graph's other processes are up and the plant last (it waits for the
    recorder's joint-state reader). Started before the container, the recorder missed the
    first 14-21 samples of every container topic: the container's writers matched it only
    later (Fast DDS announces participants every 3 s).
    """
    proc = start(RECORDER, quiet=False, args=["record", "-o", str(out)])
    if not proc.up.wait(timeout) or proc.poll() is not None:
        proc.kill()
        raise RuntimeError(f"the recorder did not get ready within {timeout} s")
    return proc


def run_demo(
    scenario: str, duration: float, out: Path, quiet: bool = True, compose: bool = True
) -> dict:
    """Run the graph with FTS evaluator and recorder; returns the first contact's metrics.

    ``compose``: the graph's container (as shipped), else one process per node.
    """
    if out.exists():
        shutil.rmtree(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    metrics_json = out.parent / f"{out.name}_contacts.json"
    overrides = {
        "mujoco_plant": {
            "duration": duration,
            "min_subscribers": 3,
        },  # observer, controller, recorder
        "fts_evaluator": {"output_json": str(metrics_json)},
    }
    if compose:  # the containers; the recorder composed in gets every message from the first sample
        specs = load_graph(scenario, overrides, record=out)
        procs = {s.label: start(s, quiet) for s in specs}
        procs["mujoco_plant"] = procs.pop(process_of(specs, "mujoco_plant").label)
        rec = None
    else:
        specs = load_graph(scenario, overrides, compose=False)
        procs = {s.executable: start(s, quiet) for s in specs if s.executable != "mujoco_plant"}
        for p in procs.values():
            p.up.wait(120)
        # the recorder after the graph's participants exist: its start-up announcements
        # reach them at once, so their writers match its readers before the first sample
        rec = start_recorder(out)
        plant: NodeSpec = next(s for s in specs if s.executable == "mujoco_plant")
        procs["mujoco_plant"] = start(plant, quiet)
    t0 = time.monotonic()
    others = [*procs.values(), *([rec] if rec else [])]
    try:
        procs["mujoco_plant"].wait(timeout=300)
    finally:
        for p in others:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in others:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()
    wall = time.monotonic() - t0
    contacts = json.loads(metrics_json.read_text())["contacts"] if metrics_json.exists() else []
    return {
        "wall_s": wall,
        "plant_code": procs["mujoco_plant"].returncode,
        "contacts": contacts,
        "bag": str(out),
    }


def report(res: dict, strategy: str) -> str:
    """The metrics of the first contact beside the paper's."""
    lines = [f"graph ran {res['wall_s']:.1f} s wall; bag {res['bag']}"]
    if not res["contacts"]:
        return "\n".join([*lines, "no contact"])
    c = res["contacts"][0]

    def ms(v):
        return "   -   " if v is None else f"{v * 1e3:7.1f}"

    lines += [
        f"contact start                {c['start'] * 1e3:7.1f} ms",
        f"detection after start        {ms(c['detection_delay'])} ms",
        f"reaction start after start   {ms(None if c['reaction_start'] is None else c['reaction_start'] - c['start'])} ms",
        f"contact end after detection  {ms(c['end_after_detection'])} ms",
        f"contact end after reaction   {ms(c['end_after_reaction'])} ms"
        + (
            f"   (paper: {PAPER[strategy]['reaction_to_end_ms']:.0f} ms)"
            if strategy in PAPER
            else ""
        ),
        f"contact duration             {ms(c['duration'])} ms",
        f"peak force                   {c['peak_force']:7.1f} N   (ISO/TS 15066 {c['body_region']}: "
        f"{c['iso_transient_limit']:.0f} N transient, {'below' if c['below_iso'] else 'ABOVE'})",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    """Run the demo and print the result."""
    from prr_bag.cli import main as bag_main
    from prr_sim.scenario import load_scenario

    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--scenario", default="platform_collision")
    ap.add_argument("--duration", type=float, default=2.0, help="simulated s")
    ap.add_argument("--out", type=Path, default=Path("bags/demo"))
    ap.add_argument("--verbose", action="store_true", help="echo the nodes' output")
    a = ap.parse_args(argv)
    strategy = load_scenario(a.scenario).reaction.get("strategy", "none")
    print(
        f"demo: scenario '{a.scenario}' ({strategy}), {a.duration} s simulated, lockstep",
        flush=True,
    )
    res = run_demo(a.scenario, a.duration, a.out, quiet=not a.verbose)
    print(report(res, strategy))
    if Path(res["bag"]).exists():
        stem = Path(res["bag"]).parent / Path(res["bag"]).name
        bag_main(["plot", res["bag"], "-o", f"{stem}.png"])
        bag_main(["animate", res["bag"], "-o", f"{stem}.gif", "--scenario", a.scenario])
    c = res["contacts"][0] if res["contacts"] else None
    ok = (
        res["plant_code"] == 0
        and c is not None
        and c["detection"] is not None
        and c["end"] is not None
    )
    print(
        "demo: contact detected and terminated"
        if ok
        else "demo: FAILED (no detected and terminated contact)"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
