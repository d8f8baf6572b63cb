"""Contact detection from the observer's residuals, pure core (Alg. 1's eps_r test).

Two modes:

- ``per_axis``, the paper's: contact while some |F^_ext,j| >= eps_r,j on the 20 1/s
  estimate; quiet while every |F^_ext,j| < release_j.
- ``residual``, ours: the observer's detection residual (200 1/s, low-passed) in platform
  coordinates, F^_fast (N, N, N m, ``platform_aligned``), and at the active joints,
  tau^_fast (N m). A clamping of chain i reaches the platform about 4.5 times smaller than
  at the hand, but it is loud at the active joints. Each of the six channels has a
  threshold that grows with the model's expected error, which grows with the platform's
  speed, the commanded acceleration and the nearness of a joint to rest:

      eps_j = base_j (1 + speed_gain |v_t| + accel_gain a_env + friction_gain f_j)

  with v_t the measured translational speed (m/s), a_env an envelope of the desired
  acceleration |a_d,t| + LEVER |alpha_d| (m/s^2) that decays with ``accel_memory`` (s):
  the residual of an inertia error lags the acceleration that caused it, so the
  threshold stays up a little after a fast stop. f_j is an envelope, decaying with
  ``friction_memory`` (s), of max(0, 1 - |qd_i| / friction_width) for the joint rates qd
  of the estimated twist (rad/s; the observer's J xd): for the channel of active joint i,
  that joint's; for the three wrench channels, the largest over all six joints. Near rest a joint's friction is
  anything up to its static value while the model's is near zero, so the residual is
  least known there; an active joint's friction error appears in its own channel only,
  a passive joint's reaches the platform wrench. Contact while some |r_j| >= eps_j;
  quiet while every |r_j| < release_ratio eps_j.

The base thresholds are 1.9 times the largest free-motion residual of task runs with
realism on, each sample divided by its own growth factor, and accel_gain keeps
reaction-like moves (50 mm at the reaction limits, 20 m/s^2 and 10000 m/s^3, 5 deg
turns) below 0.8 of the thresholds; ``python -m prr_experiments.calibrate`` measures both and counts false
detections on other runs.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

DETECTION_MODES = ("residual", "per_axis")
LEVER = 0.1  # m: angular acceleration to translational, about the platform radius


@dataclasses.dataclass(frozen=True)
class DetectionConfig:
    """Thresholds of :class:`ContactDetector` (N, N, N m; joint channels N m)."""

    mode: str = "residual"
    wrench: tuple[float, float, float] = (3.03, 2.88, 0.25)
    joint: tuple[float, float, float] = (0.92, 0.97, 1.15)
    speed_gain: float = 0.0  # 1/(m/s)
    accel_gain: float = 0.2  # 1/(m/s^2)
    accel_memory: float = 0.03  # s
    friction_gain: float = 1.0  # growth at a joint at rest
    friction_width: float = 0.02  # rad/s: joint speed above which the growth is 0
    friction_memory: float = 0.03  # s
    release_ratio: float = 0.5

    def __post_init__(self):
        if self.mode not in DETECTION_MODES:
            raise ValueError(f"detection mode {self.mode!r} unknown; one of {DETECTION_MODES}")
        for name in ("wrench", "joint"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise ValueError(f"detection {name} must be 3 positive numbers, got {v.tolist()}")
        for name in (
            "speed_gain",
            "accel_gain",
            "accel_memory",
            "friction_gain",
            "friction_memory",
        ):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"detection {name} must be >= 0, got {getattr(self, name)}")
        if not (np.isfinite(self.friction_width) and self.friction_width > 0):
            raise ValueError(f"detection friction_width must be > 0, got {self.friction_width}")
        if not 0 < self.release_ratio < 1:
            raise ValueError(f"detection release_ratio must be in (0, 1), got {self.release_ratio}")

    def base(self) -> np.ndarray:
        """The six base thresholds: wrench, then joints."""
        return np.array([*self.wrench, *self.joint], dtype=float)


@dataclasses.dataclass(frozen=True)
class Detection:
    """The detector's verdict on one sample.

    ``ratio`` is max_j |r_j| / eps_j: >= 1 is a contact. ``quiet`` is the release test.
    """

    contact: bool
    quiet: bool
    ratio: float


class ContactDetector:
    """Per-sample contact test. The only state is the two envelopes (acceleration, joints
    near rest), which :meth:`advance` moves on once per sample; :meth:`__call__` does not
    change them. Joint rates ``qd`` (6,) are active then passive (rad/s); None is a robot
    at rest, the highest thresholds."""

    def __init__(
        self,
        config: DetectionConfig,
        eps_r=(10.0, 10.0, 1.0),
        release=(3.0, 3.0, 0.3),
    ):
        self.config = config
        self.eps_r = np.asarray(eps_r, dtype=float)
        self.release = np.asarray(release, dtype=float)
        self._base = config.base()
        self._decay = 0.0
        self._friction_decay = 0.0
        self.envelope = 0.0  # m/s^2
        self.friction = np.zeros(6)  # envelope of the six channels' nearness to rest
        self._grown = None  # (xdd_d, qd, envelope, friction) of the last thresholds()

    def reset_time(self, dt: float) -> None:
        """Set the sample time (s) of :meth:`advance`."""
        self._grown = None
        m, f = self.config.accel_memory, self.config.friction_memory
        self._decay = float(np.exp(-dt / m)) if m > 0 else 0.0
        self._friction_decay = float(np.exp(-dt / f)) if f > 0 else 0.0

    def _envelope(self, xdd_d) -> float:
        a = float(np.hypot(xdd_d[0], xdd_d[1])) + LEVER * abs(float(xdd_d[2]))
        return max(a, self.envelope * self._decay)

    def _friction(self, qd) -> np.ndarray:
        # six numbers, twice per sample: Python floats cost a fraction of numpy's calls
        if qd is None:
            near = [1.0] * 6
        else:
            q = np.asarray(qd, dtype=float)
            values = q.tolist()
            if q.shape != (6,) or not all(map(math.isfinite, values)):
                raise ValueError(f"detection joint rates must be 6 finite numbers, got {q!r}")
            w = self.config.friction_width
            near = [max(0.0, 1.0 - abs(v) / w) for v in values]
        top = max(near)
        decay = self._friction_decay
        now = (top, top, top, *near[:3])
        return np.array(
            [max(n, p * decay) for n, p in zip(now, self.friction.tolist(), strict=True)]
        )

    def advance(self, xdd_d, qd=None) -> None:
        """Move the envelopes on by one sample of desired acceleration (3,) and joint rates
        (6,)."""
        g, self._grown = self._grown, None
        if g is not None and g[0] == _key(xdd_d) and g[1] == _key(qd):  # as thresholds() saw
            self.envelope, self.friction = g[2], g[3]
            return
        self.envelope = self._envelope(xdd_d)
        self.friction = self._friction(qd)

    def thresholds(self, xd, xdd_d, qd=None) -> np.ndarray:
        """The six thresholds eps_j (residual mode) at this twist, desired acceleration and
        joint rates."""
        c = self.config
        v = float(np.hypot(xd[0], xd[1]))
        env, near = self._envelope(xdd_d), self._friction(qd)
        self._grown = (_key(xdd_d), _key(qd), env, near)
        grow = 1.0 + c.speed_gain * v + c.accel_gain * env
        return self._base * (grow + c.friction_gain * near)

    def __call__(
        self, F_ext, F_fast=None, tau_fast=None, xd=None, xdd_d=None, qd=None
    ) -> Detection:
        """Test one sample: the 20 1/s F^_ext (3,), the detection residuals (3,) each,
        the measured twist (3,), the desired acceleration (3,) and the joint rates (6,)."""
        if self.config.mode == "per_axis":
            a = np.abs(np.asarray(F_ext, dtype=float))
            ratio = float((a / self.eps_r).max())
            return Detection(ratio >= 1.0, bool((a < self.release).all()), ratio)
        if F_fast is None or tau_fast is None:
            raise ValueError("residual detection needs the detection residuals F_fast, tau_fast")
        r = np.abs(np.concatenate([np.asarray(F_fast, float), np.asarray(tau_fast, float)]))
        z = np.zeros(3)
        eps = self.thresholds(z if xd is None else xd, z if xdd_d is None else xdd_d, qd)
        ratio = float((r / eps).max())
        return Detection(ratio >= 1.0, ratio < self.config.release_ratio, ratio)


def _key(v) -> list[float] | None:
    """The numbers of an envelope input (None stays None): what a reuse must match."""
    return None if v is None else np.asarray(v, dtype=float).ravel().tolist()
