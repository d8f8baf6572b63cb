"""Train the two classifiers (torch): feature sets and networks chosen on validation data.

    python -m prr_experiments.dataset --out results/classifier/dataset.npz
    python -m prr_experiments.train --data results/classifier/dataset.npz

The planner uses the class of one sample per contact: with the default
``classify_delay`` of 5 ms, the classifier's output for the sample 4 ms after detection
(:data:`PLANNER_SINCE`). Accuracy is measured there, one sample per contact run.
Training takes the samples within ``SPAN`` of it. For each task (FNN 1: collision or
clamping; FNN 2: which chain) and each candidate feature set of
:data:`prr_reaction.classifier.FEATURE_SETS`, a grid search over depth, width and L2
(tanh hidden layers, Adam) trains on configurations 0-8 and validates on 9-11; its score
is the worst row of the confusion matrix at the planner's sample. The feature set and
network with the best validation score are retrained on 0-11 and shipped. Every
candidate is also tested on configurations 12-17, which neither training nor selection
has seen, for the report (the paper's feature sets among them). Training sets are
balanced by subsampling; seeds are fixed. Writes models/{clamp,chain}_fnn.npz,
models/grid_results.csv, models/report.json and row-normalised confusion matrices as PNG.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from prr_experiments.dataset import TEST_CONFIGS
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.classifier import FEATURE_SETS, MLP, MODEL_DIR, inputs_from_raw
from prr_reaction.planner import ReactionConfig

GRID = {"depth": (2, 3), "width": (30,), "l2": (1e-4, 1e-3)}
SEARCH_TRAIN = tuple(range(9))
SEARCH_VAL = (9, 10, 11)
FINAL_TRAIN = tuple(range(12))
MAX_PER_CLASS = 12000
EPOCHS = 30
SEED = 0
PLANNER_SINCE = round(ReactionConfig.classify_delay / load_params().sample_time) - 1
SPAN = 4  # training samples within this many of the planner's sample


def balanced(
    idx: np.ndarray, y: np.ndarray, rng: np.random.Generator, cap: int = MAX_PER_CLASS
) -> np.ndarray:
    """Equal numbers of every class (the smallest class size, at most ``cap``)."""
    classes = np.unique(y[idx])
    n = min(cap, min(int(np.sum(y[idx] == c)) for c in classes))
    return np.concatenate([rng.choice(idx[y[idx] == c], n, replace=False) for c in classes])


def train_net(X, y, n_classes, depth, width, l2, seed=SEED, epochs=EPOCHS) -> MLP:
    """Train one tanh MLP with Adam and an L2 penalty; returns it as a numpy MLP."""
    torch.manual_seed(seed)
    mean, std = X.mean(axis=0), X.std(axis=0) + 1e-9
    Xt = torch.tensor((X - mean) / std, dtype=torch.float32)
    yt = torch.tensor(y, dtype=torch.long)
    layers, d = [], X.shape[1]
    for _ in range(depth):
        layers += [torch.nn.Linear(d, width), torch.nn.Tanh()]
        d = width
    layers.append(torch.nn.Linear(d, n_classes))
    net = torch.nn.Sequential(*layers)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    loss_fn = torch.nn.CrossEntropyLoss()
    weights = [m.weight for m in net if isinstance(m, torch.nn.Linear)]
    g = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        perm = torch.randperm(len(Xt), generator=g)
        for i in range(0, len(Xt), 256):
            b = perm[i : i + 256]
            opt.zero_grad()
            loss = loss_fn(net(Xt[b]), yt[b]) + l2 * sum((w**2).sum() for w in weights)
            loss.backward()
            opt.step()
    lin = [m for m in net if isinstance(m, torch.nn.Linear)]
    return MLP(
        weights=[m.weight.detach().numpy().T.astype(float) for m in lin],
        biases=[m.bias.detach().numpy().astype(float) for m in lin],
        mean=mean,
        std=std,
        feature_set="",
        task="",
    )


def confusion(y_true, y_pred, n) -> np.ndarray:
    """Row-normalised confusion matrix (rows: true class)."""
    C = np.zeros((n, n))
    for t, p in zip(y_true, y_pred, strict=True):
        C[t, p] += 1
    return C / np.maximum(C.sum(axis=1, keepdims=True), 1)


def balanced_accuracy(C: np.ndarray) -> float:
    """Mean of the diagonal of a row-normalised confusion matrix."""
    return float(np.mean(np.diag(C)))


def _task_data(data, task):
    if task == "clamp":
        return np.ones(len(data["X"]), bool), data["clamping"].astype(int), 2
    mask = data["clamping"] == 1
    return mask, data["chain"].astype(int), 3


def rows_at(net: MLP, X, y, n_cls, sel) -> list[float]:
    """Per-class accuracy (the confusion matrix's diagonal) on the selected rows."""
    C = confusion(y[sel], np.argmax(net.probabilities(X[sel]), axis=1), n_cls)
    return np.diag(C).round(4).tolist()


def search_and_test(data, X, feature_set, task, rows, rng) -> tuple[MLP, dict]:
    """Grid search (train 0-8, validate 9-11 at the planner's sample), retrain on 0-11,
    test on 12-17 at the planner's sample and at every other sample of the window."""
    mask, y, n_cls = _task_data(data, task)
    cfg, since = data["config"], data["since_detection"]
    near = np.abs(since - PLANNER_SINCE) <= SPAN

    def idx(configs, sel):
        return np.nonzero(mask & np.isin(cfg, configs) & sel)[0]

    tr = balanced(idx(SEARCH_TRAIN, near), y, rng)
    va = idx(SEARCH_VAL, since == PLANNER_SINCE)
    best = None
    for depth, width, l2 in itertools.product(GRID["depth"], GRID["width"], GRID["l2"]):
        net = train_net(X[tr], y[tr], n_cls, depth, width, l2)
        score = min(rows_at(net, X, y, n_cls, va))
        rows.append(
            {
                "task": task,
                "features": feature_set,
                "depth": depth,
                "width": width,
                "l2": l2,
                "val_worst_row": round(score, 4),
            }
        )
        if best is None or score > best[0]:
            best = (score, depth, width, l2)
    _, depth, width, l2 = best
    tr = balanced(idx(FINAL_TRAIN, near), y, rng)
    t0 = time.monotonic()
    net = train_net(X[tr], y[tr], n_cls, depth, width, l2)
    train_s = time.monotonic() - t0
    net.feature_set, net.task = feature_set, task
    te = idx(TEST_CONFIGS, since == PLANNER_SINCE)
    C = confusion(y[te], np.argmax(net.probabilities(X[te]), axis=1), n_cls)
    rep = {
        "inputs": FEATURE_SETS[task][feature_set],
        "depth": depth,
        "width": width,
        "l2": l2,
        "val_worst_row": round(best[0], 4),
        "planner_since_detection": PLANNER_SINCE,
        "test_rows": np.diag(C).round(4).tolist(),
        "test_confusion": C.round(4).tolist(),
        "test_runs": len(te),
        "test_rows_by_since": {
            int(s): rows_at(net, X, y, n_cls, idx(TEST_CONFIGS, since == s))
            for s in np.unique(since)
        },
        "train_samples": len(tr),
        "final_train_seconds": round(train_s, 1),
    }
    if task == "clamp":
        ho = idx(TEST_CONFIGS, (since == PLANNER_SINCE) & data["head_on"].astype(bool))
        rep["test_head_on_collision_row"] = rows_at(net, X, y, n_cls, ho)[0]
        rep["test_head_on_runs"] = len(ho)
    return net, rep


def plot_confusions(report: dict, sets: dict, path: Path) -> None:
    """Row-normalised confusion matrices like the paper's figure, at the planner's sample."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(8, 3.6), dpi=120)
    labels = {"clamp": ["collision", "clamping"], "chain": ["C1", "C2", "C3"]}
    titles = {"clamp": "(a) collision vs clamping", "chain": "(b) clamping chain"}
    for ax, task in zip(axes, ("clamp", "chain"), strict=True):
        chosen = sets[task]
        C = np.array(report["candidates"][task][chosen]["test_confusion"])
        ax.imshow(C, cmap="Blues", vmin=0, vmax=1)
        for i, j in itertools.product(range(len(C)), range(len(C))):
            ax.text(
                j,
                i,
                f"{100 * C[i, j]:.1f} %",
                ha="center",
                va="center",
                color="w" if C[i, j] > 0.5 else "k",
            )
        ax.set_xticks(range(len(C)), labels[task])
        ax.set_yticks(range(len(C)), labels[task])
        ax.set_xlabel("predicted")
        ax.set_ylabel("true")
        ax.set_title(f"{titles[task]}: {chosen}")
    fig.suptitle(f"held-out configurations, {PLANNER_SINCE} ms after detection (the planner's)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv=None) -> None:
    """Command line: choose, train, test and write the shipped models."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--data", type=Path, default=Path("results/classifier/dataset.npz"))
    ap.add_argument("--models", type=Path, default=MODEL_DIR)
    ap.add_argument("--figures", type=Path, default=Path("docs"))
    a = ap.parse_args(argv)
    torch.set_num_threads(2)
    data = dict(np.load(a.data))
    kin = Kinematics(load_params())
    rng = np.random.default_rng(SEED)
    rows: list[dict] = []
    report: dict = {
        "dataset": {
            "samples": len(data["X"]),
            "contact_runs": int(data["n_cases"]),
            "detected_runs": len(np.unique(data["case"])),
            "generation_seconds": round(float(data["generation_seconds"]), 1),
            "train_configs": list(FINAL_TRAIN),
            "test_configs": list(TEST_CONFIGS),
        },
        "candidates": {},
        "chosen": {},
    }
    t0 = time.monotonic()
    nets = {}
    searches = [(t, f) for t in ("clamp", "chain") for f in FEATURE_SETS[t]]
    for task, feature_set in tqdm(searches, desc="feature sets", disable=None):
        X = inputs_from_raw(data["X"], feature_set, task, kin)
        net, rep = search_and_test(data, X, feature_set, task, rows, rng)
        nets[(task, feature_set)] = net
        report["candidates"].setdefault(task, {})[feature_set] = rep
    report["training_seconds_total"] = round(time.monotonic() - t0, 1)
    a.models.mkdir(parents=True, exist_ok=True)
    for task in ("clamp", "chain"):
        cands = report["candidates"][task]
        chosen = max(cands, key=lambda f: cands[f]["val_worst_row"])  # first of equals
        report["chosen"][task] = chosen
        nets[(task, chosen)].save(a.models / f"{task}_fnn.npz")
    with open(a.models / "grid_results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (a.models / "report.json").write_text(json.dumps(report, indent=2))
    a.figures.mkdir(parents=True, exist_ok=True)
    plot_confusions(report, report["chosen"], a.figures / "classifier_confusion_ours.png")
    paper = {"clamp": "paper", "chain": "paper"}
    plot_confusions(report, paper, a.figures / "classifier_confusion_paper.png")
    for task in ("clamp", "chain"):
        for fs, rep in report["candidates"][task].items():
            mark = "*" if report["chosen"][task] == fs else " "
            print(
                f"{mark} {task:5s} {fs:12s} validation worst row {rep['val_worst_row']:.3f}, "
                f"held-out rows {rep['test_rows']} ({rep['test_runs']} runs)"
            )


if __name__ == "__main__":
    main()
