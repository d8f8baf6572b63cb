"""Benchmark: CPU per sample of two builds of the graph, alternating, in lockstep.

    python bench/cpu_ab.py --a OLD_INSTALL --b NEW_INSTALL [--pairs 3] [--seconds 10]

Each pair runs, for build A and then build B (each a colcon install base, e.g. a worktree of
an older commit built with ``--install-base``), ``graph_rate.graph_rate`` (the shipped graph
without recorder) and ``graph_rate.full_graph_rate`` (with the recorder in
``prr_estimation``) on the demo scenario, each in a process with that install sourced, and
prints one JSON line per run: samples per wall s and CPU ms per sample of each container
(``bench/proc_cpu.py``), with ``bench/machine.py``'s reading before the pairs.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
from pathlib import Path

from machine import calibrate

HERE = Path(__file__).resolve().parent
RUN = """
import graph_rate as g, json, sys
s = float(sys.argv[1])
c, c2 = {}, {}
r = g.graph_rate(s, "platform_collision", four=False, cpu=c)
r2 = g.full_graph_rate(s, "platform_collision", cpu=c2)
print(json.dumps({"graph_rate": r, "graph_cpu": c, "full_rate": r2, "full_cpu": c2}))
"""


def run(install: Path, seconds: float) -> dict:
    """One run of both graphs with ``install`` sourced; their rates and CPU."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(random.randint(1, 101)))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    cmd = f'source "{install}/setup.bash" && "{sys.executable}" -c \'{RUN}\' {seconds}'
    out = subprocess.run(
        ["bash", "-c", cmd], cwd=HERE, env=env, capture_output=True, text=True, timeout=900
    )
    lines = out.stdout.strip().splitlines()
    if not lines:
        raise RuntimeError(f"no result from {install}:\n{out.stderr[-2000:]}")
    return json.loads(lines[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--a", type=Path, required=True, help="install base of build A")
    ap.add_argument("--b", type=Path, required=True, help="install base of build B")
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated s per run")
    a = ap.parse_args()
    print(json.dumps({"machine": calibrate()}), flush=True)
    for _ in range(a.pairs):
        for which, install in (("a", a.a.resolve()), ("b", a.b.resolve())):
            print(json.dumps({"which": which, **run(install, a.seconds)}), flush=True)


if __name__ == "__main__":
    main()
