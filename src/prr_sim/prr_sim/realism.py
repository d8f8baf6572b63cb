"""The plant's imperfections, as scenario data (no simulator needed to read them)."""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass(frozen=True)
class Realism:
    """Imperfections the estimator must live with. Defaults are realistic and on.

    - ``quantization``: 2**20 counts/rev motor and 14400 counts/rev elbow encoders;
      measured velocities are then backward differences of the quantized angles.
    - ``torque_noise``: std (N m) of white noise on the measured motor torques.
    - ``friction_scale``: plant friction / friction of the parameter file.
    - ``cogging``: amplitude (N m) of the cogging ripple A sin(n qa + phase) of each
      direct drive, ``cogging_periods`` n per revolution; not in the measured torque.
    - ``inertia_scale``: plant masses / masses of the parameter file.
    """

    quantization: bool = True
    torque_noise: float = 0.02
    friction_scale: float = 1.2
    cogging: float = 0.15
    cogging_periods: int = 32
    inertia_scale: float = 1.03
    seed: int = 0

    @classmethod
    def off(cls, friction: bool = False) -> Realism:
        """Ideal sensors, no friction (unless told), a plant equal to the model."""
        return cls(
            quantization=False,
            torque_noise=0.0,
            friction_scale=1.0 if friction else 0.0,
            cogging=0.0,
            inertia_scale=1.0,
        )

    def __post_init__(self):
        for name in ("torque_noise", "friction_scale", "cogging"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"realism.{name} must be >= 0, got {getattr(self, name)}")
        if not self.inertia_scale > 0:
            raise ValueError(f"realism.inertia_scale must be > 0, got {self.inertia_scale}")
        if self.cogging_periods < 1:
            raise ValueError("realism.cogging_periods must be >= 1")
