"""How well the retraction follows the contact normal, on platform collisions.

    python bench/line_of_action.py [--seeds 2026,4242,77,9001] [--cases 28]

For the platform hits among ``bench/unseen_contacts.py``'s cases (same seeds, same case
numbers), the angle (deg) between the true contact normal (the force on the robot at its
peak, from the partner's sensor) and the retraction's direction: the target of
``reaction_start`` and, when there is one, of ``line_refined``, both relative to the pose
at detection (eq. 15). Each case runs with ``line_of_action`` residual and estimate.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import multiprocessing as mp
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def angles(args) -> tuple[str, int, float, float, float | None]:
    """(case, seed, speed, angle at detection, angle after refinement or None) in deg."""
    seed, item, source = args
    from prr_experiments.loop import InProcessLoop

    name, sc, speed, _ = item
    sc = dataclasses.replace(sc, reaction={**sc.reaction, "line_of_action": source})
    loop = InProcessLoop(sc)
    fmax, normal, x_det = 0.0, None, None
    for _ in range(round(sc.duration / loop.plant.dt)):
        gt = loop.plant.ground_truth()
        if gt.sensor is not None and gt.sensor.magnitude > fmax:
            fmax = gt.sensor.magnitude
            normal = -gt.sensor.force / np.linalg.norm(gt.sensor.force)
        _, obs, _ = loop.step()
        if x_det is None and loop.planner.events:
            x_det = obs.x[:2].copy()
    ev = {e.kind: e for e in reversed(loop.planner.events)}

    def angle(kind):
        if kind not in ev:
            return None
        d = np.asarray(ev[kind].target[:2]) - x_det
        return math.degrees(math.acos(np.clip(d @ normal / np.linalg.norm(d), -1.0, 1.0)))

    return name, seed, speed, angle("reaction_start"), angle("line_refined")


def main(argv=None) -> int:
    """Command line: one line per case and source, then medians and maxima."""
    import unseen_contacts

    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--seeds", default="2026,4242,77,9001")
    ap.add_argument("--cases", type=int, default=28)
    a = ap.parse_args(argv)
    jobs = []
    for seed in (int(s) for s in a.seeds.split(",")):
        for item in unseen_contacts.cases(a.cases, seed):
            if "platform" in item[0]:
                jobs += [(seed, item, source) for source in ("residual", "estimate")]
    with mp.get_context("spawn").Pool(2) as pool:
        rows = pool.map(angles, jobs)
    for (_, _, source), (name, seed, speed, first, refined) in zip(jobs, rows, strict=True):
        shown = "-" if refined is None else f"{refined:.1f}"
        print(f"{source:8s} seed {seed} {name} {speed} m/s: {first:.1f} deg, refined {shown}")
    for source in ("residual", "estimate"):
        got = [r for (_, _, s), r in zip(jobs, rows, strict=True) if s == source]
        first = np.array([r[3] for r in got])
        ref = np.array([r[4] if r[4] is not None else r[3] for r in got])
        print(
            f"{source}: {len(got)} platform hits, at detection median {np.median(first):.1f} max "
            f"{first.max():.1f} deg; after refinement median {np.median(ref):.1f} max "
            f"{ref.max():.1f} deg"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
