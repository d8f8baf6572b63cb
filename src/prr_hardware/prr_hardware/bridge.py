"""Pure core of the ``hardware_bridge`` node: validation, sequencing, stamps, watchdog.

No rclpy and no sockets: the node hands it the datagrams it received (with the sender's
address and the receive time) and the torque commands of the graph, and sends what it
returns. Times are ``time.monotonic()`` seconds; stamps are integer nanoseconds.

Rules (see ``docs/protocol.md`` for the datagrams):

- Only datagrams from the configured peer are looked at; every datagram is validated by
  :func:`prr_hardware.udp_protocol.parse_state`; a reject is counted per reason.
- Sequence numbers: a duplicate or an older one is dropped; a gap is counted (events and
  lost datagrams). Sample counter: never backwards; the same sample again (a target that
  holds its first sample until commanded) is published again with the same stamp.
- Stamps: ``epoch + sample * sample_time``. ``epoch`` is the wall time of the first
  sample aligned down to the sample grid (``stamp_origin = "wall"``) or 0 (``"zero"``),
  so stamps stay on the grid and network jitter never enters them; the graph's nodes get
  ``k = stamp // sample_time``.
- Freshness: the arrival of sample n is expected at ``t_ref + n * sample_time *
  time_scale`` (``time_scale`` 1 for a real target), ``t_ref``
  following the earliest arrivals (and creeping slowly toward later ones, for clock
  drift). A datagram later than ``max_age`` is stale and dropped (a host that stalled
  does not publish what queued up meanwhile). The reference is anchored anew by the
  first new sample after the first datagram or a repeat (a target that holds sample 0
  until it is answered starts its clock then) and after a trip, when only the newest
  queued datagram is used.
- Watchdog: armed by the first forwarded command (the silence is counted from then or
  from the last valid datagram, whichever is later). No valid, fresh datagram for
  ``timeout`` -> tripped: nothing is published (there is nothing fresh), every torque
  command is dropped, and a ``CMD_SAFE_STOP`` datagram goes to the target at once and
  every ``safe_period`` while it stays silent. With ``latch`` the safe stop stays after
  the target is back (fresh states are published again, every command is replaced by a
  safe stop) until :meth:`BridgeCore.rearm`.
- Commands: the sample a command answers is its stamp on the grid; it must be a sample
  the bridge published, not older than one already answered and at most ``max_age`` old.
  Torques are clipped to ``torque_limit`` (counted).
"""

from __future__ import annotations

import collections
import dataclasses
import enum
import math
from collections.abc import Callable, Iterable

import numpy as np

from prr_hardware import udp_protocol as proto
from prr_hardware.udp_protocol import DUPLICATE, OLD, SequenceTracker

FaultSink = Callable[[str, str], None]

REFERENCE_CREEP = 1e-3
"""Fraction of a datagram's lateness by which the arrival reference moves toward it."""


class LatencyHistogram:
    """Streaming p50 / p99 / max of durations [s]: O(1) to add, O(bins) to report.

    Log-spaced bins 1 % wide from 1 us to 100 s (a percentile is the upper edge of its bin,
    so within 1 % above the exact value); the maximum is exact. Reporting costs the same
    after 10 samples or 10^7, so the 1 kHz loop never waits for its statistics.
    """

    LO = 1e-6
    HI = 100.0
    WIDTH = math.log1p(0.01)

    def __init__(self) -> None:
        self.n_bins = math.ceil(math.log(self.HI / self.LO) / self.WIDTH) + 1
        self.counts = np.zeros(self.n_bins, dtype=np.int64)
        self.total = 0
        self.max = 0.0

    def add(self, seconds: float) -> None:
        """Count one duration (negative and non-finite ones are clamped to the ends)."""
        v = float(seconds)
        if not v > self.LO:  # also NaN
            i = 0
        else:
            i = min(self.n_bins - 1, int(math.log(v / self.LO) / self.WIDTH) + 1)
        self.counts[i] += 1
        self.total += 1
        if v > self.max:
            self.max = v

    def percentile(self, q: float) -> float:
        """The ``q`` (0-100) percentile [s]; 0 if empty."""
        if self.total == 0:
            return 0.0
        rank = max(1, math.ceil(q / 100.0 * self.total))
        i = int(np.searchsorted(np.cumsum(self.counts), rank))
        return min(self.max, self.LO * math.exp(i * self.WIDTH))

    def summary_us(self) -> tuple[float, float, float]:
        """``(p50, p99, max)`` in microseconds; zeros if empty."""
        return self.percentile(50) * 1e6, self.percentile(99) * 1e6, self.max * 1e6


