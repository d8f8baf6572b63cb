"""Contact detection from the observer's residuals, pure core (Alg. 1's eps_r test).

Two modes:

- ``per_axis``, the paper's: contact while some |F^_ext,j| >= eps_r,j on the 20 1/s
  estimate; quiet while every |F^_ext,j| < release_j.
- ``residual``, ours: the observer's detection residual (200 1/s, low-passed) in platform
  coordinates, F^_fast (N, N, N m, ``platform_aligned``), and at the active joints,
  tau^_fast (N m). A clamping of chain i reaches the platform about 4.5 times smaller than
  at the hand, but it is loud at the active joints. Each of the six channels has a
  threshold that grows with the model's expected error, which grows with the platform's
  speed and the commanded acceleration:

      eps_j = base_j (1 + speed_gain |v_t| + accel_gain a_env)

  with v_t the measured translational speed (m/s) and a_env an envelope of the desired
  acceleration |a_d,t| + LEVER |alpha_d| (m/s^2) that decays with ``accel_memory`` (s):
  the residual of an inertia error lags the acceleration that caused it, so the
  threshold stays up a little after a fast stop. Contact while some |r_j| >= eps_j;
  quiet while every |r_j| < release_ratio eps_j.

The base thresholds are 1.5 times the largest residual of free-motion task runs with
realism on, and accel_gain keeps reaction-like moves (50 mm at 10 m/s^2 and 2000 m/s^3,
5 deg turns) below 0.8 of the thresholds; ``python -m prr_experiments.calibrate`` measures
both and counts false detections on other runs.
"""

from __future__ import annotations

import dataclasses

import numpy as np

DETECTION_MODES = ("residual", "per_axis")
LEVER = 0.1  # m: angular acceleration to translational, about the platform radius


@dataclasses.dataclass(frozen=True)
class DetectionConfig:
    """Thresholds of :class:`ContactDetector` (N, N, N m; joint channels N m)."""

    mode: str = "residual"
    wrench: tuple[float, float, float] = (5.1, 3.56, 0.46)
    joint: tuple[float, float, float] = (1.16, 1.34, 1.48)
    speed_gain: float = 0.0  # 1/(m/s)
    accel_gain: float = 0.2  # 1/(m/s^2)
    accel_memory: float = 0.03  # s
    release_ratio: float = 0.5

    def __post_init__(self):
        if self.mode not in DETECTION_MODES:
            raise ValueError(f"detection mode {self.mode!r} unknown; one of {DETECTION_MODES}")
        for name in ("wrench", "joint"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise ValueError(f"detection {name} must be 3 positive numbers, got {v.tolist()}")
        for name in ("speed_gain", "accel_gain", "accel_memory"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"detection {name} must be >= 0, got {getattr(self, name)}")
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
    """Per-sample contact test. The only state is the acceleration envelope, which
    :meth:`advance` moves on once per sample; :meth:`__call__` does not change it."""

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
        self.envelope = 0.0  # m/s^2

    def reset_time(self, dt: float) -> None:
        """Set the sample time (s) of :meth:`advance`."""
        m = self.config.accel_memory
        self._decay = float(np.exp(-dt / m)) if m > 0 else 0.0

    def _envelope(self, xdd_d) -> float:
        a = float(np.hypot(xdd_d[0], xdd_d[1])) + LEVER * abs(float(xdd_d[2]))
        return max(a, self.envelope * self._decay)

    def advance(self, xdd_d) -> None:
        """Move the acceleration envelope on by one sample of desired acceleration (3,)."""
        self.envelope = self._envelope(xdd_d)

    def thresholds(self, xd, xdd_d) -> np.ndarray:
        """The six thresholds eps_j (residual mode) at this twist and desired acceleration."""
        c = self.config
        v = float(np.hypot(xd[0], xd[1]))
        return self._base * (1.0 + c.speed_gain * v + c.accel_gain * self._envelope(xdd_d))

    def __call__(self, F_ext, F_fast=None, tau_fast=None, xd=None, xdd_d=None) -> Detection:
        """Test one sample: the 20 1/s F^_ext (3,), the detection residuals (3,) each,
        the measured twist (3,) and the desired acceleration (3,)."""
        if self.config.mode == "per_axis":
            a = np.abs(np.asarray(F_ext, dtype=float))
            ratio = float(np.max(a / self.eps_r))
            return Detection(ratio >= 1.0, bool(np.all(a < self.release)), ratio)
        if F_fast is None or tau_fast is None:
            raise ValueError("residual detection needs the detection residuals F_fast, tau_fast")
        r = np.abs(np.concatenate([np.asarray(F_fast, float), np.asarray(tau_fast, float)]))
        z = np.zeros(3)
        eps = self.thresholds(z if xd is None else xd, z if xdd_d is None else xdd_d)
        ratio = float(np.max(r / eps))
        return Detection(ratio >= 1.0, ratio < self.config.release_ratio, ratio)
