"""Cartesian impedance control in platform coordinates (paper section II-C, eq. 6-7).

    F_m = c^_x + g^_x + M^_x xdd_d + F^_fr,x + K_d e_x + D_d de_x,   e_x = x_d - x,
    D_d = M~ D_xi K~ + K~ D_xi M~,   M^_x = M~ M~,  K_d = K~ K~   (factorisation damping),
    tau_a = J_x,qa^T F_m, clipped to the torque limit.

Modes: ``NORMAL`` (the nominal stiffness), ``REDUCED`` (a commanded lower stiffness, the
reaction's K~), ``ZERO_G`` (F_m = g^_x, plus friction compensation if enabled). Each
compensation term can be switched off. Units: N/m and N m/rad for stiffness, pose in
(m, m, rad), wrench (N, N, N m) about the platform centre in world axes.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from prr_model.dynamics import COULOMB_EPS, Dynamics
from prr_model.fast import FastModel, ModelState, solve3_scalars
from prr_model.kinematics import Kinematics
from prr_model.params import RobotParams
from prr_msgs_py.commands import MAX_STIFFNESS, Impedance, Mode


@dataclasses.dataclass
class ControlOutput:
    """The command of one sample and what it was computed from."""

    tau: np.ndarray  # active torques (3,), N m, clipped
    F_m: np.ndarray  # commanded platform wrench before clipping (3,)
    x: np.ndarray  # measured pose used
    xd: np.ndarray  # measured twist used
    mode: Mode
    saturated: bool
    terms: ModelState | None = None


@dataclasses.dataclass(frozen=True)
class Compensation:
    """Which model terms eq. 6 compensates."""

    coriolis: bool = True
    gravity: bool = True
    inertia: bool = True
    friction: bool = True


class ImpedanceController:
    """Eq. 6 with full dynamics compensation; :meth:`command` once per sample."""

    def __init__(
        self,
        params: RobotParams,
        compensation: Compensation | None = None,
        zero_g_friction: bool = False,
        coulomb_eps: float = COULOMB_EPS,
        torque_limit: float | None = None,
        max_stiffness=MAX_STIFFNESS,
    ):
        self.params = params
        self.comp = compensation or Compensation()
        self.zero_g_friction = bool(zero_g_friction)
        self.kin = Kinematics(params)
        self.model = FastModel(params, coulomb_eps=coulomb_eps, friction=True)
        self.dyn = Dynamics(params, self.kin, coulomb_eps=coulomb_eps, friction=True)
        self.torque_limit = float(params.torque_limit if torque_limit is None else torque_limit)
        if not self.torque_limit >= 0:
            raise ValueError(f"torque limit must be >= 0 N m, got {self.torque_limit}")
        self.max_stiffness = tuple(max_stiffness)
        self._x: np.ndarray | None = None

    def measured_state(self, q, qd) -> ModelState:
        """Model terms at the measured joints (pose by warm-started direct kinematics)."""
        q = np.asarray(q, dtype=float)
        x0 = self.kin.forward(q[:3], q[3:6]) if self._x is None else self._x
        t = self.model.evaluate(q[:3], np.asarray(qd, dtype=float)[:3], x0, qp_measured=q[3:6])
        self._x = t.x
        return t

    @staticmethod
    def damping(M: np.ndarray, stiffness, damping_ratio) -> np.ndarray:
        """Factorisation damping D = M~ D_xi K~ + K~ D_xi M~ (eq. 7).

        M~ is the symmetric square root of M; K~ and D_xi are diagonal, so the products
        are column and row scalings of M~.
        """
        return _damping(
            np.asarray(M, dtype=float),
            np.asarray(stiffness, dtype=float),
            np.asarray(damping_ratio, dtype=float),
        )

    def wrench(self, t: ModelState, x, x_d, xd_d, xdd_d, imp: Impedance) -> np.ndarray:
        """F_m of eq. 6 (or the zero-g wrench) at model terms ``t``."""
        return self._wrench_tau(t, x, x_d, xd_d, xdd_d, imp)[0]

    def _wrench_tau(self, t: ModelState, x, x_d, xd_d, xdd_d, imp: Impedance):
        c = self.comp
        F, tau, ok = _wrench_torques(
            t.M, t.C, t.g, t.friction, t.J, t.xd, np.asarray(x, dtype=float),
            np.asarray(x_d, dtype=float), np.asarray(xd_d, dtype=float),
            np.asarray(xdd_d, dtype=float), np.asarray(imp.stiffness, dtype=float),
            np.asarray(imp.damping_ratio, dtype=float), imp.mode == Mode.ZERO_G,
            self.zero_g_friction, c.gravity, c.coriolis, c.inertia, c.friction,
        )  # fmt: skip
        if not ok:
            raise ZeroDivisionError("singular J_qa,x: no torque for the wrench")
        return F, tau

    def command(self, q, qd, x_d, xd_d, xdd_d, impedance: Impedance) -> ControlOutput:
        """Joint torques for one sample. Raises ValueError on non-finite input."""
        arrays = [np.asarray(v, dtype=float) for v in (q, qd, x_d, xd_d, xdd_d)]
        if not all(map(math.isfinite, [v for a in arrays for v in a.ravel().tolist()])):
            raise ValueError("controller input is not finite")
        t = self.measured_state(arrays[0], arrays[1])
        F, tau = self._wrench_tau(t, t.x, arrays[2], arrays[3], arrays[4], impedance)
        lim = self.torque_limit
        sat = bool((np.abs(tau) > lim).any())
        return ControlOutput(np.clip(tau, -lim, lim), F, t.x, t.xd, impedance.mode, sat, t)

    def warm_up(self) -> None:
        """Load the model's compiled code (numba's cache, about 0.45 s) with a model of its
        own at the workspace centre, so that the first real sample does not pay for it.

        Only the model: warming the whole command path too (about 20 ms more) left the
        1 kHz bridge loop tracking at 2.2 instead of 0.7 mm rms (``test_bridge_loop``),
        unexplained; the first command still pays those 20 ms.
        """
        model = FastModel(self.params, coulomb_eps=self.model.eps, friction=True)
        q = self.kin.inverse(np.zeros(3))
        model.evaluate(q.qa, np.zeros(3), np.zeros(3), qp_measured=q.qp)

    def safe_command(self) -> np.ndarray:
        """The torque of the safe state (zero-g without a valid state: g_x at the last pose)."""
        if self._x is None or not np.any(self.dyn.g_plane):
            return np.zeros(3)
        t = self.dyn.terms(self.kin.inverse(self._x, check=False), np.zeros(3))
        return np.clip(t.torques(t.g), -self.torque_limit, self.torque_limit)


@numba.njit(cache=True)
def _damping(M, stiffness, damping_ratio):
    w, V = np.linalg.eigh(M)
    Mt = (V * np.sqrt(w)) @ V.T
    s = np.sqrt(stiffness) * damping_ratio
    return Mt * s + s.reshape(3, 1) * Mt


@numba.njit(cache=True)
def _wrench_torques(
    M, C, g, fr, J, xd, x, x_d, xd_d, xdd_d, K, Dxi, zero_g, zg_friction, grav, cor, inert, fric
):
    """Eq. 6 (or zero-g) and tau_a = J_x,qa^T F_m: (F (3,), tau (3,), ok)."""
    F = g.copy() if grav else np.zeros(3)
    if zero_g:
        if zg_friction:
            F += fr
    else:
        if cor:
            F += C @ xd
        if inert:
            F += M @ xdd_d
        if fric:
            F += fr
        e = x_d - x
        e[2] = (e[2] + np.pi) % (2 * np.pi) - np.pi
        F += K * e + _damping(M, K, Dxi) @ (xd_d - xd)
    ok, t0, t1, t2 = solve3_scalars(
        J[0, 0, 0], J[1, 0, 0], J[2, 0, 0], J[0, 0, 1], J[1, 0, 1], J[2, 0, 1],
        J[0, 0, 2], J[1, 0, 2], J[2, 0, 2], F[0], F[1], F[2],
    )  # fmt: skip
    tau = np.empty(3)
    tau[0], tau[1], tau[2] = t0, t1, t2
    return F, tau, ok
