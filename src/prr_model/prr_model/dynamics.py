"""Operational-space dynamics by the subsystem method (paper section II-B, eq. 4).

    M_x xdd + c_x + g_x + F_fr,x = F_m + F_ext,     c_x = C_x xdot,
    tau_a = J_x,qa^T F_m.

Each chain is a serial two-link arm in (qa_i, qp_i) with the coupling joint massless;
the platform is a rigid body with its centre of mass at the platform centre. The chain
dynamics are projected into platform coordinates through the chain Jacobians
J_i = d(qa_i, qp_i)/dx, so that Mdot_x = C_x + C_x^T holds exactly.
Units: forces N, moments N m, x in (m, m, rad), all vectors in the world frame with
moments about the platform centre (frame ``platform_aligned``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from prr_model.kinematics import Configuration, Kinematics, cross2, perp
from prr_model.params import RobotParams

COULOMB_EPS = 0.01  # rad/s: sgn(qdot) ~ tanh(qdot / COULOMB_EPS) in the friction model


@dataclasses.dataclass
class OperationalTerms:
    """Dynamics terms of eq. 4 at one state, with the kinematics they came from."""

    cfg: Configuration
    xd: np.ndarray  # platform twist (3,)
    qd: np.ndarray  # chain joint rates (3, 2): (qa_dot, qp_dot)
    J: np.ndarray  # chain Jacobians (3, 2, 3)
    Jdot: np.ndarray  # their time derivatives (3, 2, 3)
    M: np.ndarray  # M_x (3, 3)
    C: np.ndarray  # C_x (3, 3)
    g: np.ndarray  # g_x (3,)
    friction: np.ndarray  # F_fr,x (3,)

    @property
    def c(self) -> np.ndarray:
        """c_x = C_x xdot (3,)."""
        return self.C @ self.xd

    @property
    def J_qax(self) -> np.ndarray:
        """J_qa,x (3, 3)."""
        return self.J[:, 0, :]

    @property
    def J_xqa(self) -> np.ndarray:
        """J_x,qa (3, 3)."""
        return np.linalg.inv(self.J[:, 0, :])

    def torques(self, F_m) -> np.ndarray:
        """Active joint torques tau_a = J_x,qa^T F_m (N m)."""
        return np.linalg.solve(self.J_qax.T, np.asarray(F_m, dtype=float))

    def wrench(self, tau_a) -> np.ndarray:
        """F_m = J_qa,x^T tau_a (platform wrench of the active torques)."""
        return self.J_qax.T @ np.asarray(tau_a, dtype=float)


class Dynamics:
    """Rigid-body model of eq. 4 built from :class:`RobotParams`.

    ``coulomb_eps`` (rad/s) smooths sgn(qdot) as tanh(qdot / eps) for Coulomb friction.
    Friction and gravity can be switched off to compare with a friction-free plant.
    """

    def __init__(
        self,
        params: RobotParams,
        kinematics: Kinematics | None = None,
        coulomb_eps: float = COULOMB_EPS,
        friction: bool = True,
    ):
        self.params = params
        self.kin = kinematics or Kinematics(params)
        self.coulomb_eps = float(coulomb_eps)
        self.with_friction = bool(friction)
        p = params
        self.m1, self.m2, self.lc1, self.lc2 = p.m1, p.m2, p.lc1, p.lc2
        self.I1, self.I2 = p.I1, p.I2
        self.MP = np.diag([p.platform_mass, p.platform_mass, p.Ip])
        self.l1 = self.kin.l1
        self.fv = np.array([[c.active_viscous, c.elbow_viscous] for c in p.chains])
        self.fc = np.array([[c.active_coulomb, c.elbow_coulomb] for c in p.chains])
        self.g_plane = np.asarray(p.gravity, dtype=float)[:2]

    def chain_mass(self, qp: np.ndarray) -> np.ndarray:
        """Joint-space inertia of the three serial arms (3, 2, 2) in (qa, qp)."""
        c2 = np.cos(qp)
        m2, l1, lc2 = self.m2, self.l1, self.lc2
        M = np.empty((3, 2, 2))
        M[:, 0, 0] = (
            self.I1 + self.m1 * self.lc1**2 + self.I2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2)
        )
        M[:, 0, 1] = M[:, 1, 0] = self.I2 + m2 * (lc2**2 + l1 * lc2 * c2)
        M[:, 1, 1] = self.I2 + m2 * lc2**2
        return M

    def chain_coriolis(self, qp: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Christoffel-consistent Coriolis matrices (3, 2, 2): Mdot = C + C^T."""
        h = -self.m2 * self.l1 * self.lc2 * np.sin(qp)
        C = np.zeros((3, 2, 2))
        C[:, 0, 0] = h * qd[:, 1]
        C[:, 0, 1] = h * (qd[:, 0] + qd[:, 1])
        C[:, 1, 0] = -h * qd[:, 0]
        return C

    def chain_friction(self, qd: np.ndarray) -> np.ndarray:
        """Viscous + Coulomb joint friction (3, 2) in N m."""
        if not self.with_friction:
            return np.zeros_like(qd)
        return self.fv * qd + self.fc * np.tanh(qd / self.coulomb_eps)

    def chain_gravity(self, cfg: Configuration) -> np.ndarray:
        """Generalised gravity forces (3, 2) of the arms for the in-plane gravity."""
        if not np.any(self.g_plane):
            return np.zeros((3, 2))
        phi1 = self.kin.psi + cfg.qa
        phi2 = phi1 + cfg.qp
        p1 = cfg.A + self.lc1 * np.stack([np.cos(phi1), np.sin(phi1)], axis=1)
        p2 = cfg.B + self.lc2 * np.stack([np.cos(phi2), np.sin(phi2)], axis=1)
        g = self.g_plane
        ga = -(self.m1 * perp(p1 - cfg.A) @ g + self.m2 * perp(p2 - cfg.A) @ g)
        gp = -(self.m2 * perp(p2 - cfg.B) @ g)
        return np.stack([ga, gp], axis=1)

    def chain_jacobian_dot(self, cfg: Configuration, J: np.ndarray, xd: np.ndarray) -> np.ndarray:
        """Time derivative of the chain Jacobians (3, 2, 3) along xdot."""
        G = self.kin.coupling_jacobians(cfg)
        a = cfg.C - cfg.A
        b = cfg.C - cfg.B
        det = cross2(a, b)
        qd = J @ xd
        Cd = G @ xd
        Bd = perp(cfg.B - cfg.A) * qd[:, 0:1]
        ad, bd = Cd, Cd - Bd
        detd = cross2(ad, b) + cross2(a, bd)
        rho_d = perp(cfg.C - cfg.x[:2]) * xd[2]
        Gd = np.zeros((3, 2, 3))
        Gd[:, :, 2] = perp(rho_d)
        Ja = (np.einsum("ij,ijk->ik", bd, G) + np.einsum("ij,ijk->ik", b, Gd)) / det[:, None]
        Ja -= J[:, 0, :] * (detd / det)[:, None]
        Jp = -(np.einsum("ij,ijk->ik", ad, G) + np.einsum("ij,ijk->ik", a, Gd)) / det[:, None]
        Jp -= J[:, 1, :] * (detd / det)[:, None]
        return np.stack([Ja, Jp], axis=1)

    def terms(self, cfg: Configuration, xd) -> OperationalTerms:
        """All terms of eq. 4 at configuration ``cfg`` and platform twist ``xd``."""
        xd = np.asarray(xd, dtype=float)
        J = self.kin.chain_jacobians(cfg)
        Jd = self.chain_jacobian_dot(cfg, J, xd)
        qd = J @ xd
        Mi = self.chain_mass(cfg.qp)
        Ci = self.chain_coriolis(cfg.qp, qd)
        JT = np.transpose(J, (0, 2, 1))
        M = self.MP + np.einsum("iab,ibc,icd->ad", JT, Mi, J)
        C = np.einsum("iab,ibc,icd->ad", JT, Ci, J) + np.einsum("iab,ibc,icd->ad", JT, Mi, Jd)
        g = np.einsum("iab,ib->a", JT, self.chain_gravity(cfg))
        if np.any(self.g_plane):
            g = g - self.params.platform_mass * np.array([*self.g_plane, 0.0])
        fr = np.einsum("iab,ib->a", JT, self.chain_friction(qd))
        return OperationalTerms(cfg=cfg, xd=xd, qd=qd, J=J, Jdot=Jd, M=M, C=C, g=g, friction=fr)

    def at_pose(self, x, xd, check: bool = False) -> OperationalTerms:
        """Terms from a platform pose (inverse kinematics first)."""
        return self.terms(self.kin.inverse(x, check=check), xd)

    def inverse_dynamics(self, t: OperationalTerms, xdd, F_ext=None) -> np.ndarray:
        """F_m needed for acceleration xdd: M xdd + c + g + F_fr - F_ext."""
        F = t.M @ np.asarray(xdd, dtype=float) + t.c + t.g + t.friction
        if F_ext is not None:
            F = F - np.asarray(F_ext, dtype=float)
        return F

    def forward_dynamics(self, t: OperationalTerms, F_m, F_ext=None) -> np.ndarray:
        """Platform acceleration xdd from F_m (and F_ext)."""
        rhs = np.asarray(F_m, dtype=float) - t.c - t.g - t.friction
        if F_ext is not None:
            rhs = rhs + np.asarray(F_ext, dtype=float)
        return np.linalg.solve(t.M, rhs)
