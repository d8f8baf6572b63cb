"""The classifier's verdict on one sample, as the planner reads it (paper IV-B)."""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass
class Classification:
    """The classifier's verdict on one sample: clamping or not, and which chain (0-2)."""

    stamp_sample: int
    clamping: bool
    p_clamping: float
    chain: int
    p_chain: tuple[float, float, float]
