"""What a SIGKILLed reader does to its publisher (Fast DDS, shared-memory transport).

    source install/setup.bash && python bench/dds_dead_reader.py [--tries 5]

Each try is its own process. It publishes three estimate-like topics as fast as it can to a
reader process that takes 2 ms per message, SIGKILLs the reader after 2 s, and publishes 6 s
more. It reports the longest ``publish`` after the kill. A try that is still publishing
``--wedge-s`` after it started is reported as wedged: its ``publish`` never returned
(``py-spy dump --native --pid P`` shows where; it was
``SharedMemManager::Port::regenerate_port`` waiting on the dead reader's port lock).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import time

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 101)))


def _types():
    from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped

    return [PoseStamped, TwistStamped, WrenchStamped]


def reader() -> None:
    import rclpy

    from prr_msgs_py.qos import STATE_QOS

    rclpy.init()
    node = rclpy.create_node("dead_reader")
    for i, kind in enumerate(_types()):
        node.create_subscription(
            kind, f"/dead_reader/x{i}", lambda _m: time.sleep(0.002), STATE_QOS
        )
    print("up", flush=True)
    rclpy.spin(node)


def one_try() -> dict:
    import rclpy

    from prr_msgs_py.qos import STATE_QOS

    rclpy.init()
    node = rclpy.create_node("dead_reader_publisher")
    pubs = [
        node.create_publisher(k, f"/dead_reader/x{i}", STATE_QOS) for i, k in enumerate(_types())
    ]
    child = subprocess.Popen([sys.executable, __file__, "--reader"], stdout=subprocess.PIPE)
    child.stdout.readline()
    while any(p.get_subscription_count() < 1 for p in pubs):
        time.sleep(0.01)
    msgs = [p.msg_type() for p in pubs]
    worst, t0, killed = 0.0, time.monotonic(), False
    while time.monotonic() - t0 < 8.0:
        if not killed and time.monotonic() - t0 > 2.0:
            child.send_signal(signal.SIGKILL)
            child.wait()
            killed = True
        t = time.perf_counter()
        for p, m in zip(pubs, msgs, strict=True):
            p.publish(m)
        if killed:
            worst = max(worst, time.perf_counter() - t)
    return {"longest_publish_after_kill_ms": round(worst * 1e3, 1)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tries", type=int, default=5)
    ap.add_argument("--wedge-s", type=float, default=60.0)
    ap.add_argument("--reader", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--try", dest="one", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.reader:
        return reader()
    if a.one:
        return print(json.dumps(one_try()), flush=True)
    tries = []
    for _ in range(a.tries):
        proc = subprocess.Popen([sys.executable, __file__, "--try"], stdout=subprocess.PIPE)
        try:
            out, _ = proc.communicate(timeout=a.wedge_s)
            tries.append(json.loads(out.decode().strip().splitlines()[-1]))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            tries.append({"wedged": True})
        print(tries[-1], flush=True)
    res = {"tries": tries, "wedged": sum(t.get("wedged", False) for t in tries)}
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
