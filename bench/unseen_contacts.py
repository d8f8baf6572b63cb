"""Contacts that no campaign holds: random bodies, chains, poses, speeds and partners.

    python bench/unseen_contacts.py [--cases 28] [--seed 2026] [--out results/unseen]
        [--reaction '{"detection": {"mode": "per_axis"}}']

Each case takes a random start pose of the experiment workspace (not one of the
classifier's configurations), a random body (the platform, link 1 or link 2 of any chain)
or a clamping of any chain, and a random direction of motion, with the contact geometry of
:mod:`prr_experiments.dataset`. The run then starts 0.2 s before contact at a task speed of
0.05-0.42 m/s (as the campaigns do, :func:`prr_experiments.experiments.derive`), with a
partner of 75 N/mm (every other case) or 10-100 N/mm, and strategy retraction (collisions)
or structure opening (clampings). Each row is checked against the campaign's targets;
``f_detect_N`` is the true contact force (N) at the detection sample.
``--reaction`` merges a mapping of scenario ``reaction:`` keys into every case (a key
replaces the case's value whole, a ``detection`` mapping too). A case whose loop fails
(the plant leaves the working mode, a core refuses its input) is a row with its error.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
from pathlib import Path

import numpy as np

from prr_experiments.dataset import BODIES, clamp_case, collision_case
from prr_experiments.experiments import (
    END_AFTER_DETECTION,
    END_AFTER_START,
    Run,
    derive,
    detection_target,
    execute,
    peak_limit,
)
from prr_model.kinematics import Kinematics, WorkspaceError
from prr_model.params import load_params
from prr_reaction.classifier import ContactClassifier
from prr_sim.contact import ClampObject


def cases(n: int, seed: int) -> list:
    """n (name, base scenario, speed, strategy) with fixed random draws."""
    kin = Kinematics(load_params())
    rng = np.random.default_rng(seed)
    kinds = [*BODIES, "clamp1", "clamp2", "clamp3"]
    out = []
    while len(out) < n:
        x0 = kin.random_poses(1, rng, margin=0.8)[0]
        kind = kinds[len(out) % len(kinds)]
        if kind.startswith("clamp"):
            case = clamp_case(kin, x0, int(kind[-1]) - 1, rng, 99, len(out))
        else:
            case = collision_case(kin, x0, kind, rng, 99, len(out))
        if case is None:
            continue
        sc = case.scenario
        k = 75e3 if len(out) % 2 == 0 else float(rng.uniform(10e3, 100e3))
        sc = dataclasses.replace(sc, partner=dataclasses.replace(sc.partner, stiffness=k))
        speed = float(rng.choice([0.05, 0.1, 0.2, 0.3, 0.42]))
        strategy = "structure_opening" if kind.startswith("clamp") else "retraction"
        name = f"unseen_{len(out)}_{kind}"
        try:  # the run's start lies before the contact: it too must be in the workspace
            run = derive(kin.params, sc, name, speed, strategy, 2.0, 0.2)
        except ValueError:  # the straight task path never touches the partner
            continue
        if kin.in_workspace(run.start_pose) and kin.in_workspace(run.task.waypoints[-1]):
            out.append((name, run, speed, strategy))
    return out


def run_one(item) -> dict:
    """Derive, run and evaluate one case; its row."""
    name, sc, speed, strategy = item
    params = load_params()
    clf = ContactClassifier.load(Kinematics(params))
    clamp = isinstance(sc.partner, ClampObject)
    row = {
        "case": name,
        "speed_m_s": speed,
        "k_N_mm": round(sc.partner.stiffness / 1e3, 1),
        "strategy": strategy,
        "pose": [round(float(v), 3) for v in sc.start_pose],
    }
    try:
        r = execute(Run("unseen", name, f"speed={speed}", sc), params, clf, None)
    except (WorkspaceError, ValueError, np.linalg.LinAlgError) as exc:  # a failed case
        return {**row, "error": f"{type(exc).__name__}: {exc}", "all_ok": False}
    row["bound_N"] = round(r.bound, 1)
    c = r.contact
    if c is None:
        return {**row, "error": "no contact"}
    ok = {
        "detect": c.detection_delay is not None and c.detection_delay <= detection_target(speed),
        "end": c.end_after_detection is not None
        and c.end_after_detection <= END_AFTER_DETECTION
        and c.duration <= END_AFTER_START,
        "peak": c.peak_force <= peak_limit(r.bound, clamp),
        "released": r.released,
        "iso": c.below_iso,
    }
    ms = lambda v: None if v is None else round(v * 1e3)  # noqa: E731
    at_detection = None  # the true contact force of the detection sample (N)
    if c.detection is not None:
        at_detection = round(float(np.interp(c.detection, r.t, r.f)), 1)
    return {
        **row,
        "peak_N": round(c.peak_force, 1),
        "detect_ms": ms(c.detection_delay),
        "f_detect_N": at_detection,
        "end_after_detect_ms": ms(c.end_after_detection),
        "duration_ms": ms(c.duration),
        **{f"{k}_ok": v for k, v in ok.items()},
        "all_ok": all(ok.values()),
    }


def main(argv=None) -> int:
    """Command line: run the cases, print the table, write CSV."""
    from tqdm import tqdm

    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--cases", type=int, default=28)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--out", type=Path, default=Path("results/unseen"))
    ap.add_argument("--reaction", type=json.loads, default={}, help="JSON of reaction: keys")
    a = ap.parse_args(argv)
    if not isinstance(a.reaction, dict):
        ap.error("--reaction must be a JSON mapping of scenario reaction: keys")
    items = [
        (
            name,
            dataclasses.replace(sc, reaction={**sc.reaction, **a.reaction}),
            v,
            a.reaction.get("strategy", strategy),
        )
        for name, sc, v, strategy in cases(a.cases, a.seed)
    ]
    rows = [run_one(i) for i in tqdm(items, desc="unseen contacts")]
    a.out.mkdir(parents=True, exist_ok=True)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(a.out / "unseen.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    cols = ["case", "speed_m_s", "k_N_mm", "strategy", "bound_N", "peak_N", "detect_ms",
            "f_detect_N", "end_after_detect_ms", "duration_ms", "released_ok", "all_ok"]  # fmt: skip
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for r in rows:
        print("| " + " | ".join(str(r.get(c, r.get("error", ""))) for c in cols) + " |")
    good = sum(bool(r.get("all_ok")) for r in rows)
    released = sum(bool(r.get("released_ok")) for r in rows)
    errors = sum("error" in r for r in rows)
    print(f"\n{good} of {len(rows)} cases meet every target; {released} released; {errors} errors")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
