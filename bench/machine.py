"""The machine's state when a benchmark ran: how fast one core is, and whether two are.

    python bench/machine.py

A fixed pure-Python loop (about 0.2 s on a quiet core) timed alone, then twice at once in
two processes. On a quiet 2-core machine both take the time of one; on a shared host (a
VM whose second vCPU is contended) the pair is slower, and every multi-process figure of
the same run is slower with it. The graph and real-time benchmarks store this next to
their results, so figures from two days can be told apart from the machine's.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

LOOP = 2_000_000


def spin(n: int = LOOP) -> float:
    """Wall s of ``n`` integer additions in the interpreter."""
    t = time.perf_counter()
    x = 0
    for i in range(n):
        x += i
    return time.perf_counter() - t


def _spin_in_processes(count: int) -> list[float]:
    code = f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); "
    code += "import machine; print(machine.spin())"
    procs = [
        subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
        for _ in range(count)
    ]
    return [float(p.communicate()[0]) for p in procs]


def calibrate(repeats: int = 5) -> dict:
    """Median of ``repeats``: one process alone, and the slower of two at once (ms)."""
    alone = [_spin_in_processes(1)[0] for _ in range(repeats)]
    pair = [max(_spin_in_processes(2)) for _ in range(repeats)]
    one, two = statistics.median(alone) * 1e3, statistics.median(pair) * 1e3
    return {
        "spin_alone_ms": round(one, 1),
        "spin_two_at_once_ms": round(two, 1),
        "second_core_slowdown": round(two / one, 2),  # 1.0 on two free cores
    }


if __name__ == "__main__":
    print(json.dumps(calibrate(), indent=2))
