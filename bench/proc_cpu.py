"""CPU time of running processes, read from ``/proc`` while a benchmark runs.

:class:`CpuWatch` polls the user + system CPU time of the processes whose command line
holds a given text (a container's plugin names, say) every ``period`` wall s, in a thread.
:meth:`CpuWatch.per_sample` turns the steady part of a run into CPU s per sample: the
slope of CPU time over wall time in the middle of the stepping, divided by the samples per
wall s the plant reported.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

_TICK = os.sysconf("SC_CLK_TCK")


def _cpu_s(pid: int) -> float | None:
    """User + system CPU s of ``pid`` (threads included), or None once it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / _TICK  # utime, stime (fields 14, 15)


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


class CpuWatch:
    """Poll the CPU time of processes by command-line text, ``{name: text}``."""

    def __init__(self, match: dict[str, str], period: float = 0.1) -> None:
        self.match = match
        self.period = period
        self.series: dict[str, list[tuple[float, float]]] = {n: [] for n in match}
        self._pids: dict[str, int] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> CpuWatch:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()

    def _find(self) -> None:
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            pid = int(entry.name)
            if pid == os.getpid() or pid in self._pids.values():
                continue
            line = _cmdline(pid)
            for name, text in self.match.items():
                if name not in self._pids and text in line and "python" in line:
                    self._pids[name] = pid

    def _run(self) -> None:
        while not self._stop.is_set():
            if len(self._pids) < len(self.match):
                self._find()
            now = time.monotonic()
            for name, pid in self._pids.items():
                cpu = _cpu_s(pid)
                if cpu is not None:
                    self.series[name].append((now, cpu))
            self._stop.wait(self.period)

    def busy_until(self, name: str, span: float = 0.5) -> float | None:
        """The last monotonic time at which process ``name`` used more than half of its
        highest CPU rate over ``span`` wall s: the end of its stepping, before shutdown."""
        s = self.series[name]
        rates = []
        j = 0
        for t, c in s:
            while s[j][0] < t - span:
                j += 1
            if t - s[j][0] >= 0.5 * span:
                rates.append((t, (c - s[j][1]) / (t - s[j][0])))
        if not rates:
            return None
        top = max(r for _, r in rates)
        return max(t for t, r in rates if r > 0.5 * top)

    def per_sample(
        self, name: str, rate: float, samples: int, end: float | None = None
    ) -> float | None:
        """CPU s per sample of process ``name``: its CPU time's slope over the middle of
        the stepping (``samples`` steps at ``rate`` per wall s, ending at ``end``, by
        default :meth:`busy_until` of ``name``): from 60 % to 10 % of it before the end,
        divided by ``rate``; None without enough points."""
        s = self.series[name]
        if len(s) < 4 or rate <= 0:
            return None
        end = self.busy_until(name) if end is None else end
        if end is None:
            return None
        stepping = samples / rate
        window = [(t, c) for t, c in s if end - 0.6 * stepping <= t <= end - 0.1 * stepping]
        if len(window) < 3 or window[-1][0] - window[0][0] <= 0:
            return None
        (t0, c0), (t1, c1) = window[0], window[-1]
        return (c1 - c0) / (t1 - t0) / rate
