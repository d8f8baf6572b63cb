"""How well collision and clamping can be told apart at the samples the planner reads.

    python bench/classification_at_detection.py [--out results/classification]

Runs the classifier data set's contact cases (:func:`prr_experiments.dataset.make_cases`,
training configurations 0-8, held-out 12-17) with the planner reacting (retraction), and
keeps the features of the sample before detection (the class the planner uses at
detection) and of the 40 ms after it, once from the 20 1/s estimate F^_ext and once from
the detection residual F^_fast. A tanh network (3 x 30, the train module's training) is
trained per feature set on configurations 0-8 and tested on the held-out ones at
``since`` = -1 (the detection sample), 5, 10 and 20 ms. Prints the collision row and the
clamping row of each.
"""

from __future__ import annotations

import argparse
import dataclasses
import multiprocessing as mp
from pathlib import Path

import numpy as np

from prr_experiments.dataset import make_cases
from prr_experiments.loop import InProcessLoop
from prr_experiments.train import balanced, train_net
from prr_reaction.classifier import inputs_from_matrix
from prr_reaction.features import features

WINDOW = 40  # samples after detection
TRAIN, TEST = range(9), range(12, 18)


def _row(F, cfg) -> np.ndarray:
    f = features(F, cfg)
    return np.concatenate([f.F, f.d, f.d_base, f.d_elbow])


def run_case(case) -> dict | None:
    """Features (slow, fast) from the sample before detection on, or None if undetected."""
    sc = dataclasses.replace(case.scenario, reaction={"strategy": "retraction"})
    loop = InProcessLoop(sc)
    kin = loop.observer.kin
    rows, k_det, prev = [], None, None
    for k in range(round(sc.duration / loop.plant.dt)):
        _, obs, _ = loop.step()
        cfg = kin.inverse(obs.x, check=False)
        cur = (_row(obs.F_ext, cfg), _row(obs.F_fast, cfg))
        if k_det is None and loop.planner.events and loop.planner.events[0].kind == "detection":
            k_det = k
            rows.append((-1, *prev))
        elif k_det is not None:
            if k - k_det > WINDOW:
                break
            rows.append((k - k_det, *cur))
        prev = cur
    if k_det is None:
        return None
    return {
        "since": np.array([r[0] for r in rows]),
        "slow": np.array([r[1] for r in rows]),
        "fast": np.array([r[2] for r in rows]),
        "clamp": int(case.clamping),
        "config": case.config,
    }


def main(argv=None) -> int:
    """Command line: generate, train, print the rows."""
    from tqdm import tqdm

    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", type=Path, default=Path("results/classification"))
    a = ap.parse_args(argv)
    cases = [c for c in make_cases() if c.config in (*TRAIN, *TEST)]
    with mp.get_context("spawn").Pool(2) as pool:
        res = list(
            tqdm(pool.imap(run_case, cases, chunksize=4), total=len(cases), desc="contact runs")
        )
    res = [r for r in res if r is not None]
    print(f"{len(res)} of {len(cases)} contacts detected")
    rng = np.random.default_rng(0)
    a.out.mkdir(parents=True, exist_ok=True)
    lines = []
    for source in ("slow", "fast"):
        for fs in ("paper", "ours"):
            tr = [r for r in res if r["config"] in TRAIN]
            X = np.concatenate([r[source] for r in tr])
            y = np.concatenate([np.full(len(r["since"]), r["clamp"]) for r in tr])
            idx = balanced(np.arange(len(y)), y, rng)
            net = train_net(inputs_from_matrix(X, fs, "clamp")[idx], y[idx], 2, 3, 30, 1e-4)
            out = []
            for s in (-1, 5, 10, 20):
                te = [(r[source][r["since"] == s], r["clamp"]) for r in res if r["config"] in TEST]
                te = [(x[0], c) for x, c in te if len(x)]
                Xt, yt = np.array([x for x, _ in te]), np.array([c for _, c in te])
                p = net.probabilities(inputs_from_matrix(Xt, fs, "clamp")).argmax(1)
                out.append(
                    f"since {s:>2} ms: collision {np.mean(p[yt == 0] == 0):.2f}, "
                    f"clamping {np.mean(p[yt == 1] == 1):.2f} (n={len(yt)})"
                )
            lines.append(f"F^ {source}, {fs} features: " + "; ".join(out))
            print(lines[-1], flush=True)
    (a.out / "at_detection.txt").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
