"""Train the two classifiers (torch): grid search, held-out test, shipped weights.

    python -m prr_experiments.dataset --out results/classifier/dataset.npz
    python -m prr_experiments.train --data results/classifier/dataset.npz

tanh hidden layers, Adam, an L2 term on the weights; depth, width and L2 chosen by a
grid search that trains on configurations 0-8 and validates on 9-11; the chosen network
is retrained on 0-11 and tested once on configurations 12-17, which neither training nor
model selection has seen. Training sets are balanced by subsampling; seeds are fixed.
Both the paper's features (FNN 1: F^_ext; FNN 2: F^_ext and d) and ours (adding the
distances of the line of action to the base joints and elbows) are trained and tested;
ours are shipped. Writes models/{clamp,chain}_fnn.npz, models/grid_results.csv,
models/report.json and row-normalised confusion matrices as PNG.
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
from prr_reaction.classifier import MLP, MODEL_DIR, inputs_from_matrix

GRID = {"depth": (1, 3, 5), "width": (16, 30), "l2": (0.0, 1e-4, 1e-3)}
SEARCH_TRAIN = tuple(range(9))
SEARCH_VAL = (9, 10, 11)
FINAL_TRAIN = tuple(range(12))
MAX_PER_CLASS = 12000
EPOCHS = 30
SEED = 0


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


def search_and_test(data, feature_set, task, rows, rng) -> tuple[MLP, dict]:
    """Grid search on the search split, retrain on all training configs, test once."""
    mask, y, n_cls = _task_data(data, task)
    X = inputs_from_matrix(data["X"], feature_set, task)
    cfg = data["config"]

    def idx(configs):
        return np.nonzero(mask & np.isin(cfg, configs))[0]

    tr = balanced(idx(SEARCH_TRAIN), y, rng)
    va = idx(SEARCH_VAL)
    best = None
    combos = list(itertools.product(GRID["depth"], GRID["width"], GRID["l2"]))
    for depth, width, l2 in tqdm(
        combos, desc=f"grid {task}/{feature_set}", leave=False, disable=None
    ):
        net = train_net(X[tr], y[tr], n_cls, depth, width, l2)
        C = confusion(y[va], np.argmax(net.probabilities(X[va]), axis=1), n_cls)
        acc = balanced_accuracy(C)
        rows.append(
            {
                "task": task,
                "features": feature_set,
                "depth": depth,
                "width": width,
                "l2": l2,
                "val_balanced_accuracy": round(acc, 4),
            }
        )
        if best is None or acc > best[0]:
            best = (acc, depth, width, l2)
    _, depth, width, l2 = best
    tr = balanced(idx(FINAL_TRAIN), y, rng)
    t0 = time.monotonic()
    net = train_net(X[tr], y[tr], n_cls, depth, width, l2)
    train_s = time.monotonic() - t0
    net.feature_set, net.task = feature_set, task
    te = idx(TEST_CONFIGS)
    C = confusion(y[te], np.argmax(net.probabilities(X[te]), axis=1), n_cls)
    return net, {
        "depth": depth,
        "width": width,
        "l2": l2,
        "val_balanced_accuracy": round(best[0], 4),
        "test_balanced_accuracy": round(balanced_accuracy(C), 4),
        "test_accuracy": round(
            float(np.mean(np.argmax(net.probabilities(X[te]), axis=1) == y[te])), 4
        ),
        "test_confusion": C.round(4).tolist(),
        "test_samples": len(te),
        "train_samples": len(tr),
        "final_train_seconds": round(train_s, 1),
    }


def plot_confusions(report: dict, feature_set: str, path: Path) -> None:
    """Row-normalised confusion matrices like the paper's figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(8, 3.6), dpi=120)
    labels = {"clamp": ["collision", "clamping"], "chain": ["C1", "C2", "C3"]}
    titles = {"clamp": "(a) collision vs clamping", "chain": "(b) clamping chain"}
    for ax, task in zip(axes, ("clamp", "chain"), strict=True):
        C = np.array(report[feature_set][task]["test_confusion"])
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
        ax.set_title(titles[task])
    fig.suptitle(f"held-out configurations, {feature_set} features")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv=None) -> None:
    """Command line: grid search, test and write the shipped models."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--data", type=Path, default=Path("results/classifier/dataset.npz"))
    ap.add_argument("--models", type=Path, default=MODEL_DIR)
    ap.add_argument("--figures", type=Path, default=Path("docs"))
    a = ap.parse_args(argv)
    torch.set_num_threads(2)
    data = dict(np.load(a.data))
    rng = np.random.default_rng(SEED)
    rows: list[dict] = []
    report: dict = {
        "dataset": {
            "samples": len(data["X"]),
            "clamping_samples": int(data["clamping"].sum()),
            "contact_runs": int(data["n_cases"]),
            "generation_seconds": round(float(data["generation_seconds"]), 1),
            "train_configs": list(FINAL_TRAIN),
            "test_configs": list(TEST_CONFIGS),
        }
    }
    t0 = time.monotonic()
    nets = {}
    searches = list(itertools.product(("paper", "ours"), ("clamp", "chain")))
    for feature_set, task in tqdm(searches, desc="classifier searches", disable=None):
        net, rep = search_and_test(data, feature_set, task, rows, rng)
        nets[(feature_set, task)] = net
        report.setdefault(feature_set, {})[task] = rep
    report["training_seconds_total"] = round(time.monotonic() - t0, 1)
    a.models.mkdir(parents=True, exist_ok=True)
    for task in ("clamp", "chain"):
        nets[("ours", task)].save(a.models / f"{task}_fnn.npz")
    with open(a.models / "grid_results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (a.models / "report.json").write_text(json.dumps(report, indent=2))
    a.figures.mkdir(parents=True, exist_ok=True)
    for feature_set in ("paper", "ours"):
        plot_confusions(report, feature_set, a.figures / f"classifier_confusion_{feature_set}.png")
    print(
        json.dumps(
            {k: v for k, v in report.items() if k != "dataset"} | {"dataset": report["dataset"]},
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
