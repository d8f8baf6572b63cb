"""The per-sample model evaluation, compiled with numba, for the 1 kHz loop.

Numpy's per-call overhead dominates on 3-vectors, so the hot path (direct kinematics by
Newton-Raphson, chain Jacobians and their derivatives, M_x, C_x, g_x, F_fr,x) is written
as scalar loops and compiled by numba (``bench/cores.py`` times both;
``NUMBA_DISABLE_JIT=1`` runs the same code in CPython). The compiled code is
cached next to this module. :mod:`prr_model.kinematics` and :mod:`prr_model.dynamics` are
the reference implementation; the tests hold this module to them to 1e-12.
Same conventions and units as those modules.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from prr_model.dynamics import COULOMB_EPS
from prr_model.kinematics import WorkspaceError
from prr_model.params import RobotParams

TWO_PI = 2.0 * math.pi


@dataclasses.dataclass
class ModelState:
    """Model quantities of one sample (numpy arrays, SI units)."""

    x: np.ndarray  # platform pose (3,)
    xd: np.ndarray  # platform twist (3,)
    qp: np.ndarray  # elbow angles (3,) from the pose
    J: np.ndarray  # chain Jacobians (3, 2, 3): rows d(qa_i, qp_i)/dx
    M: np.ndarray  # M_x (3, 3)
    C: np.ndarray  # C_x (3, 3)
    g: np.ndarray  # g_x (3,)
    friction: np.ndarray  # F_fr,x (3,)

    @property
    def J_qax(self) -> np.ndarray:
        """J_qa,x (3, 3)."""
        return self.J[:, 0, :]

    @property
    def c(self) -> np.ndarray:
        """c_x = C_x xdot."""
        return self.C @ self.xd

    def torques(self, F_m) -> np.ndarray:
        """tau_a = J_x,qa^T F_m (N m)."""
        return np.asarray(solve3(self.J[:, 0, :].T.tolist(), list(F_m)))

    def wrench(self, tau_a) -> np.ndarray:
        """F_m = J_qa,x^T tau_a."""
        return self.J[:, 0, :].T @ np.asarray(tau_a, dtype=float)


def solve3(A, b):
    """Solve a 3x3 system (lists) by Cramer's rule; raises ZeroDivisionError if singular."""
    (a, b_, c), (d, e, f), (g, h, i) = A
    co0, co1, co2 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * co0 + b_ * co1 + c * co2
    if det == 0.0:
        raise ZeroDivisionError("singular 3x3 system")
    inv = 1.0 / det
    r0, r1, r2 = b
    return [
        (co0 * r0 + (c * h - b_ * i) * r1 + (b_ * f - c * e) * r2) * inv,
        (co1 * r0 + (a * i - c * g) * r1 + (c * d - a * f) * r2) * inv,
        (co2 * r0 + (b_ * g - a * h) * r1 + (a * e - b_ * d) * r2) * inv,
    ]


# chain constants, one row per chain (columns below); scalars r, k3, m_p, I_p, eps
_AX, _AY, _PSI, _BETA, _L1, _L2, _FVA, _FCA, _FVP, _FCP, _K1, _K2 = range(12)
_OK, _SINGULAR, _NO_CONVERGENCE, _ASSEMBLY_MODE, _SINGULAR_JACOBIAN = range(5)


@numba.njit(cache=True)
def solve3_scalars(a, b_, c, d, e, f, g, h, i, r0, r1, r2):
    """Cramer's rule on scalars; ok = False if singular."""
    co0, co1, co2 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * co0 + b_ * co1 + c * co2
    if det == 0.0:
        return False, 0.0, 0.0, 0.0
    inv = 1.0 / det
    return (
        True,
        (co0 * r0 + (c * h - b_ * i) * r1 + (b_ * f - c * e) * r2) * inv,
        (co1 * r0 + (a * i - c * g) * r1 + (c * d - a * f) * r2) * inv,
        (co2 * r0 + (b_ * g - a * h) * r1 + (a * e - b_ * d) * r2) * inv,
    )


