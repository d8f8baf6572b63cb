"""One source per input topic: is anyone but the expected node publishing on it?

rclpy hands a subscriber no publisher identity with a message (its ``MessageInfo`` has no
GID, and the EventsExecutor passes none), so a node cannot drop one sender's messages and
keep another's. What it can know exactly is how many writers its reader is matched with (the
DDS *matched* event, which fires before any data of a new writer arrives), and from the
graph which nodes they belong to. A :class:`SourceGuard` turns both into one answer: a
stranger is present while more than one writer is matched, or while a publisher other than
``expected`` (a node name, or a fully qualified one with its namespace) is in the graph.
What a node does then is its own: the plant and the controller fall to their safe state
for as long as it lasts, the others say so.

This is no security: without DDS Security anyone on the domain can still stop the robot
(a stranger makes it safe) or, once the expected node is gone, take its place unless
``expected`` is set. It stops a replayed bag, a second graph or a stray ``ros2 topic pub``
from steering the robot.

Pure Python: the node feeds it events and graph names; unit-tested without ROS.
"""

from __future__ import annotations

UNKNOWN = "_NODE_NAME_UNKNOWN_"
"""What the graph calls the node of an endpoint it has not yet matched to a node."""


class SourceGuard:
    """Publishers of one input topic, against the one that is expected.

    ``expected``: ``""`` (any one publisher), a node name (``impedance_controller``) or a
    fully qualified one (``/left/impedance_controller``).
    """

    def __init__(self, topic: str, expected: str = ""):
        self.topic = topic
        self.expected = expected
        self.matched = 0  # writers matched with the node's reader, the process's included
        self.local = 0  # writers in the node's own process (intra-process delivery)
        self._dds = 0  # writers matched by DDS
        self.publishers: list[str] = []  # fully qualified node names from the graph
        self.times_present = 0
        self._present = False

    def _is_expected(self, name: str) -> bool:
        if not self.expected:
            return True
        if self.expected.startswith("/"):
            return name == self.expected
        return name.rsplit("/", 1)[-1] == self.expected

    def known(self) -> list[str]:
        """The publishers the graph has named (a new endpoint is briefly unnamed)."""
        return [p for p in self.publishers if UNKNOWN not in p]

    def strangers(self) -> list[str]:
        """The named publishers that are not the expected one (``[]`` without
        ``expected``: the names do not tell which of several is the stranger)."""
        return [p for p in self.known() if not self._is_expected(p)]

    @property
    def present(self) -> bool:
        """A stranger publishes on the topic now."""
        return self._present

    def matched_changed(self, current_count: int) -> bool:
        """A DDS matched event: ``current_count`` writers now. True if presence changed."""
        self._dds = int(current_count)
        self.matched = self._dds + self.local
        return self._update()

    def local_changed(self, count: int) -> bool:
        """``count`` writers in the node's own process, which DDS does not match with its
        reader (:mod:`prr_runtime.intra`). True if presence changed."""
        self.local = int(count)
        self.matched = self._dds + self.local
        return self._update()

    def graph(self, publishers: list[str]) -> bool:
        """The topic's publishers by the graph (fully qualified node names), excluding
        the node's own. True if presence changed."""
        self.publishers = sorted(publishers)
        return self._update()

    def _update(self) -> bool:
        # The matched count is exact and comes first; the graph's names lag it both ways,
        # so they decide only when they agree with it on a single writer.
        single = self.matched == 1 and len(self.known()) == 1
        now = self.matched > 1 or (single and bool(self.strangers()))
        changed = now != self._present
        if now and not self._present:
            self.times_present += 1
        self._present = now
        return changed

    def describe(self) -> str:
        """One line for the log and /diagnostics."""
        names = ", ".join(self.publishers) or "unknown yet"
        want = f"expected {self.expected}" if self.expected else "expected one"
        return f"{self.matched} writers matched on {self.topic} ({want}; publishers: {names})"
