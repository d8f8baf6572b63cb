"""Train the two classifiers (torch): feature sets and networks chosen by cross-validation.

    python -m prr_experiments.dataset --out results/classifier/dataset.npz
    python -m prr_experiments.train --data results/classifier/dataset.npz

The planner uses the class of one sample per contact: with the default
``classify_delay`` of 5 ms, the classifier's output for the sample 4 ms after detection
(:data:`PLANNER_SINCE`). Accuracy is measured there, one sample per contact run.
Training takes the samples within ``SPAN`` of it.

Model selection sees the training configurations only
(:data:`prr_experiments.dataset.TRAIN_CONFIGS`). For each task (FNN 1: collision or
clamping; FNN 2: which chain), every candidate (a feature set of
:data:`prr_reaction.classifier.FEATURE_SETS` and a point of :data:`GRID`: depth, width,
L2; for FNN 1 (:data:`BALANCE_SEARCHED`: every set) also the loss weight of the
collision class and whether the extra link-2 collisions are trained on) is
cross-validated over :data:`FOLDS` (groups of configurations): trained on
the other folds, it predicts the held-back fold. Its score is the worst row of the
confusion matrix of the pooled out-of-fold predictions at the planner's sample (the extra
cases are never scored); ties go to the higher mean row, then to the first candidate. The
best candidate of each task is retrained on all training configurations, shipped, and
tested once on :data:`prr_experiments.dataset.TEST_CONFIGS`, which no choice has seen.
Training runs on one torch thread per process (``--workers`` cross-validate at once).
A lagged feature set (:data:`prr_reaction.classifier.LAGS`) takes its second raw row from
the same run (the data set keeps ``PRE`` samples before detection for it).
The paper's feature sets, at their best cross-validated point, are tested the same way
for the comparison figure. Training sets are balanced by subsampling; seeds are fixed.
Writes models/{clamp,chain}_fnn.npz, models/grid_results.csv (every candidate's
cross-validation), models/report.json and row-normalised confusion matrices as PNG.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from prr_experiments.dataset import TEST_CONFIGS, TRAIN_CONFIGS
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.classifier import FEATURE_SETS, MLP, MODEL_DIR, inputs_from_raw, lag_of
from prr_reaction.planner import ReactionConfig

GRID = {
    "depth": (2, 3),
    "width": (30,),
    "l2": (1e-4, 1e-3),
    "collision_weight": (0.5, 1.0, 2.0),  # FNN 1 only: loss weight of the collision class
    "extra": (False, True),  # FNN 1 only: train on the extra link-2 collisions too
}
BALANCE_SEARCHED = tuple(FEATURE_SETS["clamp"])  # FNN 1: collision_weight and extra searched
N_FOLDS = 4
FOLDS = tuple(tuple(TRAIN_CONFIGS[i::N_FOLDS]) for i in range(N_FOLDS))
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


def train_net(
    X, y, n_classes, depth, width, l2, seed=SEED, epochs=EPOCHS, class_weights=None
) -> MLP:
    """Train one tanh MLP with Adam and an L2 penalty (cross-entropy, weighted per class by
    ``class_weights`` if given); returns it as a numpy MLP."""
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
    w = None if class_weights is None else torch.tensor(class_weights, dtype=torch.float32)
    loss_fn = torch.nn.CrossEntropyLoss(weight=w)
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


def lagged_rows(data: dict, lag: int) -> tuple[np.ndarray, np.ndarray]:
    """The raw row ``lag`` samples earlier in the same run for every row (n, 12), and
    whether the data set holds it (where not, the row itself)."""
    X, case, since = data["X"], data["case"], data["since_detection"]
    if lag == 0:
        return X, np.ones(len(X), bool)
    where = {(c, s): i for i, (c, s) in enumerate(zip(case.tolist(), since.tolist(), strict=True))}
    src = np.array(
        [where.get((c, s - lag), -1) for c, s in zip(case.tolist(), since.tolist(), strict=True)]
    )
    ok = src >= 0
    return X[np.where(ok, src, np.arange(len(X)))], ok


def _task_data(data, task):
    if task == "clamp":
        return np.ones(len(data["X"]), bool), data["clamping"].astype(int), 2
    mask = data["clamping"] == 1
    return mask, data["chain"].astype(int), 3


def rows_at(net: MLP, X, y, n_cls, sel) -> list[float]:
    """Per-class accuracy (the confusion matrix's diagonal) on the selected rows."""
    C = confusion(y[sel], np.argmax(net.probabilities(X[sel]), axis=1), n_cls)
    return np.diag(C).round(4).tolist()


def candidates(task: str) -> list[dict]:
    """Every candidate of a task: feature set and grid point."""
    out = []
    for fs in FEATURE_SETS[task]:
        keys = ["depth", "width", "l2"]
        if task == "clamp" and fs in BALANCE_SEARCHED:
            keys += ["collision_weight", "extra"]
        for point in itertools.product(*(GRID[k] for k in keys)):
            c = {"features": fs, **dict(zip(keys, point, strict=True))}
            c.setdefault("collision_weight", 1.0)
            c.setdefault("extra", False)
            out.append(c)
    return out


class TaskData:
    """One task's labels, inputs per feature set, and row selections."""

    def __init__(self, data: dict, task: str, kin: Kinematics):
        self.task = task
        self.mask, self.y, self.n_cls = _task_data(data, task)
        self.cfg, self.since = data["config"], data["since_detection"]
        self.extra = data["extra"].astype(bool)
        self.head_on = data["head_on"].astype(bool)
        self.near = np.abs(self.since - PLANNER_SINCE) <= SPAN
        self.X, self.valid = {}, {}
        for fs in FEATURE_SETS[task]:
            lagged, ok = lagged_rows(data, lag_of(fs))
            self.X[fs] = inputs_from_raw(data["X"], fs, task, kin, lagged)
            self.valid[fs] = ok & np.all(np.isfinite(self.X[fs]), axis=1)

    def idx(self, configs, sel, extra=False, features: str | None = None) -> np.ndarray:
        """Rows of the task in ``configs`` where ``sel``, with the extra cases if ``extra``,
        and (given ``features``) where that set's inputs are there."""
        keep = self.mask & np.isin(self.cfg, configs) & sel
        if not extra:
            keep &= ~self.extra
        if features is not None:
            keep &= self.valid[features]
        return np.nonzero(keep)[0]

    def fit(self, cand: dict, configs, rng: np.random.Generator) -> tuple[MLP, int]:
        """Train a candidate on ``configs`` (balanced samples near the planner's); the
        network and its number of training samples."""
        tr = balanced(self.idx(configs, self.near, cand["extra"], cand["features"]), self.y, rng)
        weights = None
        if self.task == "clamp":
            weights = [cand["collision_weight"], 1.0]
        X = self.X[cand["features"]]
        net = train_net(
            X[tr],
            self.y[tr],
            self.n_cls,
            cand["depth"],
            cand["width"],
            cand["l2"],
            class_weights=weights,
        )
        net.feature_set, net.task = cand["features"], self.task
        return net, len(tr)

    def predict(self, net: MLP, rows: np.ndarray) -> np.ndarray:
        """The class of each row."""
        return np.argmax(net.probabilities(self.X[net.feature_set][rows]), axis=1)


def cross_validate(td: TaskData, cand: dict) -> dict:
    """Pooled out-of-fold rows at the planner's sample over :data:`FOLDS`."""
    truth, pred, fold_worst = [], [], []
    for k, held in enumerate(FOLDS):
        train = [c for c in TRAIN_CONFIGS if c not in held]
        net, _ = td.fit(cand, train, np.random.default_rng(SEED + k))
        va = td.idx(held, td.since == PLANNER_SINCE)
        p = td.predict(net, va)
        truth.append(td.y[va])
        pred.append(p)
        fold_worst.append(float(np.diag(confusion(td.y[va], p, td.n_cls)).min()))
    C = confusion(np.concatenate(truth), np.concatenate(pred), td.n_cls)
    rows = np.diag(C)
    return {
        "cv_worst_row": round(float(rows.min()), 4),
        "cv_mean_row": round(float(rows.mean()), 4),
        "cv_rows": rows.round(4).tolist(),
        "cv_fold_worst_rows": np.round(fold_worst, 4).tolist(),
        "cv_runs": int(sum(len(t) for t in truth)),
    }


def test_once(td: TaskData, cand: dict, cv: dict) -> tuple[MLP, dict]:
    """Retrain ``cand`` on all training configurations and test it on the held-out ones
    at the planner's sample (and, for the report, at every sample of the window)."""
    t0 = time.monotonic()
    net, n_train = td.fit(cand, TRAIN_CONFIGS, np.random.default_rng(SEED))
    train_s = time.monotonic() - t0
    te = td.idx(TEST_CONFIGS, td.since == PLANNER_SINCE)
    C = confusion(td.y[te], td.predict(net, te), td.n_cls)
    X = td.X[cand["features"]]
    rep = {
        "inputs": FEATURE_SETS[td.task][cand["features"]],
        **{k: cand[k] for k in ("depth", "width", "l2", "collision_weight", "extra")},
        **cv,
        "planner_since_detection": PLANNER_SINCE,
        "test_rows": np.diag(C).round(4).tolist(),
        "test_confusion": C.round(4).tolist(),
        "test_runs": len(te),
        "test_rows_by_since": {
            int(s): rows_at(
                net, X, td.y, td.n_cls, td.idx(TEST_CONFIGS, td.since == s, False, cand["features"])
            )
            for s in np.unique(td.since)
            if s >= -1
        },
        "train_samples": n_train,
        "final_train_seconds": round(train_s, 1),
    }
    if td.task == "clamp":
        ho = td.idx(TEST_CONFIGS, (td.since == PLANNER_SINCE) & td.head_on)
        rep["test_head_on_collision_row"] = rows_at(net, X, td.y, td.n_cls, ho)[0]
        rep["test_head_on_runs"] = len(ho)
    return net, rep


def plot_confusions(report: dict, label: str, path: Path) -> None:
    """Row-normalised confusion matrices like the paper's figure, at the planner's sample."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(8, 3.6), dpi=120)
    labels = {"clamp": ["collision", "clamping"], "chain": ["C1", "C2", "C3"]}
    titles = {"clamp": "(a) collision vs clamping", "chain": "(b) clamping chain"}
    for ax, task in zip(axes, ("clamp", "chain"), strict=True):
        rep = report["tested"][task][label]
        C = np.array(rep["test_confusion"])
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
        ax.set_title(f"{titles[task]}: {rep['features']}")
    fig.suptitle(f"held-out configurations, {PLANNER_SINCE} ms after detection (the planner's)")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def choose(task: str, results: list[dict]) -> dict:
    """The best cross-validated candidate of a task (worst row, then mean row, then order)."""
    mine = [r for r in results if r["task"] == task]
    return max(mine, key=lambda r: (r["cv_worst_row"], r["cv_mean_row"]))


_TDS: dict = {}


def _cv_job(job: tuple[str, dict]) -> dict:
    """One candidate's cross-validation in a worker (deterministic: fixed seeds)."""
    torch.set_num_threads(1)
    task, cand = job
    return {"task": task, **cand, **cross_validate(_TDS[task], cand)}


def main(argv=None) -> None:
    """Command line: cross-validate, choose, train, test once and write the shipped models."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--data", type=Path, default=Path("results/classifier/dataset.npz"))
    ap.add_argument("--models", type=Path, default=MODEL_DIR)
    ap.add_argument("--figures", type=Path, default=Path("docs"))
    ap.add_argument("--workers", type=int, default=2, help="cross-validation processes")
    a = ap.parse_args(argv)
    torch.set_num_threads(1)  # small networks: one thread is faster on shared cores
    data = dict(np.load(a.data))
    kin = Kinematics(load_params())
    t0 = time.monotonic()
    tds = {task: TaskData(data, task, kin) for task in ("clamp", "chain")}
    jobs = [(task, c) for task in ("clamp", "chain") for c in candidates(task)]
    global _TDS
    _TDS = tds  # the workers (forked) read the inputs from here
    with mp.get_context("fork").Pool(a.workers) as pool:
        results = list(
            tqdm(pool.imap(_cv_job, jobs), total=len(jobs), desc="cross-validation", disable=None)
        )
    cv_s = time.monotonic() - t0
    report: dict = {
        "dataset": {
            "samples": len(data["X"]),
            "contact_runs": int(data["n_cases"]),
            "detected_runs": len(np.unique(data["case"])),
            "extra_link2_runs": len(np.unique(data["case"][data["extra"].astype(bool)])),
            "generation_seconds": round(float(data["generation_seconds"]), 1),
            "train_configs": list(TRAIN_CONFIGS),
            "cv_folds": [list(f) for f in FOLDS],
            "test_configs": list(TEST_CONFIGS),
        },
        "cv_candidates": len(results),
        "cv_seconds": round(cv_s, 1),
        "chosen": {},
        "tested": {},
    }
    a.models.mkdir(parents=True, exist_ok=True)
    for task in ("clamp", "chain"):
        best = choose(task, results)
        paper = choose(task, [r for r in results if r["features"] == "paper"])
        report["chosen"][task] = best["features"]
        for label, r in (("chosen", best), ("paper", paper)):
            cand = {
                k: r[k] for k in ("features", "depth", "width", "l2", "collision_weight", "extra")
            }
            cv = {k: v for k, v in r.items() if k.startswith("cv_")}
            net, rep = test_once(tds[task], cand, cv)
            report["tested"].setdefault(task, {})[label] = {"features": r["features"], **rep}
            if label == "chosen":
                net.save(a.models / f"{task}_fnn.npz")
    report["training_seconds_total"] = round(time.monotonic() - t0, 1)
    with open(a.models / "grid_results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(results[0]))
        w.writeheader()
        w.writerows(results)
    (a.models / "report.json").write_text(json.dumps(report, indent=2))
    a.figures.mkdir(parents=True, exist_ok=True)
    plot_confusions(report, "chosen", a.figures / "classifier_confusion_ours.png")
    plot_confusions(report, "paper", a.figures / "classifier_confusion_paper.png")
    for task in ("clamp", "chain"):
        for label, rep in report["tested"][task].items():
            print(
                f"{label:6s} {task:5s} {rep['features']:12s} cross-validated rows {rep['cv_rows']}, "
                f"held-out rows {rep['test_rows']} ({rep['test_runs']} runs)"
            )
    print(f"cross-validation {cv_s:.0f} s, total {report['training_seconds_total']:.0f} s")


if __name__ == "__main__":
    main()
