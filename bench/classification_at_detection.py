"""How well the shipped classifiers do at each sample around detection, on held-out data.

    python bench/classification_at_detection.py [--data results/classifier/dataset.npz]
        [--out results/classification]

The data set of :mod:`prr_experiments.dataset` holds, for every contact run (the planner
retracting), the classifier's raw inputs from ``PRE`` samples before detection to 20
samples after it. This runs the shipped networks (``ContactClassifier.classify``, the
node's code, fed each run's samples in order as the node is) on the held-out
configurations (``TEST_CONFIGS``) at each of those samples, one sample per run,
and prints the collision row, the clamping row, the head-on platform hits' row and the
chain rows. The planner reads the class of the sample ``classify_delay`` - 1 ms after
detection (marked); its classification before detection is the ``-1`` row. ``--wrong``
also lists the held-out runs whose collision-or-clamping class is wrong at that sample:
case, configuration, body and p(clamping).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from prr_experiments.dataset import TEST_CONFIGS
from prr_experiments.train import PLANNER_SINCE
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.classifier import ContactClassifier


def main(argv=None) -> int:
    """Command line: classify the held-out samples, print and write the rows."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--data", type=Path, default=Path("results/classifier/dataset.npz"))
    ap.add_argument("--out", type=Path, default=Path("results/classification"))
    ap.add_argument("--wrong", action="store_true", help="list the misclassified runs")
    a = ap.parse_args(argv)
    d = dict(np.load(a.data))
    clf = ContactClassifier.load(Kinematics(load_params()))
    test = np.isin(d["config"], TEST_CONFIGS)
    X, got_at = d["X"], {}
    for case in np.unique(d["case"][test]):
        clf.reset()
        for k, i in enumerate(np.nonzero(d["case"] == case)[0]):  # in sample order
            got_at[i] = clf.classify(k, X[i, 0:3], X[i, 6:9], X[i, 9:12], X[i, 3:6])
    out, lines = {}, []
    for s in np.unique(d["since_detection"]):
        if s < -1:
            continue
        idx = np.nonzero(test & (d["since_detection"] == s))[0]
        got = [got_at[i] for i in idx]
        p = np.array([c.clamping for c in got])
        ch = np.array([c.chain for c in got])
        y, chain, head_on = d["clamping"][idx], d["chain"][idx], d["head_on"][idx].astype(bool)
        rows = {
            "collision": float(np.mean(~p[y == 0])),
            "clamping": float(np.mean(p[y == 1])),
            "head_on": float(np.mean(~p[head_on])),
            "chain": [float(np.mean(ch[(y == 1) & (chain == c)] == c)) for c in range(3)],
            "runs": len(idx),
        }
        out[int(s)] = rows
        mark = "  <- the planner's" if s == PLANNER_SINCE else ""
        lines.append(
            f"{int(s):>3} ms after detection: collision {rows['collision']:.3f}, clamping "
            f"{rows['clamping']:.3f}, head-on {rows['head_on']:.3f}, chain "
            f"{', '.join(f'{c:.3f}' for c in rows['chain'])} ({rows['runs']} runs){mark}"
        )
        print(lines[-1], flush=True)
    if a.wrong:
        idx = np.nonzero(test & (d["since_detection"] == PLANNER_SINCE))[0]
        for i in idx:
            c = got_at[i]
            if bool(c.clamping) != bool(d["clamping"][i]):
                print(
                    f"wrong at the planner's sample: case {int(d['case'][i])}, configuration "
                    f"{int(d['config'][i])}, {d['body'][i]}, p(clamping) {c.p_clamping:.3f}"
                )
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "at_detection.json").write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
