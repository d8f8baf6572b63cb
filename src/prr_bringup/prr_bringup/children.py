"""Child processes that end with their launcher.

A launcher that is killed (SIGKILL, an OOM kill, a test's timeout) runs no clean-up: the
node processes it started would run on as orphans, on the same ROS domain, and answer the
next graph's discovery. Linux's parent-death signal ends them instead.
"""

from __future__ import annotations

import ctypes
import functools
import signal
import sys
from collections.abc import Callable

PR_SET_PDEATHSIG = 1


def die_with_parent(sig: int = signal.SIGTERM) -> Callable[[], None] | None:
    """A ``preexec_fn`` for :class:`subprocess.Popen`: the child gets ``sig`` when the
    thread that started it ends (rclpy shuts a node down on SIGTERM as on SIGINT).

    None where there is no ``prctl`` (not Linux): the child then outlives a killed parent.
    The foreign function is looked up here, before the fork, so the child only calls it.
    """
    if not sys.platform.startswith("linux"):
        return None
    prctl = ctypes.CDLL(None, use_errno=True).prctl
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong]
    prctl.restype = ctypes.c_int
    return functools.partial(prctl, PR_SET_PDEATHSIG, int(sig))