@numba.njit(cache=True)
def _forward(qa, x0, ch, r, tol, max_iter):
    """Newton-Raphson DK: (code, residual, X, Y, R)."""
    X, Y, R = x0[0], x0[1], x0[2]
    Bx, By = np.empty(3), np.empty(3)
    for i in range(3):
        phi = ch[i, _PSI] + qa[i]
        Bx[i] = ch[i, _AX] + ch[i, _L1] * math.cos(phi)
        By[i] = ch[i, _AY] + ch[i, _L1] * math.sin(phi)
    J = np.empty((3, 3))
    res = np.empty(3)
    for _ in range(max_iter):
        for i in range(3):
            rx, ry = r * math.cos(R + ch[i, _BETA]), r * math.sin(R + ch[i, _BETA])
            ux, uy = X + rx - Bx[i], Y + ry - By[i]
            res[i] = -(ux * ux + uy * uy - ch[i, _L2] ** 2)
            J[i, 0], J[i, 1], J[i, 2] = 2.0 * ux, 2.0 * uy, 2.0 * (rx * uy - ry * ux)
        ok, d0, d1, d2 = solve3_scalars(
            J[0, 0], J[0, 1], J[0, 2], J[1, 0], J[1, 1], J[1, 2], J[2, 0], J[2, 1], J[2, 2],
            res[0], res[1], res[2],
        )  # fmt: skip
        if not ok:
            return _SINGULAR, 0.0, X, Y, R
        X, Y, R = X + d0, Y + d1, R + d2
        if max(abs(d0), abs(d1), abs(d2)) < tol:
            return _OK, 0.0, X, Y, R
    return _NO_CONVERGENCE, max(abs(res[0]), abs(res[1]), abs(res[2])), X, Y, R


