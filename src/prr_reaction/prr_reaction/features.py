"""Line of action of the estimated force and the classifier features (paper III-A, III-C).

    m^ = S^T(f^) r              (eq. 12, planar: m_z = (r x f)_z)
    r_mP,LoA = (S^T(f^))^+ m^   (eq. 13): the shortest lever from the platform centre
    r_LoA(l) = r_mP,LoA + l n_f (eq. 14), n_f = f^ / |f^|
    d_i = |(r_cJi - r_mP,LoA) x n_f|   (eq. 16): distance of the LoA to coupling joint i

All vectors are planar, in world axes, relative to the platform centre (as F^_ext in
frame ``platform_aligned``) unless a name says world. Units m, N, N m, rad.
Besides the paper's features (F^_ext; F^_ext and d) we compute the distances of the LoA
to the base joints A_i and the elbows B_i: a clamping at chain i acts on the platform
along the line A_i C_i, a collision on link 1 of chain i along link 2 (B_i C_i).
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from prr_model import line_of_action
from prr_model.fast import ModelState
from prr_model.kinematics import Configuration, Kinematics

MIN_FORCE = 1e-9  # N: below this there is no direction


def skew(v) -> np.ndarray:
    """S(v) with S(v) w = v x w, for a 3-vector."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def lever_pinv(F) -> np.ndarray:
    """r_mP,LoA by the Moore-Penrose inverse of S^T(f^) (eq. 13), the paper's formula."""
    f = np.array([F[0], F[1], 0.0])
    m = np.array([0.0, 0.0, F[2]])
    return (np.linalg.pinv(skew(f).T) @ m)[:2]


def lever(F) -> np.ndarray:
    """r_mP,LoA (2,) in closed form: m_z (f_y, -f_x) / |f|^2 (equals :func:`lever_pinv`)."""
    return line_of_action.lever(F, MIN_FORCE)


def direction(F) -> np.ndarray:
    """n_f = f^ / |f^| (2,); zeros when there is no force."""
    return line_of_action.direction(F, MIN_FORCE)


def line_point(F, lam: float) -> np.ndarray:
    """r_LoA(lambda) = r_mP,LoA + lambda n_f (eq. 14), relative to the platform centre."""
    return lever(F) + lam * direction(F)


def line_distance(F, points) -> np.ndarray:
    """Distances (m) of the LoA to points (n, 2) given relative to the platform centre."""
    r, n = lever(F), direction(F)
    d = np.asarray(points, dtype=float) - r
    return np.abs(d[:, 0] * n[1] - d[:, 1] * n[0])


def coupling_distances(F, cfg: Configuration) -> np.ndarray:
    """d (3,) of eq. 16: distance of the LoA to each coupling joint (m)."""
    return line_distance(F, cfg.C - cfg.x[:2])


def clamp_angles(cfg: Configuration) -> np.ndarray:
    """Clamping angles q_cl,i = pi - q_p,i (rad)."""
    return np.pi - cfg.qp


def elbow_gradient(
    state: ModelState | None = None, kin: Kinematics | None = None, cfg=None
) -> np.ndarray:
    """dq_p,i/dx_r (3,) at fixed platform position: column x_r of the elbow rows of J_q,x."""
    if state is not None:
        return state.J[:, 1, 2].copy()
    return kin.chain_jacobians(cfg)[:, 1, 2]


@dataclasses.dataclass
class Features:
    """Classifier inputs of one sample."""

    F: np.ndarray  # F^_ext (3,)
    d: np.ndarray  # LoA to coupling joints (3,), m
    d_base: np.ndarray  # LoA to base joints A_i (3,), m
    d_elbow: np.ndarray  # LoA to elbows B_i (3,), m

    def paper_clamp(self) -> np.ndarray:
        """FNN 1 input of the paper: F^_ext."""
        return self.F

    def paper_chain(self) -> np.ndarray:
        """FNN 2 input of the paper: F^_ext and d."""
        return np.concatenate([self.F, self.d])

    def ours(self) -> np.ndarray:
        """Our input to FNN 1, free of the configuration's orientation in the world.

        The chains sorted by d (nearest LoA first): for the nearest, d, d_A and d_B; for
        the other two, d; and the lever |r_mP,LoA| = |m| / |f|. A clamping at chain i
        acts along A_i C_i (d_i = d_A,i = 0), a collision on its link 1 along link 2
        (d_i = d_B,i = 0), a platform contact anywhere.
        """
        return ours_features(np.concatenate([self.F, self.d, self.d_base, self.d_elbow])[None])[0]


