"""Collision/clamping classification with two feed-forward networks (paper III-C).

FNN 1 tells a collision from a clamping, FNN 2 names the clamping chain. The trained
weights and feature scaling ship with this package (``models/*.npz``, written by
:mod:`prr_experiments.train`); inference is a numpy forward pass (tanh hidden layers,
softmax output), cheaper per sample than torch.

A sample's raw input is F^_ext, F^_fast (the detection residual), the pose x and the
twist xd (:data:`RAW_NAMES`); each network's ``feature_set`` says which inputs it takes
(:data:`FEATURE_SETS`); :mod:`prr_experiments.train` chooses them on validation data.
A lagged set (:data:`LAGS`) also takes the raw input of the sample ``lag`` estimates
earlier: :class:`ContactClassifier` keeps the raw inputs it classified, by sample stamp, and
takes the newest at least ``lag`` samples older (a sample missed in real time shifts
nothing). At the planner's sample, ``classify_delay`` - 1 samples after detection, a lag of
that many samples sees the detection sample, where a clamping's detection residual is
loudest. The lag is trained for the shipped ``classify_delay``; another delay needs
another training.
"""

from __future__ import annotations

import collections
import dataclasses
import math
from pathlib import Path

import numba
import numpy as np

from prr_model.kinematics import Kinematics
from prr_reaction.classification import Classification
from prr_reaction.features import (
    FastFeatures,
    FastResidualFeatures,
    Features,
    _fast_row,
    _feature_row,
    ours_features,
    ours_row,
)

MODEL_DIR = Path(__file__).resolve().parent / "models"
RAW_NAMES = (
    "Fx", "Fy", "Mz", "Fx_fast", "Fy_fast", "Mz_fast",
    "x", "y", "phi", "vx", "vy", "omega",
)  # fmt: skip
FEATURE_SETS = {
    # FNN 1 (collision or clamping)
    "clamp": {
        "paper": "F^_ext (the paper's)",
        "ours": "LoA distances of F^_ext, sorted by chain (features.ours)",
        "fast": "LoA distances, signed line cosines, lever, |f|, |m| of F^_fast",
        "fast_motion": "fast, and the cosine of the platform velocity with f and the speed",
        "fast_lag2": "fast_motion of this sample and of the sample 2 estimates earlier",
        "fast_lag4": "fast_motion of this sample and of the sample 4 estimates earlier",
    },
    # FNN 2 (which chain)
    "chain": {
        "paper": "F^_ext and d (the paper's)",
        "fast": "F^_fast and its d",
    },
}
LAGS = {"fast_lag2": 2, "fast_lag4": 4}
"""Samples between a lagged feature set's two raw inputs (the other sets: 0)."""


def lag_of(feature_set: str) -> int:
    """How many estimates back a feature set's second raw input lies (0: none)."""
    return LAGS.get(feature_set, 0)


