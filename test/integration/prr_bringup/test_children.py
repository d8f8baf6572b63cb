"""A launcher that is killed takes its node processes with it."""

import os
import signal
import subprocess
import sys
import time

import pytest

from prr_bringup.children import die_with_parent

LAUNCHER = """
import subprocess, sys, time
from prr_bringup.children import die_with_parent
child = subprocess.Popen(
    [sys.executable, "-c", "import time; time.sleep(120)"],
    preexec_fn=die_with_parent() if sys.argv[1] == "yes" else None,
)
print(child.pid, flush=True)
time.sleep(120)
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def _orphan_after_kill(guard: str) -> tuple[int, bool]:
    """(child pid, whether it still runs 5 s after its launcher was SIGKILLed)."""
    launcher = subprocess.Popen(
        [sys.executable, "-c", LAUNCHER, guard], stdout=subprocess.PIPE, text=True
    )
    pid = int(launcher.stdout.readline())
    launcher.send_signal(signal.SIGKILL)
    launcher.wait()
    end = time.monotonic() + 5.0
    while _alive(pid) and time.monotonic() < end:
        time.sleep(0.05)
    return pid, _alive(pid)


@pytest.mark.skipif(die_with_parent() is None, reason="no prctl: not Linux")
def test_a_child_ends_when_its_killed_launcher_does():
    _, alive = _orphan_after_kill("yes")
    assert not alive
    pid, alive = _orphan_after_kill("no")  # the control: without it the orphan runs on
    try:
        assert alive
    finally:
        os.kill(pid, signal.SIGKILL)