def ours_features(X: np.ndarray) -> np.ndarray:
    """:meth:`Features.ours` for a matrix (n, 12) of F^_ext, d, d_A, d_B rows."""
    X = np.asarray(X, dtype=float)
    order = np.argsort(X[:, 3:6], axis=1)
    rows = np.arange(len(X))[:, None]
    d, dA, dB = X[:, 3:6][rows, order], X[:, 6:9][rows, order], X[:, 9:12][rows, order]
    lever_len = np.abs(X[:, 2]) / np.maximum(np.hypot(X[:, 0], X[:, 1]), MIN_FORCE)
    return np.column_stack([d[:, 0], dA[:, 0], dB[:, 0], d[:, 1], d[:, 2], lever_len])


def features(F, cfg: Configuration) -> Features:
    """All features of F^_ext at configuration ``cfg`` (the estimated pose)."""
    c = cfg.x[:2]
    return Features(
        F=np.asarray(F, dtype=float).copy(),
        d=line_distance(F, cfg.C - c),
        d_base=line_distance(F, cfg.A - c),
        d_elbow=line_distance(F, cfg.B - c),
    )


@numba.njit(cache=True)
def _point_distance(lx, ly, nx, ny, px, py):
    return abs((px - lx) * ny - (py - ly) * nx)


@numba.njit(cache=True)
def _feature_row(F, x, A, psi, beta, l1, l2, r, sign):
    """F^_ext, d, d_A, d_B (12,) at pose x: the IK of :meth:`Kinematics.inverse` per chain."""
    out = np.empty(12)
    fx, fy, mz = F[0], F[1], F[2]
    out[0], out[1], out[2] = fx, fy, mz
    n2 = fx * fx + fy * fy
    if n2 < MIN_FORCE * MIN_FORCE:
        lx, ly = 0.0, 0.0
    else:
        lx, ly = mz * fy / n2, -mz * fx / n2
    n = math.hypot(fx, fy)
    nx, ny = (fx / n, fy / n) if n >= MIN_FORCE else (0.0, 0.0)
    for i in range(3):
        Cx = x[0] + r * math.cos(x[2] + beta[i])
        Cy = x[1] + r * math.sin(x[2] + beta[i])
        dx, dy = Cx - A[i, 0], Cy - A[i, 1]
        cos_qp = (dx * dx + dy * dy - l1[i] ** 2 - l2[i] ** 2) / (2.0 * l1[i] * l2[i])
        if abs(cos_qp) > 1.0:
            out[:] = np.nan
            return out
        qp = sign * math.acos(cos_qp)
        phi1 = math.atan2(dy, dx) - math.atan2(l2[i] * math.sin(qp), l1[i] + l2[i] * math.cos(qp))
        Bx, By = A[i, 0] + l1[i] * math.cos(phi1), A[i, 1] + l1[i] * math.sin(phi1)
        out[3 + i] = _point_distance(lx, ly, nx, ny, Cx - x[0], Cy - x[1])
        out[6 + i] = _point_distance(lx, ly, nx, ny, A[i, 0] - x[0], A[i, 1] - x[1])
        out[9 + i] = _point_distance(lx, ly, nx, ny, Bx - x[0], By - x[1])
    return out


class FastFeatures:
    """:func:`features` of F^_ext at an estimated pose in one compiled call (the 1 kHz path).

    ``row(F, x)`` returns F^_ext, d, d_A, d_B (12,) as :func:`features` at
    ``kin.inverse(x)``; NaN if a chain cannot reach the pose.
    """

    def __init__(self, kin: Kinematics):
        self._args = (
            np.ascontiguousarray(kin.A, dtype=float),
            np.asarray(kin.psi, dtype=float),
            np.asarray(kin.beta, dtype=float),
            np.asarray(kin.l1, dtype=float),
            np.asarray(kin.l2, dtype=float),
            float(kin.r),
            float(kin.sign),
        )

    def row(self, F, x) -> np.ndarray:
        """The 12 features (N, N, N m, then m)."""
        return _feature_row(np.asarray(F, dtype=float), np.asarray(x, dtype=float), *self._args)


