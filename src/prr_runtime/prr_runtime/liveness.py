"""Is an awaited neighbour there? DDS liveliness of its topics, and how long it has been gone.

In lockstep a node waits for its neighbour's message of the current sample, for as long as
that takes: a loaded host makes the neighbour slow, not absent, and a wall-clock timeout
would turn slowness into a different run. A neighbour is *gone* when none of the writers of
one of its topics is alive by DDS liveliness (:data:`prr_msgs_py.qos.LEASE`): its process
died or stopped, or it asserts nothing because it is itself waiting on a neighbour that is
gone (:class:`Liveliness` is also what a node asks before it asserts its own writers).
A waiting node gives up only when the neighbour has been gone for its timeout.

A topic delivered inside the process (:mod:`prr_runtime.intra`) has a publisher that DDS
does not match with the subscriber's reader; it lives as long as the subscriber, so that
topic always counts as alive.

Pure Python: the nodes feed it liveliness events; unit-tested without ROS.
"""

from __future__ import annotations

from collections.abc import Iterable


class Liveliness:
    """Liveliness of the writers of the topics one neighbour publishes.

    ``topics``: the neighbour's topics; it is alive while every one of them has an alive
    writer. ``now`` arguments are monotonic wall seconds.
    """

    def __init__(self, topics: Iterable[str], now: float):
        self.alive_writers = {t: 0 for t in topics}
        self.local: set[str] = set()
        self._gone_since: float | None = now  # nothing matched yet
        self.times_gone = 0

    def changed(self, topic: str, alive_count: int, now: float) -> None:
        """A DDS liveliness event of ``topic``: ``alive_count`` writers alive now."""
        was = self.alive()
        self.alive_writers[topic] = int(alive_count)
        self._update(was, now)

    def delivered_locally(self, topic: str, now: float) -> None:
        """``topic`` comes from a publisher of this process from now on."""
        was = self.alive()
        self.local.add(topic)
        self._update(was, now)

    def _update(self, was: bool, now: float) -> None:
        is_ = self.alive()
        if was and not is_:
            self._gone_since = now
            self.times_gone += 1
        elif is_:
            self._gone_since = None

    def alive(self) -> bool:
        """Every topic of the neighbour has an alive writer (or a local publisher)."""
        return all(n > 0 or t in self.local for t, n in self.alive_writers.items())

    def gone_for(self, now: float) -> float:
        """Wall s since the neighbour was last alive (0 while it is)."""
        return 0.0 if self._gone_since is None else now - self._gone_since