@dataclasses.dataclass
class MLP:
    """A trained network: standardisation, tanh hidden layers, a linear output layer."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    mean: np.ndarray
    std: np.ndarray
    feature_set: str  # a key of FEATURE_SETS[task]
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


def raw_inputs(
    raw, feature_set: str, task: str, kin_args: tuple, lagged: np.ndarray | None = None
) -> np.ndarray:
    """The network input of one raw row (12,) (:data:`RAW_NAMES`) and, for a lagged set,
    the raw row :func:`lag_of` samples earlier (default: the same row); kin_args are
    :class:`FastFeatures` arguments (``FastFeatures(kin)._args``)."""
    raw = np.asarray(raw, dtype=float)
    old = raw if lagged is None else np.asarray(lagged, dtype=float)
    return _raw_inputs(
        np.concatenate([raw, old]), _set_code(feature_set, task), task == "clamp", *kin_args
    )


def inputs_from_raw(
    R: np.ndarray, feature_set: str, task: str, kin: Kinematics, lagged: np.ndarray | None = None
) -> np.ndarray:
    """Network inputs (n, d) from raw rows (n, 12) and their lagged rows (n, 12)."""
    args = FastFeatures(kin)._args
    R = np.asarray(R, dtype=float)
    L = R if lagged is None else np.asarray(lagged, dtype=float)
    return np.array(
        [raw_inputs(r, feature_set, task, args, old) for r, old in zip(R, L, strict=True)]
    )


def _set_code(feature_set: str, task: str) -> int:
    if feature_set not in FEATURE_SETS[task]:
        raise ValueError(f"unknown {task} feature set {feature_set!r}")
    return list(FEATURE_SETS[task]).index(feature_set)


@numba.njit(cache=True)
def _raw_inputs(raw, code, clamp, A, psi, beta, l1, l2, r, sign):
    """Network input from a raw row and its lagged row, concatenated (24,)."""
    F, Ff, x, xd = raw[0:3].copy(), raw[3:6].copy(), raw[6:9].copy(), raw[9:12].copy()
    if clamp:
        if code == 0:
            return F
        if code == 1:
            return ours_row(_feature_row(F, x, A, psi, beta, l1, l2, r, sign))
        row = _fast_row(Ff, x, xd, A, psi, beta, l1, l2, r, sign)
        if code <= 3:
            return row[:10].copy() if code == 2 else row
        old = _fast_row(
            raw[15:18].copy(), raw[18:21].copy(), raw[21:24].copy(), A, psi, beta, l1, l2, r, sign
        )
        return np.concatenate((row, old))
    src = F if code == 0 else Ff
    return _feature_row(src, x, A, psi, beta, l1, l2, r, sign)[:6].copy()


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
    """Both networks plus the features; :meth:`classify` once per sample.

    ``step``: one sample in the unit of :meth:`classify`'s ``k`` (1 for sample numbers, the
    sample time in ns for stamps in ns).
    """

    def __init__(self, clamp: MLP, chain: MLP, kinematics: Kinematics, step: int = 1):
        if step < 1:
            raise ValueError(f"classifier sample step {step} must be >= 1")
        self.clamp, self.chain, self.kin = clamp, chain, kinematics
        self.step = int(step)
        self._fast: FastFeatures | None = None
        self._nets: tuple = ()
        self._lags = (lag_of(clamp.feature_set), lag_of(chain.feature_set))
        self._history: collections.deque = collections.deque(maxlen=max(self._lags) + 1)

    @classmethod
    def load(
        cls, kinematics: Kinematics, directory: str | Path = MODEL_DIR, step: int = 1
    ) -> ContactClassifier:
        """The shipped (or another directory's) networks."""
        d = Path(directory)
        return cls(MLP.load(d / "clamp_fnn.npz"), MLP.load(d / "chain_fnn.npz"), kinematics, step)

    def warm_up(self) -> None:
        """Load the compiled features and networks once, at the workspace centre."""
        self.classify(0, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
        self.reset()

    def reset(self) -> None:
        """Forget the raw inputs kept for the lagged feature sets (a new run)."""
        self._history.clear()

    def classify(self, k: int, F, x, xd=None, F_fast=None) -> Classification:
        """Classify sample k from the estimate F^_ext (3,), the estimated pose x (3,) and
        twist xd (3,) and the detection residual F^_fast (3,) (zeros when not given).

        The raw input of a classified sample is kept by k: a lagged feature set takes the
        newest kept at least ``lag`` samples before k (the oldest kept while there is none).
        A k at or before the newest kept one (a replay, a new run) starts afresh, as
        :meth:`reset` does. A sample that cannot be classified is not kept."""
        if self._fast is None:
            self._fast = FastResidualFeatures(self.kin)
            self._nets = (
                _set_code(self.clamp.feature_set, "clamp"),
                _set_code(self.chain.feature_set, "chain"),
                self.clamp.compiled(),
                self.chain.compiled(),
            )
        z = np.zeros(3)
        raw = np.concatenate(
            [
                np.asarray(F, dtype=float),
                z if F_fast is None else np.asarray(F_fast, dtype=float),
                np.asarray(x, dtype=float),
                z if xd is None else np.asarray(xd, dtype=float),
            ]
        )
        h = self._history
        if h and h[-1][0] >= k:
            h.clear()
        lagged = [raw if lag == 0 else self._lagged(k - lag * self.step, raw) for lag in self._lags]
        c1, c2, n1, n2 = self._nets
        p_clamp, p_chain = _classify_raw(
            np.concatenate([raw, lagged[0]]),
            np.concatenate([raw, lagged[1]]),
            c1,
            c2,
            self._fast._args,
            *n1,
            *n2,
        )
        if not all(map(math.isfinite, [p_clamp, *p_chain.tolist()])):
            raise ValueError("classifier input is not finite (or the pose is unreachable)")
        h.append((k, raw))
        chain = int(np.argmax(p_chain))
        return Classification(k, p_clamp >= 0.5, p_clamp, chain, tuple(p_chain.tolist()))

    def _lagged(self, before: int, raw: np.ndarray) -> np.ndarray:
        """The newest kept raw input (12,) of a sample at or before ``before`` (in the unit
        of k; the oldest kept if none is; ``raw`` itself if nothing is kept)."""
        for kk, old in reversed(self._history):
            if kk <= before:
                return old
        return self._history[0][1] if self._history else raw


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


def _classify_raw(raw1, raw2, c1, c2, kin_args, m1, s1, W1, b1, m2, s2, W2, b2):
    """P(clamping) and P(chain) (3,) from each network's raw and lagged rows (24,) and the
    two feature-set codes."""
    xc = _raw_inputs(raw1, c1, True, *kin_args)
    xh = _raw_inputs(raw2, c2, False, *kin_args)
    if not all(map(math.isfinite, [*xc.tolist(), *xh.tolist()])):
        return math.nan, np.full(3, math.nan)
    return _mlp_probabilities(xc, m1, s1, W1, b1)[1], _mlp_probabilities(xh, m2, s2, W2, b2)