@numba.njit(cache=True)
def ours_row(X):
    """:func:`ours_features` of one row (12,) -> (6,)."""
    order = np.argsort(X[3:6])
    out = np.empty(6)
    out[0] = X[3 + order[0]]
    out[1] = X[6 + order[0]]
    out[2] = X[9 + order[0]]
    out[3] = X[3 + order[1]]
    out[4] = X[3 + order[2]]
    out[5] = abs(X[2]) / max(math.hypot(X[0], X[1]), MIN_FORCE)
    return out


FAST_NAMES = (
    "d_near", "dA_near", "dB_near", "nu_near", "nw_near", "d_mid", "d_far",
    "lever", "f", "m", "cos_vf", "v",
)  # fmt: skip


@numba.njit(cache=True)
def _fast_row(F, x, xd, A, psi, beta, l1, l2, r, sign):
    """Features of the detection residual F^_fast (3,) at pose x with twist xd (12,).

    The chains sorted by the LoA's distance to their coupling joint C_i; for the nearest:
    d, d_A, d_B and the signed cosines n_f . u and n_f . w of the force direction with
    u = (C - A)/|C - A| (a clamping's line) and w = (C - B)/|C - B| (link 2, a link-1
    collision's line); d of the other two; the lever |m|/|f|, |f|, |m|; the cosine of the
    platform velocity with f and the speed |v_t|. NaN if a chain cannot reach the pose.
    """
    out = np.empty(12)
    fx, fy, mz = F[0], F[1], F[2]
    n = math.hypot(fx, fy)
    if n < MIN_FORCE:
        lx, ly, nx, ny = 0.0, 0.0, 0.0, 0.0
    else:
        lx, ly = mz * fy / (n * n), -mz * fx / (n * n)
        nx, ny = fx / n, fy / n
    per = np.empty((3, 5))
    for i in range(3):
        Cx = x[0] + r * math.cos(x[2] + beta[i])
        Cy = x[1] + r * math.sin(x[2] + beta[i])
        dx, dy = Cx - A[i, 0], Cy - A[i, 1]
        cos_qp = (dx * dx + dy * dy - l1[i] ** 2 - l2[i] ** 2) / (2.0 * l1[i] * l2[i])
        if abs(cos_qp) > 1.0:
            out[:] = np.nan
            return out
        qp = sign * math.acos(cos_qp)
        phi1 = math.atan2(dy, dx) - math.atan2(l2[i] * math.sin(qp), l1[i] + l2[i] * math.cos(qp))
        Bx, By = A[i, 0] + l1[i] * math.cos(phi1), A[i, 1] + l1[i] * math.sin(phi1)
        per[i, 0] = _point_distance(lx, ly, nx, ny, Cx - x[0], Cy - x[1])
        per[i, 1] = _point_distance(lx, ly, nx, ny, A[i, 0] - x[0], A[i, 1] - x[1])
        per[i, 2] = _point_distance(lx, ly, nx, ny, Bx - x[0], By - x[1])
        la = math.hypot(dx, dy)
        per[i, 3] = (nx * dx + ny * dy) / la
        wx, wy = Cx - Bx, Cy - By
        lw = math.hypot(wx, wy)
        per[i, 4] = (nx * wx + ny * wy) / lw
    order = np.argsort(per[:, 0])
    for j in range(5):
        out[j] = per[order[0], j]
    out[5] = per[order[1], 0]
    out[6] = per[order[2], 0]
    out[7] = abs(mz) / max(n, MIN_FORCE)
    out[8] = n
    out[9] = abs(mz)
    v = math.hypot(xd[0], xd[1])
    out[10] = (xd[0] * nx + xd[1] * ny) / v if v > 1e-9 else 0.0
    out[11] = v
    return out


class FastResidualFeatures(FastFeatures):
    """:func:`_fast_row` with this robot's kinematics: ``row(F_fast, x, xd)`` (12,)."""

    def row(self, F, x, xd) -> np.ndarray:  # type: ignore[override]
        """The 12 features of :data:`FAST_NAMES` (m, 1, m, N, N m, 1, m/s)."""
        return _fast_row(
            np.asarray(F, dtype=float),
            np.asarray(x, dtype=float),
            np.asarray(xd, dtype=float),
            *self._args,
        )