@numba.njit(cache=True)
def _evaluate(qa, qad, x0, qpm, check_mode, mode_tol, ch, sc, tol, max_iter):
    """All model terms: (code, value, chain, x, xd, qp, J, M, C, fr)."""
    r, k3, mp, Ip, eps = sc[0], sc[1], sc[2], sc[3], sc[4]
    x = np.empty(3)
    xd = np.zeros(3)
    qp = np.empty(3)
    J = np.empty((3, 2, 3))
    M = np.zeros((3, 3))
    Cm = np.zeros((3, 3))
    fr = np.zeros(3)
    code, value, X, Y, R = _forward(qa, x0, ch, r, tol, max_iter)
    x[0], x[1], x[2] = X, Y, R
    if code != _OK:
        return code, value, -1, x, xd, qp, J, M, Cm, fr
    geo = np.empty((3, 11))
    for i in range(3):
        phi = ch[i, _PSI] + qa[i]
        c1, s1 = math.cos(phi), math.sin(phi)
        Bx, By = ch[i, _AX] + ch[i, _L1] * c1, ch[i, _AY] + ch[i, _L1] * s1
        rx, ry = r * math.cos(R + ch[i, _BETA]), r * math.sin(R + ch[i, _BETA])
        Cx, Cy = X + rx, Y + ry
        ax, ay = Cx - ch[i, _AX], Cy - ch[i, _AY]
        bx, by = Cx - Bx, Cy - By
        det = ax * by - ay * bx
        if det == 0.0:
            return _SINGULAR_JACOBIAN, 0.0, i, x, xd, qp, J, M, Cm, fr
        J[i, 0, 0], J[i, 0, 1], J[i, 0, 2] = bx / det, by / det, (rx * by - ry * bx) / det
        J[i, 1, 0], J[i, 1, 1] = -ax / det, -ay / det
        J[i, 1, 2] = -(rx * ay - ry * ax) / det
        g = geo[i]
        g[0], g[1], g[2], g[3], g[4], g[5] = c1, s1, Bx - ch[i, _AX], By - ch[i, _AY], rx, ry
        g[6], g[7], g[8], g[9], g[10] = ax, ay, bx, by, det
    ok, vx, vy, w = solve3_scalars(
        J[0, 0, 0], J[0, 0, 1], J[0, 0, 2], J[1, 0, 0], J[1, 0, 1], J[1, 0, 2],
        J[2, 0, 0], J[2, 0, 1], J[2, 0, 2], qad[0], qad[1], qad[2],
    )  # fmt: skip
    if not ok:
        return _SINGULAR_JACOBIAN, 0.0, -1, x, xd, qp, J, M, Cm, fr
    xd[0], xd[1], xd[2] = vx, vy, w
    M[0, 0], M[1, 1], M[2, 2] = mp, mp, Ip
    jad = np.empty(3)
    jpd = np.empty(3)
    for i in range(3):
        c1, s1, BAx, BAy, rx, ry, ax, ay, bx, by, det = (
            geo[i, 0], geo[i, 1], geo[i, 2], geo[i, 3], geo[i, 4], geo[i, 5],
            geo[i, 6], geo[i, 7], geo[i, 8], geo[i, 9], geo[i, 10],
        )  # fmt: skip
        ja, jp = J[i, 0], J[i, 1]
        qda = ja[0] * vx + ja[1] * vy + ja[2] * w
        qdp = jp[0] * vx + jp[1] * vy + jp[2] * w
        nb = math.hypot(bx, by)
        cq, sq = (c1 * bx + s1 * by) / nb, (c1 * by - s1 * bx) / nb
        qp[i] = math.atan2(sq, cq)
        # Jacobian derivative along xdot
        Cdx, Cdy = vx - ry * w, vy + rx * w
        bdx, bdy = Cdx + BAy * qda, Cdy - BAx * qda
        detd = Cdx * by - Cdy * bx + ax * bdy - ay * bdx
        rdx, rdy = -ry * w, rx * w
        jad[0] = (bdx - ja[0] * detd) / det
        jad[1] = (bdy - ja[1] * detd) / det
        jad[2] = (rx * bdy - ry * bdx + rdx * by - rdy * bx - ja[2] * detd) / det
        jpd[0] = (-Cdx - jp[0] * detd) / det
        jpd[1] = (-Cdy - jp[1] * detd) / det
        jpd[2] = (-(rx * Cdy - ry * Cdx + rdx * ay - rdy * ax) - jp[2] * detd) / det
        k2c = ch[i, _K2] * cq
        m11, m12, m22 = ch[i, _K1] + 2.0 * k2c, k3 + k2c, k3
        h = -ch[i, _K2] * sq
        c11, c12, c21 = h * qdp, h * (qda + qdp), -h * qda
        fa = ch[i, _FVA] * qda + ch[i, _FCA] * math.tanh(qda / eps)
        fp = ch[i, _FVP] * qdp + ch[i, _FCP] * math.tanh(qdp / eps)
        for a in range(3):
            MJa = m11 * ja[a] + m12 * jp[a]
            MJp = m12 * ja[a] + m22 * jp[a]
            CJa = c11 * ja[a] + c12 * jp[a] + m11 * jad[a] + m12 * jpd[a]
            CJp = c21 * ja[a] + m12 * jad[a] + m22 * jpd[a]
            for b in range(3):
                M[b, a] += ja[b] * MJa + jp[b] * MJp
                Cm[b, a] += ja[b] * CJa + jp[b] * CJp
            fr[a] += ja[a] * fa + jp[a] * fp
    if check_mode:
        for i in range(3):
            dev = abs((qp[i] - qpm[i] + math.pi) % TWO_PI - math.pi)
            if dev > mode_tol:
                return _ASSEMBLY_MODE, dev, i, x, xd, qp, J, M, Cm, fr
    return _OK, 0.0, -1, x, xd, qp, J, M, Cm, fr


