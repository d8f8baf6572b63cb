"""Node processes that end with the launcher that started them.

A launcher that is killed (SIGKILL, an OOM kill, a test's timeout) runs no clean-up: the
node processes it started would run on as orphans, on the same ROS domain, and answer the
next graph's discovery. A launcher starts its nodes with :func:`child_env`; a node process
calls :func:`follow_parent` at start (:func:`prr_runtime.node_tools.take_signals` does), and
Linux's parent-death signal then sends it SIGTERM, which it handles like Ctrl-C.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

PARENT_ENV = "PRR_PARENT_PID"
"""Environment variable: the pid of the launcher a node process must not outlive."""
PR_SET_PDEATHSIG = 1


def child_env(env: dict[str, str] | None = None) -> dict[str, str]:
    """``env`` (default: this process's environment) for a child that must end with this
    process."""
    out = dict(os.environ if env is None else env)
    out[PARENT_ENV] = str(os.getpid())
    return out


def follow_parent() -> bool:
    """Ask for SIGTERM when the launcher named by :data:`PARENT_ENV` ends; if it has ended
    already, send it now. False (and nothing done) without the variable or off Linux.

    The variable is removed, so that processes this one starts do not inherit it.
    """
    pid = os.environ.pop(PARENT_ENV, None)
    if pid is None or not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
        return False
    if os.getppid() != int(pid):  # the launcher died before the request
        os.kill(os.getpid(), signal.SIGTERM)
    return True
