"""Benchmark: what the hardware bridge adds to the loop, measured at the target.

Runs ``udp_device`` (free_motion, 1 kHz wall clock, ``--start-on-command``) against:

1. ``udp``: a bare UDP echo process (parse the state, answer with a command): the floor;
2. ``ros``: ``hardware_bridge`` + an rclpy node that answers every joint state at once
   (what the bridge and two DDS hops add);
3. ``controller``: ``hardware_bridge`` + ``impedance_controller`` (sync latest) holding
   the start pose (the real critical path).

Reports the round trip at the target (state sent -> the command answering it received;
p50/p90/p99, share within one sample), the age of the applied commands in samples and
the bridge's own latencies (receive -> published, command callback -> sent).

    source install/setup.bash && python bench/bridge_latency.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 101)))
os.environ.setdefault("ROS_LOG_DIR", tempfile.mkdtemp(prefix="prr_bench_"))


def udp_echo(port: int, peer_port: int) -> None:
    """Role: answer every state datagram with a zero-torque command."""
    import socket

    from prr_hardware import udp_protocol as p

    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", port))
    seq = 0
    while True:
        data, _ = s.recvfrom(2048)
        m = p.parse_state(data)
        seq += 1
        s.sendto(p.encode_command(seq, m.sample, (0.0, 0.0, 0.0)), ("127.0.0.1", peer_port))


def ros_echo() -> None:
    """Role: answer every joint state with a zero-torque command of the same stamp."""
    import numpy as np
    import rclpy

    from prr_msgs_py import convert, topics
    from prr_runtime.node_tools import publisher, spin_node, subscription

    rclpy.init()
    node = rclpy.create_node("bench_ros_echo")
    pub = publisher(node, topics.JOINT_COMMAND)
    cmd = topics.TOPIC_TYPES[topics.JOINT_COMMAND]()
    zero = np.zeros(3)

    def on_state(msg):
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        pub.publish(convert.torque_command_to_msg(stamp, zero, cmd))

    subscription(node, topics.JOINT_STATES, on_state)
    try:
        spin_node(node)  # the graph's executor
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def hold_setpoint(seconds: float) -> None:
    """Role: one set-point stamped 0 (the start pose), re-sent until killed."""
    import rclpy

    from prr_control.impedance import Impedance
    from prr_msgs_py import convert, topics
    from prr_runtime.node_tools import publisher
    from prr_sim.scenario import load_scenario

    rclpy.init()
    node = rclpy.create_node("bench_hold")
    pub = publisher(node, topics.DESIRED_TRAJECTORY)
    x0 = load_scenario("free_motion").start_pose
    imp = Impedance()  # the controller's nominal impedance
    msg = convert.setpoint_to_msg(
        0, x0, [0.0] * 3, [0.0] * 3, (int(imp.mode), imp.stiffness, imp.damping_ratio)
    )
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end:
            pub.publish(msg)
            rclpy.spin_once(node, timeout_sec=0.2)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def run(kind: str, seconds: float, tmp: Path, bridge_params: dict | None = None) -> dict:
    from helpers import ros

    from prr_experiments.bridge_demo import device_cmd, free_ports

    dev_port, br_port = free_ports(2)
    procs = []
    me = [sys.executable, __file__]
    if kind == "udp":
        procs.append(subprocess.Popen([*me, "--role", "udp", str(br_port), str(dev_port)]))
    else:
        bridge = ros.start(
            "prr_hardware",
            "hardware_bridge",
            {"port": br_port, "peer_port": dev_port, "min_subscribers": 1, **(bridge_params or {})},
            tmp,
        )
        procs.append(bridge)
        if kind == "ros":
            procs.append(subprocess.Popen([*me, "--role", "ros"]))
        else:
            procs.append(
                ros.start(
                    "prr_control",
                    "impedance_controller",
                    {"sync": "latest", "use_sim_time": False},
                    tmp,
                )
            )
            procs.append(subprocess.Popen([*me, "--role", "hold", str(seconds + 30)]))
        time.sleep(4.0)  # discovery
    summary = tmp / f"{kind}.json"
    dev = subprocess.run(
        device_cmd(
            "free_motion",
            dev_port,
            br_port,
            duration=seconds,
            start_on_command=True,
            summary=str(summary),
        ),
        capture_output=True,
        text=True,
        timeout=120 + 3 * seconds,
    )
    for p in procs:
        ros.stop(p)
    s = json.loads(summary.read_text())
    out = {
        "round_trip_us": s["round_trip_us"],
        "within_one_sample": s["within_one_sample"],
        "command_age_p50": s["command_age_p50"],
        "command_age_p99": s["command_age_p99"],
        "zero_torque_steps": s["zero_torque_steps"],
        "steps_per_wall_s": s["steps_per_wall_s"],
        "device_code": dev.returncode,
    }
    if kind != "udp":
        text = ros.output(procs[0])
        line = next((ln for ln in text.splitlines() if ln.startswith("hardware_bridge: ")), "")
        pairs = re.findall(r"(publish|command|round trip) p50 (\d+) p99 (\d+)", line)
        out["bridge_us"] = {k: {"p50": int(a), "p99": int(b)} for k, a, b in pairs}
        out["bridge_trips"] = int(re.search(r"trips (\d+)", line).group(1)) if line else None
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--role", default=None, help=argparse.SUPPRESS)
    ap.add_argument("rest", nargs="*", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.role == "udp":
        return udp_echo(int(a.rest[0]), int(a.rest[1]))
    if a.role == "ros":
        return ros_echo()
    if a.role == "hold":
        return hold_setpoint(float(a.rest[0]))
    tmp = Path(os.environ["ROS_LOG_DIR"])
    res = {kind: run(kind, a.seconds, tmp) for kind in ("udp", "ros", "controller")}
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
