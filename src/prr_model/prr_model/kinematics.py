"""Kinematics of the planar 3-RRR parallel robot (paper section II-A).

Conventions (world frame, REP 103, the robot plane is x-y):

- Platform pose ``x = (x, y, x_r)`` in m, m, rad; the platform centre is the origin of
  the body frame ``platform``.
- Chain i: active angle ``qa_i`` (rad); link 1 points along ``phi1 = psi_i + qa_i``.
  Elbow angle ``qp_i`` is measured from link 1 to link 2 (``phi2 = phi1 + qp_i``).
  Coupling angle ``qc_i = x_r - phi2``. Working mode: ``qp_i`` near +122 deg.
- Full joint vector for ``J_q,x`` is stacked per chain:
  ``q = [qa1, qp1, qc1, qa2, qp2, qc2, qa3, qp3, qc3]`` (the paper's q_1, q_2, q_3).
- A 2-D point Jacobian maps ``xdot`` to the point's planar velocity (m/s).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from prr_model.params import RobotParams

TWO_PI = 2.0 * np.pi


class WorkspaceError(ValueError):
    """A pose or joint configuration outside the robot's limits.

    Attributes: ``limit`` names the violated limit, ``value`` and ``bound`` give the
    numbers in SI units (m, rad or the dimensionless singularity measure).
    """

    def __init__(self, limit: str, value: float, bound: float, detail: str = ""):
        self.limit, self.value, self.bound = limit, float(value), float(bound)
        msg = f"workspace limit '{limit}' violated: value {value:.6g}, bound {bound:.6g}"
        super().__init__(msg + (f" ({detail})" if detail else ""))


def wrap_angle(a):
    """Wrap angles to [-pi, pi) (rad)."""
    return (np.asarray(a) + np.pi) % TWO_PI - np.pi


def perp(v: np.ndarray) -> np.ndarray:
    """Rotate planar vectors (..., 2) by +90 deg: (x, y) -> (-y, x)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def unit(angle) -> np.ndarray:
    """Unit vectors (..., 2) at the given angles (rad)."""
    angle = np.asarray(angle)
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z component of the cross product of planar vectors (..., 2)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@dataclasses.dataclass(frozen=True)
class BodyPoint:
    """A point fixed on a body of the robot.

    ``body`` is ``"platform"``, ``"link1"`` or ``"link2"``; ``chain`` is 0, 1 or 2 for the
    links (ignored for the platform). ``offset`` is in the body frame (m): for a link,
    (distance along the link from its proximal joint, distance normal to it, positive
    to the left of the link direction); for the platform, (x, y) in frame ``platform``.
    """

    body: str
    chain: int = 0
    offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        if self.body not in ("platform", "link1", "link2"):
            raise ValueError(f"BodyPoint.body must be platform, link1 or link2, got {self.body!r}")
        if self.body != "platform" and self.chain not in (0, 1, 2):
            raise ValueError(f"BodyPoint.chain must be 0, 1 or 2, got {self.chain}")


@dataclasses.dataclass
class Configuration:
    """Joint angles and the points of all chains for one platform pose (arrays of 3)."""

    x: np.ndarray  # platform pose (3,)
    qa: np.ndarray  # active angles (3,)
    qp: np.ndarray  # elbow angles (3,)
    qc: np.ndarray  # coupling angles (3,)
    A: np.ndarray  # base joints (3, 2)
    B: np.ndarray  # elbows (3, 2)
    C: np.ndarray  # coupling joints (3, 2)

    @property
    def q(self) -> np.ndarray:
        """Joint vector stacked per chain [qa_i, qp_i, qc_i] (9,)."""
        return np.stack([self.qa, self.qp, self.qc], axis=1).reshape(9)


