"""A node process started with ``child_env`` ends when its launcher is killed."""

import os
import signal
import subprocess
import sys
import time

from helpers import dds, ros

from prr_runtime.parent import PARENT_ENV

LAUNCHER = """
import subprocess, sys, time
from prr_runtime.parent import child_env
cmd = sys.argv[2:]
env = child_env() if sys.argv[1] == "follow" else None
child = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
print(child.pid, flush=True)
time.sleep(300)
"""
SHUTDOWN_S = 15.0
"""Wall s a node gets to leave after its launcher died (its own shutdown budget is 10 s)."""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _node_after_launcher_kill(mode: str) -> tuple[int, bool]:
    """Start the observer node through a launcher, wait for its participant, SIGKILL the
    launcher; (node pid, whether the node still runs SHUTDOWN_S later)."""
    domain = int(os.environ["ROS_DOMAIN_ID"])
    node = ros.executable("prr_estimation", "momentum_observer")
    launcher = subprocess.Popen(
        [sys.executable, "-c", LAUNCHER, mode, *node], stdout=subprocess.PIPE, text=True
    )
    pid = int(launcher.stdout.readline())
    try:
        ros.wait_for(lambda: pid in dds.participants(domain), 60.0, what="the node's participant")
    finally:
        launcher.send_signal(signal.SIGKILL)
        launcher.wait()
    end = time.monotonic() + SHUTDOWN_S
    while _alive(pid) and time.monotonic() < end:
        time.sleep(0.05)
    return pid, _alive(pid)


def test_a_node_ends_when_its_killed_launcher_does():
    pid, alive = _node_after_launcher_kill("follow")
    if alive:
        os.kill(pid, signal.SIGKILL)
    assert not alive
    pid, alive = _node_after_launcher_kill("plain")  # the control: an orphan runs on
    os.kill(pid, signal.SIGKILL)
    assert alive


def test_a_launcher_gone_before_the_request_ends_the_child_at_once():
    code = (
        "from prr_runtime.parent import follow_parent; follow_parent(); import time; time.sleep(30)"
    )
    env = {**os.environ, PARENT_ENV: "1"}  # not its parent: as if the launcher had died
    r = subprocess.run([sys.executable, "-c", code], env=env, timeout=30)
    assert r.returncode == -signal.SIGTERM
    env.pop(PARENT_ENV)
    r = subprocess.run([sys.executable, "-c", code.replace("30", "0")], env=env, timeout=30)
    assert r.returncode == 0
