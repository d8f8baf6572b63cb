"""Collision/clamping classification with two feed-forward networks (paper III-C).

FNN 1 tells a collision from a clamping, FNN 2 names the clamping chain. The trained
weights and feature scaling ship with this package (``models/*.npz``, written by
:mod:`prr_experiments.train`); inference is a numpy forward pass (tanh hidden layers,
softmax output), cheaper per sample than torch.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numba
import numpy as np

from prr_model.kinematics import Kinematics
from prr_reaction.classification import Classification
from prr_reaction.features import FastFeatures, Features, ours_features, ours_row

MODEL_DIR = Path(__file__).resolve().parent / "models"


@dataclasses.dataclass
class MLP:
    """A trained network: standardisation, tanh hidden layers, a linear output layer."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    mean: np.ndarray
    std: np.ndarray
    feature_set: str  # "paper" or "ours"
    task: str  # "clamp" or "chain"

    @classmethod
    def load(cls, path: str | Path) -> MLP:
        """Read a network written by :meth:`save`."""
        z = np.load(path)
        n = int(z["n_layers"])
        return cls(
            weights=[z[f"W{i}"] for i in range(n)],
            biases=[z[f"b{i}"] for i in range(n)],
            mean=z["mean"],
            std=z["std"],
            feature_set=str(z["feature_set"]),
            task=str(z["task"]),
        )

    def save(self, path: str | Path, **meta) -> None:
        """Write weights, scaling and metadata to an npz file."""
        arrays = {f"W{i}": w for i, w in enumerate(self.weights)}
        arrays.update({f"b{i}": b for i, b in enumerate(self.biases)})
        np.savez(
            path,
            n_layers=len(self.weights),
            mean=self.mean,
            std=self.std,
            feature_set=self.feature_set,
            task=self.task,
            **arrays,
            **{k: np.asarray(v) for k, v in meta.items()},
        )

    def compiled(self) -> tuple:
        """Arguments of :func:`_mlp_probabilities` for this network (one input row)."""
        return (
            np.asarray(self.mean, dtype=float),
            np.asarray(self.std, dtype=float),
            tuple(np.ascontiguousarray(W, dtype=float) for W in self.weights),
            tuple(np.asarray(b, dtype=float) for b in self.biases),
        )

    def probabilities(self, x: np.ndarray) -> np.ndarray:
        """Class probabilities for inputs (n, d) or (d,)."""
        h = (np.asarray(x, dtype=float) - self.mean) / self.std
        last = len(self.weights) - 1
        for i, (W, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = h @ W + b
            if i < last:
                h = np.tanh(h)
        h = h - np.max(h, axis=-1, keepdims=True)
        e = np.exp(h)
        return e / np.sum(e, axis=-1, keepdims=True)


def inputs(f: Features, feature_set: str, task: str) -> np.ndarray:
    """The network input of a feature set for a task (our FNN 2 keeps the paper's)."""
    if feature_set == "ours" and task == "clamp":
        return f.ours()
    return f.paper_clamp() if task == "clamp" else f.paper_chain()


def inputs_from_matrix(X: np.ndarray, feature_set: str, task: str) -> np.ndarray:
    """Network inputs (n, d) from a data-set feature matrix (n, 12): F, d, d_A, d_B."""
    if feature_set == "ours" and task == "clamp":
        return ours_features(X)
    return X[:, :3] if task == "clamp" else X[:, :6]


class ContactClassifier:
    """Both networks plus the features; :meth:`classify` once per sample."""

    def __init__(self, clamp: MLP, chain: MLP, kinematics: Kinematics):
        self.clamp, self.chain, self.kin = clamp, chain, kinematics
        self._fast: FastFeatures | None = None
        self._nets: tuple = ()

    @classmethod
    def load(cls, kinematics: Kinematics, directory: str | Path = MODEL_DIR) -> ContactClassifier:
        """The shipped (or another directory's) networks."""
        d = Path(directory)
        return cls(MLP.load(d / "clamp_fnn.npz"), MLP.load(d / "chain_fnn.npz"), kinematics)

    def warm_up(self) -> None:
        """Load the compiled features and networks once, at the workspace centre."""
        self.classify(0, np.zeros(3), np.zeros(3))

    def classify(self, k: int, F, x, q=None) -> Classification:
        """Classify the estimate F^_ext (3,) at estimated pose x (3,) of sample k."""
        if self._fast is None:
            self._fast = FastFeatures(self.kin)
            self._nets = (self.clamp.compiled(), self.chain.compiled())
        row = self._fast.row(F, x)
        p_clamp, p_chain = _classify_row(
            row,
            self.clamp.feature_set == "ours",
            *self._nets[0],
            *self._nets[1],
        )
        if not math.isfinite(p_clamp):
            raise ValueError("classifier input is not finite (or the pose is unreachable)")
        chain = int(np.argmax(p_chain))
        return Classification(k, p_clamp >= 0.5, p_clamp, chain, tuple(p_chain.tolist()))


@numba.njit(cache=True)
def _mlp_probabilities(x, mean, std, Ws, bs):
    """:meth:`MLP.probabilities` of one input row, compiled."""
    h = (x - mean) / std
    last = len(Ws) - 1
    for i in range(len(Ws)):
        h = h @ Ws[i] + bs[i]
        if i < last:
            h = np.tanh(h)
    h = h - np.max(h)
    e = np.exp(h)
    return e / np.sum(e)


@numba.njit(cache=True)
def _classify_row(row, clamp_ours, m1, s1, W1, b1, m2, s2, W2, b2):
    """P(clamping) and P(chain) (3,) from a feature row F, d, d_A, d_B (12,), with the
    inputs of :func:`inputs` (FNN 2 takes F^_ext and d in both feature sets)."""
    xc = ours_row(row) if clamp_ours else row[:3].copy()
    p = _mlp_probabilities(xc, m1, s1, W1, b1)
    return p[1], _mlp_probabilities(row[:6].copy(), m2, s2, W2, b2)