class Link(enum.Enum):
    """State of the link to the target."""

    WAITING = "waiting"  # no valid datagram yet
    RUNNING = "running"
    TRIPPED = "tripped"  # the watchdog fired; the target is silent


@dataclasses.dataclass(frozen=True)
class Sample:
    """One validated, fresh sample to publish (SI units, ``JOINT_NAMES`` order).

    ``wrench`` is None when the target sent no valid sensor reading (``STATE_FTS_VALID``
    unset); ``repeat`` is True for the same sample sent again.
    """

    stamp_ns: int
    sample: int
    seq: int
    q: tuple[float, ...]
    qd: tuple[float, ...]
    tau: tuple[float, ...]
    wrench: tuple[float, ...] | None
    flags: int
    repeat: bool


@dataclasses.dataclass(frozen=True)
class Event:
    """Something to log once: ``level`` is ``info``, ``warning`` or ``error``."""

    level: str
    text: str


class _Counts:
    """Fault tally with the interface of ``prr_runtime.node_tools.FaultCounter``."""

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}

    def __call__(self, reason: str, detail: str = "") -> None:
        self.counts[reason] = self.counts.get(reason, 0) + 1

    @property
    def total(self) -> int:
        return sum(self.counts.values())


@dataclasses.dataclass(frozen=True)
class BridgeConfig:
    """Settings of the core (wall seconds unless stated)."""

    sample_time_ns: int = 1_000_000
    timeout: float = 0.02  # no valid datagram for this long: trip
    max_age: float = 0.02  # later datagrams / older commands are dropped (0: no age check)
    safe_period: float = 0.01  # re-send the safe stop while tripped
    latch: bool = True  # keep the safe stop after a trip until rearm()
    stamp_origin: str = "wall"  # "wall" or "zero"
    torque_limit: float = 100.0  # N m; commands are clipped to it
    time_scale: float = 1.0  # wall s per target s: 1 for a real target, > 1 slowed down

    def __post_init__(self):
        if self.sample_time_ns <= 0:
            raise ValueError(f"sample_time_ns must be > 0, got {self.sample_time_ns}")
        if not self.timeout > 0 or not self.safe_period > 0 or not self.max_age >= 0:
            raise ValueError("timeout and safe_period must be > 0, max_age >= 0")
        if self.stamp_origin not in ("wall", "zero"):
            raise ValueError(f"stamp_origin must be 'wall' or 'zero', got {self.stamp_origin!r}")
        if not self.torque_limit > 0:
            raise ValueError(f"torque_limit must be > 0, got {self.torque_limit}")
        if not self.time_scale > 0:
            raise ValueError(f"time_scale must be > 0, got {self.time_scale}")


