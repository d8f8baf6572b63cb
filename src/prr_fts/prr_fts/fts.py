"""Contact metrics from the force-torque sensor (paper V, SPEC section 6), pure core.

From the ground-truth contact force f_C of every sample and the planner's events, for
every contact of a run: contact start (first sample with f_C > 0), detection (the
planner's detection event in the contact), reaction start (the first sample commanded
with the reaction: the event's sample + 1), termination (f_C back to 0), peak force and
when, and the peak compared with the ISO/TS 15066 transient limit of the body region.
Times are simulated (or sensor) seconds.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

from prr_fts.iso import ISO_BODY_REGIONS

REACTION_EVENTS = ("reaction_start", "zero_g")


@dataclasses.dataclass
class ContactMetrics:
    """One contact; times in s, forces in N; None where it did not happen."""

    index: int
    start: float
    end: float | None = None
    detection: float | None = None
    reaction_start: float | None = None
    peak_force: float = 0.0
    peak_time: float = 0.0
    body_region: str = ""
    iso_transient_limit: float = math.nan

    @property
    def duration(self) -> float | None:
        """Contact start to termination (s)."""
        return None if self.end is None else self.end - self.start

    @property
    def detection_delay(self) -> float | None:
        """Contact start to detection (s)."""
        return None if self.detection is None else self.detection - self.start

    @property
    def end_after_detection(self) -> float | None:
        """Detection to termination (s)."""
        if self.end is None or self.detection is None:
            return None
        return self.end - self.detection

    @property
    def end_after_reaction(self) -> float | None:
        """Reaction start to termination (s), the paper's Fig. 8 measure."""
        if self.end is None or self.reaction_start is None:
            return None
        return self.end - self.reaction_start

    @property
    def below_iso(self) -> bool:
        """Peak below the ISO/TS 15066 transient limit of the body region."""
        return self.peak_force < self.iso_transient_limit

    def as_dict(self) -> dict:
        """All fields and derived values, for JSON and tables."""
        d = dataclasses.asdict(self)
        for k in (
            "duration",
            "detection_delay",
            "end_after_detection",
            "end_after_reaction",
            "below_iso",
        ):
            d[k] = getattr(self, k)
        return d


class ContactEvaluator:
    """Feed samples (and events) in time order; :attr:`contacts` holds the metrics."""

    def __init__(self, dt: float, body_region: str = "lower_arm"):
        if body_region not in ISO_BODY_REGIONS:
            raise ValueError(f"unknown ISO/TS 15066 body region {body_region!r}")
        self.dt = float(dt)
        self.region = body_region
        self.limit = ISO_BODY_REGIONS[body_region]["transient"]
        self.contacts: list[ContactMetrics] = []
        self._open: ContactMetrics | None = None
        self._events: list[tuple[float, str]] = []

    def event(self, t: float, kind: str) -> None:
        """A planner event of the sample at time t (s)."""
        self._events.append((t, kind))
        self._apply_events()

    def sample(self, t: float, force: float) -> ContactMetrics | None:
        """The contact force magnitude (N) at time t (s); returns a contact that just ended."""
        c = self._open
        if force > 0.0 and c is None:
            c = self._open = ContactMetrics(
                len(self.contacts), t, body_region=self.region, iso_transient_limit=self.limit
            )
            self.contacts.append(c)
        if c is None:
            return None
        if force > c.peak_force:
            c.peak_force, c.peak_time = force, t
        self._apply_events()
        if force <= 0.0:
            c.end = t
            self._open = None
            return c
        return None

    def _apply_events(self) -> None:
        c = self._open or (self.contacts[-1] if self.contacts else None)
        if c is None:
            return
        for t, kind in self._events:
            if t < c.start - 1e-12 or (c.end is not None and t > c.end):
                continue
            if kind == "detection" and c.detection is None:
                c.detection = t
            if kind in REACTION_EVENTS and c.reaction_start is None:
                c.reaction_start = t + self.dt

    def write_json(self, path: str | Path, extra: dict | None = None) -> None:
        """All contacts as JSON (with ``extra`` fields, e.g. the scenario)."""
        out = {**(extra or {}), "contacts": [c.as_dict() for c in self.contacts]}
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps(out, indent=2))


def evaluate(
    times, forces, events=(), dt: float = 1e-3, body_region: str = "lower_arm"
) -> list[ContactMetrics]:
    """Metrics of a whole recorded run: samples (t, f_C) and events (t, kind)."""
    ev = ContactEvaluator(dt, body_region)
    for t, kind in events:
        ev.event(t, kind)
    for t, f in zip(times, forces, strict=True):
        ev.sample(float(t), float(f))
    return ev.contacts