class FastModel:
    """Direct kinematics + operational-space dynamics of one sample, compiled."""

    def __init__(
        self, params: RobotParams, coulomb_eps: float = COULOMB_EPS, friction: bool = True
    ):
        p = params
        self.params = p
        I1, I2 = p.I1, p.I2
        rows = []
        for c in p.chains:
            rows.append(
                [
                    float(c.base[0]),
                    float(c.base[1]),
                    c.psi,
                    c.beta,
                    c.l1,
                    c.l2,
                    c.active_viscous if friction else 0.0,
                    c.active_coulomb if friction else 0.0,
                    c.elbow_viscous if friction else 0.0,
                    c.elbow_coulomb if friction else 0.0,
                    I1 + p.m1 * p.lc1**2 + I2 + p.m2 * (c.l1**2 + p.lc2**2),
                    p.m2 * c.l1 * p.lc2,
                ]
            )
        self._ch = np.array(rows, dtype=float)
        self.eps = float(coulomb_eps)
        self._sc = np.array(
            [p.platform_radius, I2 + p.m2 * p.lc2**2, p.platform_mass, p.Ip, self.eps]
        )
        self.g_plane = np.asarray(p.gravity, dtype=float)[:2]
        if np.any(self.g_plane):
            from prr_model.dynamics import Dynamics  # rare: in-plane gravity goes the reference way

            self._ref = Dynamics(p, coulomb_eps=coulomb_eps, friction=friction)
        else:
            self._ref = None
        self._none = np.zeros(3)

    def forward(self, qa, x0, tol: float = 1e-13, max_iter: int = 30) -> list[float]:
        """Direct kinematics from active angles by Newton-Raphson from pose ``x0``."""
        code, value, X, Y, R = _forward(
            np.asarray(qa, dtype=float), np.asarray(x0, dtype=float), self._ch,
            self._sc[0], tol, max_iter,
        )  # fmt: skip
        self._raise(code, value, -1, tol)
        return [X, Y, R]

    def _raise(
        self, code: int, value: float, chain: int, tol: float = 1e-13, mode_tol: float = 0.0
    ) -> None:
        """The exception of a kernel's status code (nothing for OK)."""
        if code == _OK:
            return
        if code == _SINGULAR:
            raise WorkspaceError("type2_singularity", 0.0, self.params.min_type2)
        if code == _NO_CONVERGENCE:
            raise WorkspaceError("direct_kinematics_convergence", value, tol)
        if code == _ASSEMBLY_MODE:
            raise WorkspaceError(
                "assembly_mode",
                value,
                mode_tol,
                f"chain {chain + 1}: elbow angle disagrees with the model",
            )
        raise ZeroDivisionError("singular chain Jacobian")

    def evaluate(
        self, qa, qad, x0, qp_measured=None, mode_tol: float = math.radians(5.0)
    ) -> ModelState:
        """All model terms for measured active angles/rates, DK warm-started at ``x0``.

        With ``qp_measured`` the elbow angles of the solution must agree with the
        measured ones within ``mode_tol`` (rad), else :class:`WorkspaceError`: the
        Newton-Raphson solution is in another assembly mode.
        """
        check = qp_measured is not None
        code, value, chain, x, xd, qp, J, M, C, fr = _evaluate(
            np.asarray(qa, dtype=float),
            np.asarray(qad, dtype=float),
            np.asarray(x0, dtype=float),
            np.asarray(qp_measured, dtype=float) if check else self._none,
            check,
            mode_tol,
            self._ch,
            self._sc,
            1e-13,
            30,
        )
        self._raise(code, value, chain, mode_tol=mode_tol)
        g = np.zeros(3) if self._ref is None else self._ref.at_pose(x, xd).g
        return ModelState(x=x, xd=xd, qp=qp, J=J, M=M, C=C, g=g, friction=fr)
