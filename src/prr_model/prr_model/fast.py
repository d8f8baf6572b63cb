"""The per-sample model evaluation in scalar Python, for the 1 kHz loop.

Numpy's per-call overhead dominates on 3-vectors, so the hot path (direct kinematics by
Newton-Raphson, chain Jacobians and their derivatives, M_x, C_x, g_x, F_fr,x) is written
here with floats. :mod:`prr_model.kinematics` and :mod:`prr_model.dynamics` are the
reference implementation; the tests hold this module to them to 1e-12.
Same conventions and units as those modules.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .dynamics import COULOMB_EPS
from .kinematics import WorkspaceError
from .params import RobotParams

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


class FastModel:
    """Direct kinematics + operational-space dynamics of one sample, in floats."""

    def __init__(
        self, params: RobotParams, coulomb_eps: float = COULOMB_EPS, friction: bool = True
    ):
        p = params
        self.params = p
        self.Ax = [float(c.base[0]) for c in p.chains]
        self.Ay = [float(c.base[1]) for c in p.chains]
        self.psi = [c.psi for c in p.chains]
        self.beta = [c.beta for c in p.chains]
        self.l1 = [c.l1 for c in p.chains]
        self.l2 = [c.l2 for c in p.chains]
        self.r = p.platform_radius
        self.fva = [c.active_viscous if friction else 0.0 for c in p.chains]
        self.fca = [c.active_coulomb if friction else 0.0 for c in p.chains]
        self.fvp = [c.elbow_viscous if friction else 0.0 for c in p.chains]
        self.fcp = [c.elbow_coulomb if friction else 0.0 for c in p.chains]
        self.eps = float(coulomb_eps)
        I1, I2 = p.I1, p.I2
        self.k1 = [I1 + p.m1 * p.lc1**2 + I2 + p.m2 * (l1**2 + p.lc2**2) for l1 in self.l1]
        self.k2 = [p.m2 * l1 * p.lc2 for l1 in self.l1]
        self.k3 = I2 + p.m2 * p.lc2**2
        self.mp, self.Ip = p.platform_mass, p.Ip
        self.g_plane = np.asarray(p.gravity, dtype=float)[:2]
        if np.any(self.g_plane):
            from .dynamics import Dynamics  # rare: in-plane gravity goes the reference way

            self._ref = Dynamics(p, coulomb_eps=coulomb_eps, friction=friction)
        else:
            self._ref = None

    def forward(self, qa, x0, tol: float = 1e-13, max_iter: int = 30) -> list[float]:
        """Direct kinematics from active angles by Newton-Raphson from pose ``x0``."""
        X, Y, R = float(x0[0]), float(x0[1]), float(x0[2])
        Bx, By = [], []
        for i in range(3):
            phi = self.psi[i] + qa[i]
            Bx.append(self.Ax[i] + self.l1[i] * math.cos(phi))
            By.append(self.Ay[i] + self.l1[i] * math.sin(phi))
        r = self.r
        for _ in range(max_iter):
            rows, res = [], []
            for i in range(3):
                rx, ry = r * math.cos(R + self.beta[i]), r * math.sin(R + self.beta[i])
                ux, uy = X + rx - Bx[i], Y + ry - By[i]
                res.append(-(ux * ux + uy * uy - self.l2[i] ** 2))
                rows.append([2.0 * ux, 2.0 * uy, 2.0 * (rx * uy - ry * ux)])
            try:
                dx = solve3(rows, res)
            except ZeroDivisionError as exc:
                raise WorkspaceError("type2_singularity", 0.0, self.params.min_type2) from exc
            X, Y, R = X + dx[0], Y + dx[1], R + dx[2]
            if max(abs(dx[0]), abs(dx[1]), abs(dx[2])) < tol:
                return [X, Y, R]
        raise WorkspaceError("direct_kinematics_convergence", max(abs(v) for v in res), tol)

    def evaluate(
        self, qa, qad, x0, qp_measured=None, mode_tol: float = math.radians(5.0)
    ) -> ModelState:
        """All model terms for measured active angles/rates, DK warm-started at ``x0``.

        With ``qp_measured`` the elbow angles of the solution must agree with the
        measured ones within ``mode_tol`` (rad), else :class:`WorkspaceError`: the
        Newton-Raphson solution is in another assembly mode.
        """
        qa = [float(v) for v in qa]
        qad = [float(v) for v in qad]
        X, Y, R = self.forward(qa, x0)
        r = self.r
        Ja, Jp, geo = [], [], []
        for i in range(3):
            phi = self.psi[i] + qa[i]
            c1, s1 = math.cos(phi), math.sin(phi)
            Bx, By = self.Ax[i] + self.l1[i] * c1, self.Ay[i] + self.l1[i] * s1
            rx, ry = r * math.cos(R + self.beta[i]), r * math.sin(R + self.beta[i])
            Cx, Cy = X + rx, Y + ry
            ax, ay = Cx - self.Ax[i], Cy - self.Ay[i]
            bx, by = Cx - Bx, Cy - By
            det = ax * by - ay * bx
            Ja.append([bx / det, by / det, (rx * by - ry * bx) / det])
            Jp.append([-ax / det, -ay / det, -(rx * ay - ry * ax) / det])
            geo.append((c1, s1, Bx - self.Ax[i], By - self.Ay[i], rx, ry, ax, ay, bx, by, det))
        xd = solve3(Ja, qad)
        vx, vy, w = xd
        M = [[self.mp, 0.0, 0.0], [0.0, self.mp, 0.0], [0.0, 0.0, self.Ip]]
        Cm = [[0.0] * 3 for _ in range(3)]
        fr = [0.0, 0.0, 0.0]
        qps = []
        for i in range(3):
            c1, s1, BAx, BAy, rx, ry, ax, ay, bx, by, det = geo[i]
            ja, jp = Ja[i], Jp[i]
            qda = ja[0] * vx + ja[1] * vy + ja[2] * w
            qdp = jp[0] * vx + jp[1] * vy + jp[2] * w
            nb = math.hypot(bx, by)
            cq, sq = (c1 * bx + s1 * by) / nb, (c1 * by - s1 * bx) / nb
            qps.append(math.atan2(sq, cq))
            # Jacobian derivative along xdot
            Cdx, Cdy = vx - ry * w, vy + rx * w
            bdx, bdy = Cdx + BAy * qda, Cdy - BAx * qda
            detd = Cdx * by - Cdy * bx + ax * bdy - ay * bdx
            rdx, rdy = -ry * w, rx * w
            jad = [
                (bdx - ja[0] * detd) / det,
                (bdy - ja[1] * detd) / det,
                (rx * bdy - ry * bdx + rdx * by - rdy * bx - ja[2] * detd) / det,
            ]
            jpd = [
                (-Cdx - jp[0] * detd) / det,
                (-Cdy - jp[1] * detd) / det,
                (-(rx * Cdy - ry * Cdx + rdx * ay - rdy * ax) - jp[2] * detd) / det,
            ]
            k2c = self.k2[i] * cq
            m11, m12, m22 = self.k1[i] + 2.0 * k2c, self.k3 + k2c, self.k3
            h = -self.k2[i] * sq
            c11, c12, c21 = h * qdp, h * (qda + qdp), -h * qda
            fa = self.fva[i] * qda + self.fca[i] * math.tanh(qda / self.eps)
            fp = self.fvp[i] * qdp + self.fcp[i] * math.tanh(qdp / self.eps)
            for a in range(3):
                MJa = m11 * ja[a] + m12 * jp[a]
                MJp = m12 * ja[a] + m22 * jp[a]
                CJa = c11 * ja[a] + c12 * jp[a] + m11 * jad[a] + m12 * jpd[a]
                CJp = c21 * ja[a] + m12 * jad[a] + m22 * jpd[a]
                for b in range(3):
                    M[b][a] += ja[b] * MJa + jp[b] * MJp
                    Cm[b][a] += ja[b] * CJa + jp[b] * CJp
                fr[a] += ja[a] * fa + jp[a] * fp
        if qp_measured is not None:
            for i in range(3):
                dev = abs((qps[i] - float(qp_measured[i]) + math.pi) % TWO_PI - math.pi)
                if dev > mode_tol:
                    raise WorkspaceError(
                        "assembly_mode",
                        dev,
                        mode_tol,
                        f"chain {i + 1}: elbow angle disagrees with the model",
                    )
        J = np.empty((3, 2, 3))
        J[:, 0, :] = Ja
        J[:, 1, :] = Jp
        x = np.array([X, Y, R])
        xdv = np.array(xd)
        g = np.zeros(3)
        if self._ref is not None:
            g = self._ref.at_pose(x, xdv).g
        return ModelState(
            x=x,
            xd=xdv,
            qp=np.array(qps),
            J=J,
            M=np.array(M),
            C=np.array(Cm),
            g=g,
            friction=np.array(fr),
        )
