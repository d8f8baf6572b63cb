"""The test session's domain guard sees a process that holds a participant on the domain."""

import os
import subprocess
import sys
import time

from helpers import dds

HOLDER = "import rclpy, time; rclpy.init(); n = rclpy.create_node('holder'); time.sleep(60)"


def test_a_participant_is_seen_with_its_process_and_gone_when_it_ends():
    domain = int(os.environ["ROS_DOMAIN_ID"])
    proc = subprocess.Popen([sys.executable, "-c", HOLDER], env=os.environ.copy())
    try:
        end = time.monotonic() + 30.0
        while proc.pid not in dds.participants(domain):
            assert time.monotonic() < end, "the holder's participant never showed"
            assert proc.poll() is None
            time.sleep(0.05)
        assert dds.in_use(domain)
        assert "holder" in dds.command(proc.pid)
        (ident,) = dds.participants(domain)[proc.pid]
        assert 0 <= ident < dds.MAX_IDS
    finally:
        proc.kill()
        proc.wait()
    assert proc.pid not in dds.participants(domain)
    assert dds.command(proc.pid) == ""