class BridgeCore:
    """The bridge's logic between datagrams and the graph's messages."""

    def __init__(
        self,
        config: BridgeConfig | None = None,
        peer: tuple[str, int] | None = None,
        faults: FaultSink | None = None,
    ) -> None:
        self.cfg = config or BridgeConfig()
        self.peer = peer
        self.faults = faults if faults is not None else _Counts()
        self.dt_ns = self.cfg.sample_time_ns
        self.dt = self.dt_ns * 1e-9
        self.dt_wall = self.dt * self.cfg.time_scale  # wall s between samples
        self.rx = SequenceTracker()
        self.link = Link.WAITING
        self.armed = False  # a command went out: the watchdog guards the loop
        self.latched = False
        self.epoch_ns: int | None = None
        self.last_sample: int | None = None
        self.last_answered = -1
        self.last_valid: float | None = None  # monotonic s of the last published datagram
        self.last_safe: float = -1e18
        self.t_ref: float | None = None
        self._anchor_next = True
        self.tx_seq = 0
        self.flags = 0
        self.published = 0
        self.repeats = 0
        self.forwarded = 0
        self.safe_sent = 0
        self.trips = 0
        self.trip_delays: collections.deque[float] = collections.deque(maxlen=1000)
        """s from the last valid datagram (or the arming) to each trip, the last 1000."""

    # ------------------------------------------------------------------ state datagrams
    def on_datagrams(
        self, batch: Iterable[tuple[bytes, tuple]], now: float, wall_ns: int
    ) -> tuple[list[Sample], list[Event]]:
        """Datagrams received together (oldest first), at monotonic ``now`` and wall ``wall_ns``.

        Returns the samples to publish, in order, and the events to log.
        """
        events: list[Event] = []
        valid: list[proto.StateDatagram] = []
        for data, addr in batch:
            msg = self._validate(data, addr)
            if msg is not None:
                valid.append(msg)
        if not valid:
            return [], events
        if self.link is Link.TRIPPED:
            # the link was down: only the newest queued datagram is current
            newest = max(valid, key=lambda m: m.seq)
            for m in valid:
                if m is not newest:
                    self.faults(
                        "stale datagram dropped", f"queued while the link was down (seq {m.seq})"
                    )
            valid = [newest]
        out: list[Sample] = []
        for msg in valid:
            s = self._accept(msg, now, wall_ns, events)
            if s is not None:
                out.append(s)
        return out, events

    def _validate(self, data: bytes, addr) -> proto.StateDatagram | None:
        if self.peer is not None and (addr is None or tuple(addr[:2]) != self.peer):
            self.faults("datagram from a foreign sender dropped", f"{addr}, peer is {self.peer}")
            return None
        try:
            msg = proto.parse_state(data)
        except proto.ProtocolError as exc:
            self.faults(f"rejected datagram: {exc.reason}", exc.detail)
            return None
        if msg.sample_time_ns != self.dt_ns:
            self.faults(
                "rejected datagram: sample time mismatch",
                f"target {msg.sample_time_ns} ns, bridge {self.dt_ns} ns",
            )
            return None
        return msg

    def _accept(
        self, msg: proto.StateDatagram, now: float, wall_ns: int, events: list[Event]
    ) -> Sample | None:
        verdict = self.rx.check(msg.seq)
        if verdict == DUPLICATE:
            self.faults("duplicate datagram dropped", f"seq {msg.seq}")
            return None
        if verdict == OLD:
            self.faults("old datagram dropped", f"seq {msg.seq} after {self.rx.last}")
            return None
        repeat = False
        if self.last_sample is not None:
            if msg.sample < self.last_sample:
                self.faults(
                    "rejected datagram: sample counter went back",
                    f"sample {msg.sample} after {self.last_sample} (seq {msg.seq})",
                )
                return None
            repeat = msg.sample == self.last_sample
        recovering = self.link is not Link.RUNNING
        first = self.t_ref is None
        if recovering or repeat or first or self._anchor_next:
            # (re)anchor the arrival reference; after the first datagram and after a repeat
            # the next new sample anchors it again: a target that held its sample until it
            # was answered starts its clock only then
            self.t_ref = now - msg.sample * self.dt_wall
            self._anchor_next = first or repeat
        else:
            late = now - (self.t_ref + msg.sample * self.dt_wall)
            if late < 0.0:
                self.t_ref += late
            else:
                if self.cfg.max_age > 0 and late > self.cfg.max_age:
                    self.faults(
                        "stale datagram dropped",
                        f"sample {msg.sample} arrived {late * 1e3:.1f} ms late",
                    )
                    return None
                self.t_ref += REFERENCE_CREEP * late
        if self.epoch_ns is None:
            aligned = 0 if self.cfg.stamp_origin == "zero" else (wall_ns // self.dt_ns) * self.dt_ns
            self.epoch_ns = max(aligned - msg.sample * self.dt_ns, 0)
            events.append(
                Event(
                    "info",
                    f"first sample {msg.sample} from the target; stamp epoch {self.epoch_ns} ns "
                    f"({self.cfg.stamp_origin})",
                )
            )
        if self.link is Link.TRIPPED:
            events.append(
                Event(
                    "warning" if self.latched else "info",
                    f"target back at sample {msg.sample}"
                    + (
                        "; safe stop latched until rearm"
                        if self.latched
                        else "; commands forwarded again"
                    ),
                )
            )
        self.link = Link.RUNNING
        self._flag_events(msg.flags, events)
        self.last_sample = msg.sample
        self.last_valid = now
        self.published += 1
        self.repeats += repeat
        return Sample(
            stamp_ns=self.epoch_ns + msg.sample * self.dt_ns,
            sample=msg.sample,
            seq=msg.seq,
            q=msg.q,
            qd=msg.qd,
            tau=msg.tau,
            wrench=msg.wrench if msg.fts_valid else None,
            flags=msg.flags,
            repeat=repeat,
        )

    def _flag_events(self, flags: int, events: list[Event]) -> None:
        changed = flags ^ self.flags
        self.flags = flags
        for bit, text in (
            (proto.STATE_DEVICE_FAULT, "target reports a device fault"),
            (proto.STATE_COMMAND_TIMEOUT, "target reports its command timeout (zero torque)"),
            (proto.STATE_SAFE_STOP, "target is in the safe stop"),
        ):
            if changed & bit:
                on = bool(flags & bit)
                level = "warning" if on and bit != proto.STATE_SAFE_STOP else "info"
                events.append(Event(level, text if on else f"cleared: {text}"))

    def stamp_of(self, sample: int) -> int:
        """Stamp (ns) of a sample counter (after the first sample)."""
        if self.epoch_ns is None:
            raise RuntimeError("no sample yet")
        return self.epoch_ns + sample * self.dt_ns

    # ------------------------------------------------------------------ commands
    def on_command(self, stamp_ns: int, tau: Iterable[float], now: float) -> bytes | None:
        """The datagram to send for a torque command of the graph, or None (counted)."""
        if self.epoch_ns is None or self.last_sample is None:
            self.faults("torque command before the first sample dropped", f"stamp {stamp_ns} ns")
            return None
        offset = stamp_ns - self.epoch_ns
        if offset < 0 or offset % self.dt_ns:
            self.faults(
                "rejected torque command: stamp not a published sample", f"stamp {stamp_ns} ns"
            )
            return None
        n = offset // self.dt_ns
        if n > self.last_sample:
            self.faults(
                "future torque command dropped", f"sample {n} > last published {self.last_sample}"
            )
            return None
        if n < self.last_answered:
            self.faults(
                "stale torque command dropped", f"sample {n} < answered {self.last_answered}"
            )
            return None
        if self.cfg.max_age > 0 and (self.last_sample - n) * self.dt_wall > self.cfg.max_age:
            self.faults(
                "stale torque command dropped",
                f"answers sample {n}, {self.last_sample - n} samples old",
            )
            return None
        if self.link is Link.TRIPPED:
            self.faults("torque command dropped while tripped", f"sample {n}")
            return None
        if self.latched:
            self.last_answered = n
            return self._safe(n, now)
        lim = self.cfg.torque_limit
        values = [float(t) for t in tau]
        clipped = [min(max(t, -lim), lim) for t in values]
        if clipped != values:
            self.faults("torque command clipped", f"sample {n}: {values} beyond {lim} N m")
        try:
            data = proto.encode_command(self._next_seq(), n, clipped)
        except proto.ProtocolError as exc:
            self.faults(f"rejected torque command: {exc.reason}", exc.detail)
            return None
        self.last_answered = n  # only a command that is sent moves the gate
        if not self.armed:  # the loop is closed from now on: the target must keep sending
            self.armed = True
            self.last_valid = max(self.last_valid or now, now)
        self.forwarded += 1
        return data

    def _next_seq(self) -> int:
        self.tx_seq += 1
        return self.tx_seq

    def safe_stop(self, now: float) -> bytes | None:
        """A safe-stop datagram answering the last sample (None before the first sample)."""
        if self.last_sample is None:
            return None
        return self._safe(self.last_sample, now)

    def _safe(self, sample: int, now: float) -> bytes:
        self.last_safe = now
        self.safe_sent += 1
        return proto.encode_command(self._next_seq(), sample, (0.0, 0.0, 0.0), proto.CMD_SAFE_STOP)

    # ------------------------------------------------------------------ watchdog
    def poll(self, now: float) -> tuple[bytes | None, list[Event]]:
        """Run the watchdog; returns a safe-stop datagram to send (or None) and events."""
        events: list[Event] = []
        if (
            self.link is Link.RUNNING
            and self.armed
            and self.last_valid is not None
            and now - self.last_valid > self.cfg.timeout
        ):
            silent = now - self.last_valid
            self.link = Link.TRIPPED
            self.trips += 1
            self.trip_delays.append(silent)
            self.latched = self.latched or self.cfg.latch
            events.append(
                Event(
                    "error",
                    f"watchdog: no valid datagram for {silent * 1e3:.1f} ms (timeout "
                    f"{self.cfg.timeout * 1e3:.1f} ms) after sample {self.last_sample}: "
                    "tripped, publishing nothing, commanding the safe stop",
                )
            )
            return self._safe(self.last_sample or 0, now), events
        if self.link is Link.TRIPPED and now - self.last_safe >= self.cfg.safe_period:
            return self._safe(self.last_sample or 0, now), events
        return None, events

    def next_wakeup(self, now: float) -> float:
        """Seconds until :meth:`poll` may have something to do (at most 0.1)."""
        if self.link is Link.RUNNING and self.armed and self.last_valid is not None:
            left = self.last_valid + self.cfg.timeout - now
        elif self.link is Link.TRIPPED:
            left = self.last_safe + self.cfg.safe_period - now
        else:
            left = 0.1
        return min(max(left, 1e-4), 0.1)

    def rearm(self) -> tuple[bool, str]:
        """Release a latched safe stop; only while the target is back (RUNNING)."""
        if not self.latched:
            return False, "not latched"
        if self.link is not Link.RUNNING:
            return False, f"target not running ({self.link.value})"
        self.latched = False
        return True, f"re-armed at sample {self.last_sample}: commands forwarded again"

    # ------------------------------------------------------------------ counters
    def stats(self) -> dict[str, int | float | str]:
        """Counters for diagnostics (faults are in ``faults.counts``)."""
        return {
            "link": self.link.value,
            "latched": int(self.latched),
            "armed": int(self.armed),
            "last_sample": -1 if self.last_sample is None else self.last_sample,
            "published": self.published,
            "repeated_samples": self.repeats,
            "forwarded_commands": self.forwarded,
            "safe_stops_sent": self.safe_sent,
            "trips": self.trips,
            "rx_accepted": self.rx.accepted,
            "rx_duplicates": self.rx.duplicates,
            "rx_old": self.rx.old,
            "rx_gaps": self.rx.gaps,
            "rx_lost": self.rx.lost,
            "epoch_ns": -1 if self.epoch_ns is None else self.epoch_ns,
            "target_flags": self.flags,
        }
