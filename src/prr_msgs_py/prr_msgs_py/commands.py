"""What the planner commands the impedance controller: the mode and the impedance of a sample.

Part of the message contract: the planner builds these, the set-point message carries them,
and the controller validates them (:meth:`Impedance.validated`) before it uses them.
Stiffness in (N/m, N/m, N m/rad) along world x, y and about z; damping as modal ratios D_xi.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

NOMINAL_STIFFNESS = (2000.0, 2000.0, 85.0)  # the paper's K_d
MAX_STIFFNESS = (20000.0, 20000.0, 1000.0)


class Mode(enum.IntEnum):
    """Controller modes (the integer is the wire value in the trajectory message)."""

    NORMAL = 0
    REDUCED = 1
    ZERO_G = 2


class CommandError(ValueError):
    """A mode or stiffness command the controller refuses; the text gives the reason."""


@dataclasses.dataclass(frozen=True)
class Impedance:
    """Mode, stiffness (3,) and modal damping ratios D_xi (3,) for one sample."""

    mode: Mode = Mode.NORMAL
    stiffness: tuple[float, float, float] = NOMINAL_STIFFNESS
    damping_ratio: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def validated(self, max_stiffness=MAX_STIFFNESS) -> Impedance:
        """This command if it is valid, else :class:`CommandError` with the reason."""
        try:
            mode = Mode(int(self.mode))
        except (ValueError, TypeError) as exc:
            raise CommandError(
                f"unknown controller mode {self.mode!r} (0 normal, 1 reduced, 2 zero-g)"
            ) from exc
        K = np.asarray(self.stiffness, dtype=float)
        D = np.asarray(self.damping_ratio, dtype=float)
        if K.shape != (3,) or not np.all(np.isfinite(K)):
            raise CommandError(f"stiffness must be 3 finite numbers, got {self.stiffness!r}")
        if np.any(K < 0):
            raise CommandError(f"stiffness must be >= 0, got {K.tolist()}")
        if np.any(K > np.asarray(max_stiffness)):
            raise CommandError(f"stiffness {K.tolist()} above the limit {list(max_stiffness)}")
        if D.shape != (3,) or not np.all(np.isfinite(D)) or np.any(D <= 0) or np.any(D > 10):
            raise CommandError(
                f"damping ratio must be 3 numbers in (0, 10], got {self.damping_ratio!r}"
            )
        return Impedance(mode, tuple(K.tolist()), tuple(D.tolist()))
