"""Generalised-momentum observer in platform coordinates (paper section II-D, eq. 9-10).

    F^_ext = K_o ( M^_x xdot - int (F_m - beta^ + F^_ext) dt ),
    beta^  = g^_x + F^_fr,x - C^_x^T xdot.

Discretised at the sample time dt so that the error dynamics are exactly the sampled
first-order lag K_o^-1 dF^/dt + F^ = F_ext: with the effective gain
k' = (1 - exp(-k_o dt)) / dt per axis, F^_k = e^(-k_o dt) F^_(k-1) + (1 - e^(-k_o dt)) F_ext.
The measured torque of sample k is the one applied over (k-1, k]; beta and the
Jacobian of F_m are averaged over the interval (trapezoid).

Inputs are the drive measurements in joint order (qa1..3, qp1..3): the pose comes from
direct kinematics of the measured joints, the twist from J_x,qa qa_dot, F_m from the
measured active torques. The model (``RobotParams``) may differ from the plant's.
Output wrench F^_ext = (f_x N, f_y N, m_z N m): world axes, moment about the platform
centre (frame ``platform_aligned``).

A second residual of the same momentum, with the faster ``detection_gain`` (200 1/s by
default), runs beside it for contact detection, followed by a first-order low-pass of
``detection_filter`` (200 1/s): the encoder quantization enters a residual through the
momentum with the full gain, and the filter takes most of it out again at 5 ms more lag.
It is noisier than the 20 1/s estimate, which still feeds the classification and the
line of action. Both are also given in
joint space, tau^_ext = J_x,qa^T F^_ext at the active joints (N m), where a clamping of
chain i is loud at joint i.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numba
import numpy as np

from prr_model.dynamics import COULOMB_EPS
from prr_model.fast import FastModel, ModelState
from prr_model.kinematics import Kinematics
from prr_model.params import RobotParams

DEFAULT_GAIN = (20.0, 20.0, 20.0)  # 1/s, the paper's 1 / (50 ms)
DEFAULT_DETECTION_GAIN = (200.0, 200.0, 200.0)  # 1/s, the detection residual
DEFAULT_DETECTION_FILTER = 200.0  # 1/s, its low-pass


@dataclasses.dataclass
class ObserverOutput:
    """One sample's estimate: pose (m, m, rad), twist, external wrench, model terms.

    ``F_fast`` is the detection residual (N, N, N m, frame ``platform_aligned``),
    ``tau_ext`` and ``tau_fast`` the two residuals at the active joints (N m), ``qd`` the
    joint rates of the model's twist (rad/s, active then elbows): J xd, so the elbows'
    rates come from the active encoders through the kinematics, not from differences of
    the coarser elbow encoders.
    """

    x: np.ndarray
    xd: np.ndarray
    F_ext: np.ndarray
    terms: ModelState
    F_fast: np.ndarray
    tau_ext: np.ndarray
    tau_fast: np.ndarray
    qd: np.ndarray


class MomentumObserver:
    """Momentum observer; call :meth:`update` once per sample with the measurements."""

    def __init__(
        self,
        params: RobotParams,
        gain=DEFAULT_GAIN,
        dt: float | None = None,
        detection_gain=DEFAULT_DETECTION_GAIN,
        detection_filter: float = DEFAULT_DETECTION_FILTER,
        coulomb_eps: float = COULOMB_EPS,
        friction: bool = True,
        exact_discretization: bool = True,
    ):
        gain = np.asarray(gain, dtype=float)
        fast = np.asarray(detection_gain, dtype=float)
        for name, g in (("gain", gain), ("detection_gain", fast)):
            if g.shape != (3,) or not np.all(np.isfinite(g)) or np.any(g <= 0):
                raise ValueError(f"observer {name} must be 3 positive numbers (1/s), got {g!r}")
        self.dt = float(params.sample_time if dt is None else dt)
        if not self.dt > 0:
            raise ValueError(f"observer sample time must be positive, got {self.dt}")
        if not (np.isfinite(detection_filter) and detection_filter > 0):
            raise ValueError(
                f"observer detection_filter must be positive (1/s), got {detection_filter}"
            )
        self.gain = gain
        self.detection_gain = fast
        self._alpha = 1.0 - float(np.exp(-detection_filter * self.dt))
        gains = np.stack([gain, fast])
        self.k_eff = (
            (1.0 - np.exp(-gains * self.dt)) / self.dt if exact_discretization else gains.copy()
        )
        self.kin = Kinematics(params)
        self.model = FastModel(params, coulomb_eps=coulomb_eps, friction=friction)
        self.reset()

    def warm_up(self) -> None:
        """Load the compiled code (numba's cache, about 0.5 s on first use) on a copy at the
        workspace centre, so that the first real sample does not pay for it."""
        q = self.kin.inverse(np.zeros(3))
        copy.deepcopy(self).update(np.concatenate([q.qa, q.qp]), np.zeros(6), np.zeros(6))

    def reset(self) -> None:
        """Forget the past: the next update starts a new integration (F^ = 0)."""
        self._x: np.ndarray | None = None
        self._integral = np.zeros((2, 3))
        self._p0 = np.zeros(3)
        self._F = np.zeros((2, 3))
        self._F_det = np.zeros(3)
        self._beta = np.zeros(3)
        self._JT: np.ndarray | None = None
        self.samples = 0

    @property
    def estimate(self) -> np.ndarray:
        """The latest F^_ext (3,)."""
        return self._F[0].copy()

    def update(self, q, qd, tau) -> ObserverOutput:
        """Advance one sample with measured angles (6,), rates (6,), torques (6 or 3,)."""
        q, qd, tau = (np.asarray(v, dtype=float) for v in (q, qd, tau))
        if q.shape != (6,) or qd.shape != (6,) or tau.shape[0] < 3:
            raise ValueError("observer expects q (6,), qd (6,) and tau (>= 3,) in joint order")
        if not all(map(math.isfinite, [*q.tolist(), *qd.tolist(), *tau[:3].tolist()])):
            raise ValueError("observer input is not finite")
        x0 = self.kin.forward(q[:3], q[3:6]) if self._x is None else self._x
        t = self.model.evaluate(q[:3], qd[:3], x0, qp_measured=q[3:6])
        if self._JT is None:
            self._JT = np.empty((3, 3))
            self._tau = np.empty((2, 3))
        _advance(
            t.M, t.C, t.g, t.friction, t.J, t.xd, tau, self.samples == 0, self.dt, self.k_eff,
            self._JT, self._beta, self._integral, self._p0, self._F,
        )  # fmt: skip
        self._x = t.x
        self.samples += 1
        tau_ext = self._tau  # (2, 3): tau^_ext, tau^_fast
        _detection_filter_and_torques(self._JT, self._F, self._F_det, self._alpha, tau_ext)
        return ObserverOutput(
            x=t.x,
            xd=t.xd,
            F_ext=self._F[0].copy(),
            terms=t,
            F_fast=self._F_det.copy(),
            tau_ext=tau_ext[0].copy(),
            tau_fast=tau_ext[1].copy(),
            qd=(t.J @ t.xd).T.reshape(6),
        )


@numba.njit(cache=True)
def _advance(M, C, g, fr, J, xd, tau, first, dt, k_eff, JT, beta, integral, p0, F):
    """One observer sample in place: JT, beta, integral (2, 3), p0 and F (2, 3) are the
    state; row 0 is the estimate, row 1 the detection residual (gains k_eff (2, 3))."""
    p = M @ xd
    beta_new = g + fr - C.T @ xd
    JT_new = J[:, 0, :].T.copy()
    if first:
        p0[:] = p
        F[:, :] = 0.0
    else:
        F_m = 0.5 * (JT_new + JT) @ tau[:3]
        drive = F_m - 0.5 * (beta_new + beta)
        for r in range(2):
            integral[r] += dt * (drive + F[r])
            F[r] = k_eff[r] * (p - p0 - integral[r])
    JT[:] = JT_new
    beta[:] = beta_new


@numba.njit(cache=True)
def _detection_filter_and_torques(JT, F, F_det, alpha, out):
    """F_det (3,) += alpha (F[1] - F_det), in place; out (2, 3) = the joint torques of F[0]
    and F_det, J_qa,x^T tau = F (NaN where an input is not finite; LinAlgError for a
    singular J_qa,x^T)."""
    for j in range(3):
        F_det[j] += alpha * (F[1, j] - F_det[j])
    rhs = np.empty((3, 2))
    for j in range(3):
        rhs[j, 0] = F[0, j]
        rhs[j, 1] = F_det[j]
    if not (np.all(np.isfinite(JT)) and np.all(np.isfinite(rhs))):
        out[:, :] = np.nan  # as numpy's solve gives: the estimate's checks then refuse it
        return
    out[:, :] = np.linalg.solve(JT, rhs).T
