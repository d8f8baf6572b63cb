"""When the planner plans a sample without its classification: a pure core.

The planner plans sample k with the classification of sample k - 1. It waits for that
classification only when sample k starts a reaction that needs it (structure opening);
otherwise it plans with whatever it has. A waiting sample is planned:

- when its classification comes;
- when a newer sample overtakes it (with the classification it has by then);
- when the classifier is declared lost, without one (retraction only). In ``lockstep``
  the classifier is lost once it has been gone by liveliness for ``timeout`` wall s, so a
  slow host changes no result; in real time once a needed classification is ``timeout``
  late, or no classification has come for ``timeout`` while estimates flow.

A lost classifier is back with its next classification. Every method returns the samples
to plan now, in order, as ``(k, estimate, classification or None)``. Times are monotonic
wall seconds; ``estimate`` is whatever the planner node keeps for a sample.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from prr_reaction.classification import Classification

KEEP = 10
"""Classifications kept behind the newest one (samples)."""

Plan = tuple[int, Any, Classification | None]


def _ignore(*_args) -> None:
    return None


class ClassifierGate:
    """Classifications by sample and the one sample that may wait for its class."""

    def __init__(self, lockstep: bool, timeout: float, log: Callable[[str, str], None] = _ignore):
        self.lockstep = bool(lockstep)
        self.timeout = float(timeout)
        self.log = log  # (level "info" | "warning", text)
        self.classes: dict[int, Classification] = {}
        self.waiting: tuple[int, Any, float] | None = None  # sample, estimate, wall time
        self.up = True

    def sample(
        self, k: int, estimate: Any, needs_class: Callable[[], bool], started: bool, now: float
    ) -> list[Plan]:
        """A new sample k: what to plan now. ``needs_class()`` says whether planning
        sample k needs the classification of k - 1 (asked only when it is missing)."""
        out: list[Plan] = []
        if self.waiting is not None:  # a newer sample overtook one still waiting
            k_w, est_w, _ = self.waiting
            self.waiting = None
            out.append((k_w, est_w, self.classes.get(k_w - 1)))
        cls = self.classes.get(k - 1)
        if cls is None and self.up and started and needs_class():
            self.waiting = (k, estimate, now)
            return out
        out.append((k, estimate, cls))
        return out

    def is_stale(self, k: int) -> bool:
        """Is sample k at or behind the one waiting?"""
        return self.waiting is not None and k <= self.waiting[0]

    def classification(self, cls: Classification) -> list[Plan]:
        """A classification came: keep it; plan the sample that waited for it."""
        k = cls.stamp_sample
        self.classes[k] = cls
        for old in [s for s in self.classes if s < k - KEEP]:
            del self.classes[old]
        if not self.up:
            self.up = True
            self.log("info", "classifier is back: structure opening available again")
        if self.waiting is not None and self.waiting[0] - 1 == k:
            k_w, est, _ = self.waiting
            self.waiting = None
            return [(k_w, est, cls)]
        return []

    def check(
        self,
        now: float,
        started: bool,
        gone_for: float = 0.0,
        estimates_flow: bool = False,
        silent: bool = False,
    ) -> list[Plan]:
        """Periodic: declare a lost classifier and plan the waiting sample without it.

        ``gone_for``: wall s the classifier has been gone by liveliness (lockstep);
        ``estimates_flow``: estimates came within ``timeout``; ``silent``: no classification
        for ``timeout`` (real time)."""
        if self.lockstep:
            if started and self.up and gone_for > self.timeout:
                self.up = False
                self.log(
                    "warning",
                    f"lost the classifier's classifications: gone for {gone_for:.3f} s; "
                    "structure opening unavailable: retraction only until they are back",
                )
            if self.waiting is not None and not self.up:
                k, est, _ = self.waiting
                self.waiting = None
                self.log(
                    "warning",
                    f"no classification for sample {k - 1}: classifier down, degrading to "
                    "retraction only",
                )
                return [(k, est, None)]
            return []
        if estimates_flow and self.waiting is None and silent:
            self.up = False
        if self.waiting is not None and now - self.waiting[2] > self.timeout:
            k, est, _ = self.waiting
            self.waiting = None
            self.up = False
            self.log(
                "warning",
                f"no classification for sample {k - 1} within {self.timeout} s: "
                "classifier down, degrading to retraction only",
            )
            return [(k, est, None)]
        return []
