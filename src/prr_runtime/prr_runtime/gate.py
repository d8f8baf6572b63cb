"""The sample gate: which stamped samples of one input stream a node may act on.

Every node that acts on sample stamps keeps one gate per input stream. A sample is:

- ``FUTURE`` if stamped more than ``tolerance_ns`` ahead of the node's clock (``/clock``
  on sim time, the wall clock otherwise): a replayed bag, a tool stamping with the wall
  clock while the graph runs on sim time. Rejected before it changes any state;
- ``RESENT`` if stamped as the last accepted sample (the plant's start-up handshake
  re-sends sample 0 until it is answered): answered again, not processed again;
- ``STALE`` if stamped before the last accepted sample: ignored;
- ``NEW`` otherwise.

The last accepted stamp advances only through :meth:`SampleGate.accept`, which a node calls
once the sample passed every other check. A rejected sample (future, malformed, NaN) can
therefore never make the following real samples look stale.

Pure Python: used by the nodes and unit-tested without ROS.
"""

from __future__ import annotations

import enum

DEFAULT_TOLERANCE = 0.2
"""s a stamp may lead the node's clock. On sim time the plant publishes ``/clock`` every
``clock_period`` samples (10 ms by default) and a sample may be read before the ``/clock``
message published just before it, so a real sample leads the node's clock by up to one
clock period; the tolerance must stay above it."""


class Admit(enum.Enum):
    """What a gate says about one sample."""

    NEW = "new"
    RESENT = "re-sent"
    STALE = "stale"
    FUTURE = "future"


class SampleGate:
    """Orders the samples of one stream by stamp and refuses stamps from the future.

    ``tolerance_ns``: how far [ns] a stamp may lead the clock given to :meth:`check`.
    """

    def __init__(self, tolerance_ns: int):
        if tolerance_ns < 0:
            raise ValueError(f"future tolerance {tolerance_ns} ns is negative")
        self.tolerance_ns = int(tolerance_ns)
        self.last = -1  # ns; -1 before the first accepted sample
        self.rejected_future = 0

    def check(self, stamp: int, now_ns: int) -> Admit:
        """Classify a sample stamped ``stamp`` [ns] read when the node's clock says ``now_ns``.

        Changes no state except the count of future samples.
        """
        if stamp > now_ns + self.tolerance_ns:
            self.rejected_future += 1
            return Admit.FUTURE
        if stamp == self.last:
            return Admit.RESENT
        if stamp < self.last:
            return Admit.STALE
        return Admit.NEW

    def accept(self, stamp: int) -> None:
        """The node acted on the sample ``stamp`` [ns]: later samples must come after it."""
        if stamp > self.last:
            self.last = int(stamp)

    @staticmethod
    def describe(verdict: Admit, stamp: int, last: int, now_ns: int) -> str:
        """One line for the log and the fault counter."""
        if verdict is Admit.FUTURE:
            return f"stamp {stamp} ns is {(stamp - now_ns) * 1e-9:.3f} s ahead of the clock ({now_ns} ns)"
        return f"stamp {stamp} ns, last accepted {last} ns"
