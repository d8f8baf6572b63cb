"""Which set-point the controller uses for a joint state, and when it gives up: a pure core.

The controller commands every sample it measures, with a set-point of the planner:

- ``lockstep``: the set-point stamped with the same sample. A joint state whose set-point
  has not come waits (``pending``), for as long as the planner is alive; it gets the safe
  state when the planner has been gone for ``timeout`` (wall s), or, before the first
  command, after ``startup_timeout``. A set-point stamped at or behind the last joint state
  that is not the one waiting is stale and dropped (counted, unless it repeats one already
  stored: the planner answering a re-sent sample); if the planner had been declared lost,
  it is waited for again, so that it can catch up.
- ``latest`` (real time): the newest set-point not after the sample; the safe state once
  none has come for ``timeout`` while samples are commanded.

A set-point entry is whatever the node stores for a sample (the controller's desired pose,
twist, acceleration and impedance), or None for one that was invalid: that sample gets the
safe state. Times are monotonic wall seconds, stamps integer ns. The node and the
in-process loop use the same rules; faults and log lines go to the callables given.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

LOCKSTEP, LATEST = "lockstep", "latest"


@dataclasses.dataclass(frozen=True)
class Command:
    """Command sample ``stamp`` from joint positions ``q`` and velocities ``qd`` (the
    node's arrays) with ``setpoint`` (None: the safe state)."""

    stamp: int
    q: Any
    qd: Any
    setpoint: Any


def _ignore(*_args) -> None:
    return None


class SetpointSync:
    """Pairs joint states with set-points; see the module docstring for the rules."""

    def __init__(
        self,
        mode: str,
        timeout: float,
        startup_timeout: float,
        fault: Callable[[str, str], None] = _ignore,
        log: Callable[[str, str], None] = _ignore,
    ):
        if mode not in (LOCKSTEP, LATEST):
            raise ValueError(f"sync mode must be {LOCKSTEP} or {LATEST}, got {mode!r}")
        self.mode = mode
        self.timeout = float(timeout)
        self.startup_timeout = float(startup_timeout)
        self.fault = fault
        self.log = log  # (level "info" | "warning", text)
        self.setpoints: dict[int, Any] = {}
        self.pending: tuple[int, Any, Any, float] | None = None  # stamp, q, qd, wall time
        self.planner_lost = False
        self.commanded = False
        self.setpoint_wall = -float("inf")
        self.newest = -1  # stamp of the newest set-point stored

    # ------------------------------------------------------------------ set-points
    def wants(self, stamp: int, last_js: int) -> bool:
        """Is the set-point of ``stamp`` worth reading? False for one the lockstep no
        longer needs (counted as stale, or the planner answering a re-sent sample)."""
        waiting = self.pending is not None and self.pending[0] == stamp
        if self.mode != LOCKSTEP or stamp > last_js or waiting:
            return True
        if self.planner_lost:  # alive but behind: wait for it again, so it can catch up
            self.planner_lost = False
            self.log(
                "info",
                f"set-points back, {(last_js - stamp) / 1e6:.0f} ms of samples behind "
                f"(stamp {stamp} ns): waiting for them again",
            )
        if stamp != last_js and stamp > self.newest:  # not a repeated answer to a re-send
            self.fault("stale set-point ignored", f"stamp {stamp} ns, sample {last_js} ns done")
        return False

    def store(self, stamp: int, entry: Any, now: float) -> Command | None:
        """Keep the set-point of ``stamp`` (None: invalid); the joint state waiting for it,
        if any, is commanded now."""
        self.setpoints[stamp] = entry
        self.newest = max(self.newest, stamp)
        self.setpoint_wall = now
        if self.planner_lost:
            self.planner_lost = False
            self.log("info", f"set-points back at sample stamp {stamp} ns")
        if self.pending is not None and self.pending[0] == stamp:
            s, q, qd, _ = self.pending
            self.pending = None
            return Command(s, q, qd, entry)
        return None

    # ------------------------------------------------------------------ joint states
    def joint_state(self, stamp: int, q: Any, qd: Any, now: float) -> Command | None:
        """A new joint state of sample ``stamp``: its command now, or None while it waits."""
        if self.mode == LOCKSTEP:
            cmd = None
            if stamp in self.setpoints:
                cmd = Command(stamp, q, qd, self.setpoints[stamp])
            elif self.planner_lost:  # do not wait a timeout per sample for a dead planner
                cmd = Command(stamp, q, qd, None)
            else:
                self.pending = (stamp, q, qd, now)
            self._prune(stamp)
            return cmd
        older = [s for s in self.setpoints if s <= stamp]
        age = now - self.setpoint_wall
        if older and self.commanded and age > self.timeout:  # the planner stopped
            if not self.planner_lost:
                self.planner_lost = True
                self.log(
                    "warning",
                    f"lost the planner's set-points: none for {age:.3f} s at sample stamp "
                    f"{stamp} ns; safe state (zero-g) until they are back",
                )
            return Command(stamp, q, qd, None)
        self._prune(max(older) if older else stamp)
        return Command(stamp, q, qd, self.setpoints[max(older)] if older else None)

    def check(self, now: float, planner_gone_for: float) -> Command | None:
        """The safe state for a waiting sample whose set-point has not come in time.
        ``planner_gone_for``: wall s the planner has been gone by liveliness (0 if alive)."""
        if self.pending is None:
            return None
        if self.commanded and self.mode == LOCKSTEP:  # slow is not gone
            limit, waited = self.timeout, min(planner_gone_for, now - self.pending[3])
        else:
            limit = self.timeout if self.commanded else self.startup_timeout
            waited = now - self.pending[3]
        if waited <= limit:
            return None
        stamp, q, qd, _ = self.pending
        self.pending = None
        self.fault("no set-point in time: safe state", f"sample {stamp} ns")
        if self.commanded and not self.planner_lost:
            self.planner_lost = True
            self.log(
                "warning",
                f"lost the planner's set-points: none for {waited:.3f} s at sample stamp "
                f"{stamp} ns; safe state (zero-g) until they are back",
            )
        return Command(stamp, q, qd, None)

    def _prune(self, stamp: int) -> None:
        for s in [s for s in self.setpoints if s < stamp]:
            del self.setpoints[s]
