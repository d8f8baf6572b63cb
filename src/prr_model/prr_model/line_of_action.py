"""The line of action of a planar wrench (paper eq. 13-14), in the frame of the wrench.

``F = (f_x, f_y, m_z)`` [N, N, N m], the moment about a reference point (for the estimated
external wrench: the platform centre, axes of the world frame). The line is
``r(lambda) = r_LoA + lambda n_f`` relative to that point [m].
"""

from __future__ import annotations

import math

import numpy as np


def lever(F, min_force: float = 0.0) -> np.ndarray:
    """r_LoA (2,) [m]: the point of the line nearest the reference point, in closed form
    m_z (f_y, -f_x) / |f|^2; zeros when |f| is below ``min_force`` [N] (or zero)."""
    fx, fy, mz = float(F[0]), float(F[1]), float(F[2])
    n2 = fx * fx + fy * fy
    if n2 < min_force**2 or n2 == 0.0:
        return np.zeros(2)
    return np.array([mz * fy / n2, -mz * fx / n2])


def direction(F, min_force: float = 0.0) -> np.ndarray:
    """n_f = f / |f| (2,); zeros when |f| is below ``min_force`` [N] (or zero)."""
    n = math.hypot(F[0], F[1])
    return np.array([F[0] / n, F[1] / n]) if n >= min_force and n > 0.0 else np.zeros(2)
