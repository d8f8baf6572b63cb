"""``make example-bag``: ``bags/example`` regenerated from the current code, and its decoded
content, by which a test tells a stale example bag.

The example is the lockstep demo graph (:func:`prr_experiments.demo.run_demo`) on
``SCENARIO`` for ``DURATION`` simulated s, recorded by the composed recorder. Lockstep
makes the messages a function of the code alone; the bytes are not (rclpy leaves
uninitialised CDR padding, and the log times are reception times), so bags are compared
decoded, per topic, one message per header stamp (a node re-sends its last sample at
start-up or when a neighbour reconnects).

    python -m prr_experiments.example_bag [--out bags/example]
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import shutil
import tempfile
from pathlib import Path

import numpy as np

SCENARIO = "platform_collision"
DURATION = 1.2
"""Simulated s of the example run."""
NAME = "demo_bag"
"""Name of the recorded bag (its MCAP file is ``demo_bag.mcap``)."""


def regenerate(out: str | Path) -> dict:
    """Run the example and put its bag (metadata.yaml and the MCAP) into ``out``, replaced
    if it exists; returns :func:`prr_experiments.demo.run_demo`'s result."""
    from prr_experiments.demo import run_demo

    out = Path(out)
    with tempfile.TemporaryDirectory(prefix="example_bag_") as tmp:
        res = run_demo(SCENARIO, DURATION, Path(tmp) / NAME)
        if res["plant_code"] != 0:
            raise RuntimeError(f"the example run failed (plant exit {res['plant_code']})")
        if out.exists():
            shutil.rmtree(out)
        shutil.copytree(Path(tmp) / NAME, out)
    return res


def _canonical(value):
    """A comparable, hashable form of a decoded message (floats by their exact bits)."""
    if dataclasses.is_dataclass(value):
        return tuple(
            (f.name, _canonical(getattr(value, f.name))) for f in dataclasses.fields(value)
        )
    if isinstance(value, np.ndarray):
        return tuple(_canonical(v) for v in value.tolist())
    if isinstance(value, list | tuple):
        return tuple(_canonical(v) for v in value)
    if isinstance(value, float | np.floating):
        return float(value).hex()
    if isinstance(value, np.integer):
        return int(value)
    return value


def _stamp(msg) -> int | None:
    stamp = getattr(getattr(msg, "header", None), "stamp", None) or getattr(msg, "clock", None)
    return None if stamp is None else stamp.sec * 10**9 + stamp.nanosec


def decoded(bag: str | Path) -> dict[str, list]:
    """``{topic: [canonical message, ...]}`` of a bag, in stamp order, one per stamp (the
    last one received); messages without a stamp in the order received."""
    from prr_bag.reader import read_bag

    out = {}
    for topic, msgs in read_bag(bag).items():
        by_stamp, unstamped = {}, []
        for _, msg in msgs:
            stamp = _stamp(msg)
            if stamp is None:
                unstamped.append(_canonical(msg))
            else:
                by_stamp[stamp] = _canonical(msg)
        out[topic] = [by_stamp[s] for s in sorted(by_stamp)] + unstamped
    return out


def digest(bag: str | Path) -> dict[str, str]:
    """``{topic: sha256 of its decoded messages}`` (:func:`decoded`)."""
    return {t: hashlib.sha256(repr(m).encode()).hexdigest() for t, m in decoded(bag).items()}


def main(argv=None) -> int:
    """Regenerate the example bag."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("bags/example"))
    a = ap.parse_args(argv)
    res = regenerate(a.out)
    n = sum(len(m) for m in decoded(a.out).values())
    print(f"example bag {a.out}: {n} messages, graph ran {res['wall_s']:.1f} s wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