class Kinematics:
    """Inverse, direct and differential kinematics built from :class:`RobotParams`."""

    def __init__(self, params: RobotParams):
        self.params = params
        self.A = params.bases.copy()
        self.psi = np.array([c.psi for c in params.chains])
        self.beta = np.array([c.beta for c in params.chains])
        self.l1 = np.array([c.l1 for c in params.chains])
        self.l2 = np.array([c.l2 for c in params.chains])
        self.r = params.platform_radius
        self.sign = params.elbow_sign

    # ------------------------------------------------------------------ positions
    def coupling_points(self, x) -> np.ndarray:
        """Coupling joints C_i (3, 2) in world from the platform pose x."""
        x = np.asarray(x, dtype=float)
        return x[:2] + self.r * unit(x[2] + self.beta)

    def elbow_points(self, qa) -> np.ndarray:
        """Elbows B_i (3, 2) in world from the active angles (rad)."""
        return self.A + self.l1[:, None] * unit(self.psi + np.asarray(qa, dtype=float))

    def inverse(self, x, check: bool = True) -> Configuration:
        """Analytic inverse kinematics in the working mode.

        Raises :class:`WorkspaceError` when the pose is unreachable or, with ``check``,
        outside the experiment workspace, near a singularity or in self-collision.
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (3,) or not np.all(np.isfinite(x)):
            raise ValueError(f"platform pose must be 3 finite numbers, got {x!r}")
        if check:
            self._check_pose_limits(x)
        C = self.coupling_points(x)
        d = C - self.A
        D2 = np.einsum("ij,ij->i", d, d)
        cos_qp = (D2 - self.l1**2 - self.l2**2) / (2.0 * self.l1 * self.l2)
        worst = int(np.argmax(np.abs(cos_qp)))
        if abs(cos_qp[worst]) > 1.0:
            raise WorkspaceError(
                "reach", abs(cos_qp[worst]), 1.0, f"chain {worst + 1} cannot reach the pose"
            )
        qp = self.sign * np.arccos(cos_qp)
        phi1 = np.arctan2(d[:, 1], d[:, 0]) - np.arctan2(
            self.l2 * np.sin(qp), self.l1 + self.l2 * np.cos(qp)
        )
        qa = wrap_angle(phi1 - self.psi)
        qc = wrap_angle(x[2] - (self.psi + qa + qp))
        cfg = Configuration(x=x.copy(), qa=qa, qp=qp, qc=qc, A=self.A, B=self.elbow_points(qa), C=C)
        if check:
            self.check_configuration(cfg)
        return cfg

    def configuration(self, x, qa, qp) -> Configuration:
        """A configuration from consistent pose and joint angles (no solving)."""
        x = np.asarray(x, dtype=float)
        qa, qp = np.asarray(qa, dtype=float), np.asarray(qp, dtype=float)
        qc = wrap_angle(x[2] - (self.psi + qa + qp))
        return Configuration(
            x=x, qa=qa, qp=qp, qc=qc, A=self.A, B=self.elbow_points(qa), C=self.coupling_points(x)
        )

    def forward(
        self,
        qa,
        qp=None,
        x0=None,
        tol: float = 1e-13,
        max_iter: int = 30,
        check: bool = False,
    ) -> np.ndarray:
        """Direct kinematics: platform pose from the active angles (rad).

        The start value comes from the measured elbow angles ``qp`` (serial forward
        kinematics of each chain, then a least-squares platform fit), or ``x0``; the
        reduced constraints |C_i(x) - B_i(qa)|^2 = l2^2 are then solved by
        Newton-Raphson with the precise active encoders. Raises ``ValueError`` on
        non-finite input and :class:`WorkspaceError` if Newton-Raphson fails or lands
        in another assembly mode than the measured elbows say.
        """
        qa = np.asarray(qa, dtype=float)
        if qa.shape != (3,) or not np.all(np.isfinite(qa)):
            raise ValueError(f"active angles must be 3 finite numbers, got {qa!r}")
        if qp is not None:
            qp = np.asarray(qp, dtype=float)
            if qp.shape != (3,) or not np.all(np.isfinite(qp)):
                raise ValueError(f"elbow angles must be 3 finite numbers, got {qp!r}")
            x = self.pose_from_chains(qa, qp)
        elif x0 is not None:
            x = np.array(x0, dtype=float)
        else:
            x = self.params.home_pose.astype(float).copy()
        B = self.elbow_points(qa)
        l2sq = self.l2**2
        for _ in range(max_iter):
            C = self.coupling_points(x)
            u = C - B
            res = np.einsum("ij,ij->i", u, u) - l2sq
            rho = C - x[:2]
            jac = 2.0 * np.column_stack([u[:, 0], u[:, 1], cross2(rho, u)])
            try:
                dx = np.linalg.solve(jac, -res)
            except np.linalg.LinAlgError as exc:
                raise WorkspaceError("type2_singularity", 0.0, self.params.min_type2) from exc
            x = x + dx
            if np.max(np.abs(dx)) < tol:
                break
        else:
            raise WorkspaceError("direct_kinematics_convergence", float(np.max(np.abs(res))), tol)
        cfg = self.inverse(x, check=check)
        if np.max(np.abs(wrap_angle(cfg.qa - qa))) > 1e-6:
            raise WorkspaceError(
                "assembly_mode",
                float(np.max(np.abs(wrap_angle(cfg.qa - qa)))),
                1e-6,
                "Newton-Raphson converged to a pose outside the working mode",
            )
        if qp is not None and np.max(np.abs(wrap_angle(cfg.qp - qp))) > np.deg2rad(5.0):
            raise WorkspaceError(
                "assembly_mode",
                float(np.max(np.abs(wrap_angle(cfg.qp - qp)))),
                np.deg2rad(5.0),
                "measured elbow angles disagree with the direct kinematics",
            )
        return x

    def pose_from_chains(self, qa, qp) -> np.ndarray:
        """Platform pose fitted to the coupling points of the three serial chains."""
        phi2 = self.psi + np.asarray(qa) + np.asarray(qp)
        C = self.elbow_points(qa) + self.l2[:, None] * unit(phi2)
        c = C.mean(axis=0)
        d = C - c
        e = unit(self.beta)
        yaw = np.arctan2(np.sum(cross2(e, d)), np.sum(np.einsum("ij,ij->i", e, d)))
        t = np.mean(C - self.r * unit(yaw + self.beta), axis=0)
        return np.array([t[0], t[1], yaw])

    # ------------------------------------------------------------------ Jacobians
    def chain_jacobians(self, cfg: Configuration) -> np.ndarray:
        """Per-chain Jacobians (3, 2, 3): rows d(qa_i, qp_i)/dx."""
        a = cfg.C - cfg.A
        b = cfg.C - cfg.B
        det = cross2(a, b)
        G = self.coupling_jacobians(cfg)
        Ja = np.einsum("ij,ijk->ik", b, G) / det[:, None]
        Jp = -np.einsum("ij,ijk->ik", a, G) / det[:, None]
        return np.stack([Ja, Jp], axis=1)

    def coupling_jacobians(self, cfg: Configuration) -> np.ndarray:
        """G_i (3, 2, 3): velocity of coupling joint i from xdot."""
        rho = cfg.C - cfg.x[:2]
        G = np.zeros((3, 2, 3))
        G[:, 0, 0] = 1.0
        G[:, 1, 1] = 1.0
        G[:, :, 2] = perp(rho)
        return G

    def jacobian_qx(self, cfg: Configuration) -> np.ndarray:
        """J_q,x (9, 3), eq. 1: qdot = J_q,x xdot, q stacked per chain (qa, qp, qc)."""
        Jc = self.chain_jacobians(cfg)
        J = np.zeros((3, 3, 3))
        J[:, :2, :] = Jc
        J[:, 2, :] = -Jc[:, 0, :] - Jc[:, 1, :]
        J[:, 2, 2] += 1.0
        return J.reshape(9, 3)

    def jacobian_qax(self, cfg: Configuration) -> np.ndarray:
        """J_qa,x (3, 3): qa_dot = J_qa,x xdot (the inverse differential kinematics)."""
        return self.chain_jacobians(cfg)[:, 0, :]

    def jacobian_xqa(self, cfg: Configuration) -> np.ndarray:
        """J_x,qa (3, 3), eq. 2: xdot = J_x,qa qa_dot."""
        return np.linalg.inv(self.jacobian_qax(cfg))

    def point_position(self, cfg: Configuration, point: BodyPoint) -> np.ndarray:
        """World position (2,) of a point fixed on a body (m)."""
        o = np.asarray(point.offset, dtype=float)
        if point.body == "platform":
            return cfg.x[:2] + _rot(cfg.x[2]) @ o
        i = point.chain
        if point.body == "link1":
            return cfg.A[i] + _rot(self.psi[i] + cfg.qa[i]) @ o
        return cfg.B[i] + _rot(self.psi[i] + cfg.qa[i] + cfg.qp[i]) @ o

    def point_jacobian_q(self, cfg: Configuration, point: BodyPoint) -> np.ndarray:
        """J_xC,q (2, 9): point velocity from the stacked joint rates (serial chain)."""
        p = self.point_position(cfg, point)
        J = np.zeros((2, 9))
        if point.body == "platform":
            # A platform point moves with chain 1's serial kinematics, all three joints.
            i = 0
            J[:, 3 * i] = perp(p - cfg.A[i])
            J[:, 3 * i + 1] = perp(p - cfg.B[i])
            J[:, 3 * i + 2] = perp(p - cfg.C[i])
            return J
        i = point.chain
        J[:, 3 * i] = perp(p - cfg.A[i])
        if point.body == "link2":
            J[:, 3 * i + 1] = perp(p - cfg.B[i])
        return J

    def point_jacobian_x(self, cfg: Configuration, point: BodyPoint) -> np.ndarray:
        """J_xC,x (2, 3), eq. 3: point velocity from xdot."""
        return self.point_jacobian_q(cfg, point) @ self.jacobian_qx(cfg)

    def point_jacobian_qa(self, cfg: Configuration, point: BodyPoint) -> np.ndarray:
        """J_xC,qa (2, 3), eq. 3: point velocity from the active joint rates."""
        return self.point_jacobian_x(cfg, point) @ self.jacobian_xqa(cfg)

    # ------------------------------------------------------------------ limits
    def singularity_measures(self, cfg: Configuration) -> tuple[float, float]:
        """(type I, type II) singularity measures, both 0 at the singularity.

        Type I (serial: the direct-kinematics Jacobian J_x,qa loses rank, a chain is
        stretched or folded): min_i |sin qp_i|, which is det(d delta_red / d qa)
        normalised by prod(2 l1 l2). Type II (parallel: the inverse Jacobian J_qa,x loses
        rank, the platform gains a free motion): |det N| with rows
        N_i = [u_i, (rho_i x u_i) / r], u_i the unit vector along link 2 and rho_i the
        coupling point relative to the platform centre.
        """
        t1 = float(np.min(np.abs(np.sin(cfg.qp))))
        u = (cfg.C - cfg.B) / self.l2[:, None]
        rho = cfg.C - cfg.x[:2]
        N = np.column_stack([u[:, 0], u[:, 1], cross2(rho, u) / self.r])
        return t1, float(abs(np.linalg.det(N)))

    def link_distances(self, cfg: Configuration) -> np.ndarray:
        """Centre-line distances (m) between all pairs of links of different chains."""
        segs = [(cfg.A[i], cfg.B[i]) for i in range(3)] + [(cfg.B[i], cfg.C[i]) for i in range(3)]
        out = []
        for m in range(6):
            for n in range(m + 1, 6):
                if m % 3 == n % 3:
                    continue  # same chain: links share the elbow
                out.append(segment_distance(*segs[m], *segs[n]))
        return np.array(out)

    def _check_pose_limits(self, x: np.ndarray) -> None:
        p = self.params
        t = float(np.hypot(x[0], x[1]))
        if t > p.max_translation:
            raise WorkspaceError("max_translation", t, p.max_translation, "|x_t| in m")
        if abs(x[2]) > p.max_rotation:
            raise WorkspaceError("max_rotation", abs(x[2]), p.max_rotation, "|x_r| in rad")

    def check_configuration(self, cfg: Configuration) -> None:
        """Raise :class:`WorkspaceError` naming the first violated limit."""
        p = self.params
        lo = int(np.argmin(cfg.qa))
        if cfg.qa[lo] < p.active_min:
            raise WorkspaceError("active_min", cfg.qa[lo], p.active_min, f"chain {lo + 1}, rad")
        hi = int(np.argmax(cfg.qa))
        if cfg.qa[hi] > p.active_max:
            raise WorkspaceError("active_max", cfg.qa[hi], p.active_max, f"chain {hi + 1}, rad")
        t1, t2 = self.singularity_measures(cfg)
        if t1 < p.min_type1:
            raise WorkspaceError("type1_singularity", t1, p.min_type1, "min |sin qp|")
        if t2 < p.min_type2:
            raise WorkspaceError("type2_singularity", t2, p.min_type2, "|det N|")
        d = float(np.min(self.link_distances(cfg)))
        if d < p.min_link_distance:
            raise WorkspaceError("self_collision", d, p.min_link_distance, "link distance, m")

    def in_workspace(self, x) -> bool:
        """True when :meth:`inverse` with checks accepts the pose."""
        try:
            self.inverse(x, check=True)
        except WorkspaceError:
            return False
        return True

    def random_poses(self, n: int, rng: np.random.Generator, margin: float = 1.0) -> np.ndarray:
        """n random poses (n, 3) of the experiment workspace, drawn by rejection."""
        p = self.params
        out = []
        while len(out) < n:
            rad = p.max_translation * margin * np.sqrt(rng.uniform())
            ang = rng.uniform(-np.pi, np.pi)
            x = np.array(
                [rad * np.cos(ang), rad * np.sin(ang), rng.uniform(-1, 1) * p.max_rotation * margin]
            )
            if self.in_workspace(x):
                out.append(x)
        return np.array(out)


def _rot(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def point_segment_distance(p, a, b) -> float:
    """Distance (m) from point p to segment ab (planar)."""
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-300), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def segment_distance(a, b, c, d) -> float:
    """Minimum distance (m) between planar segments ab and cd (0 if they cross)."""
    d1, d2 = cross2(b - a, c - a), cross2(b - a, d - a)
    d3, d4 = cross2(d - c, a - c), cross2(d - c, b - c)
    if d1 * d2 < 0 and d3 * d4 < 0:
        return 0.0
    return min(
        point_segment_distance(a, c, d),
        point_segment_distance(b, c, d),
        point_segment_distance(c, a, b),
        point_segment_distance(d, a, b),
    )
