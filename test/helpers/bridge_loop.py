"""The 1 kHz loop of hardware_bridge + udp_device + impedance_controller (sync latest) on
the wall clock, the test process as the planner (``run_loop``), and the measured load rule
of the 1 kHz bridge tests (``host_keeps_real_time``). See
``test/integration/prr_hardware/test_bridge_loop.py``."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor

from helpers import ros
from prr_bringup.graph import executable_path
from prr_experiments.bridge_demo import free_ports
from prr_msgs_py import convert, topics
from prr_msgs_py.commands import Impedance
from prr_runtime.node_tools import publisher
from prr_sim.scenario import load_scenario

AMPLITUDE = 0.04  # m, peak to peak along x
FREQ = 0.5  # Hz
LAG_NS = 50_000_000  # set-points stamped this far behind the wall clock
PERIOD = 0.005  # s between set-points
REST_NS = 200_000_000  # at rest this long after the device's first sample
SOURCE = "setpoint_source"
"""This process's node, the planner's stand-in: the controller expects its set-points from it
(and would take any other writer for a stranger)."""
DT_NS = 1_000_000

_IMP = Impedance()
NOMINAL = (int(_IMP.mode), _IMP.stiffness, _IMP.damping_ratio)
"""The controller's nominal impedance (what it used for a set-point without one)."""


def desired(t: float, x0: np.ndarray):
    """x0 + A (1 - cos wt) / 2 along x from t = 0 (at rest before): pose, twist, acceleration."""
    w = 2 * math.pi * FREQ
    if t <= 0:
        return x0.copy(), np.zeros(3), np.zeros(3)
    x = x0 + np.array([0.5 * AMPLITUDE * (1 - math.cos(w * t)), 0.0, 0.0])
    xd = np.array([0.5 * AMPLITUDE * w * math.sin(w * t), 0.0, 0.0])
    xdd = np.array([0.5 * AMPLITUDE * w * w * math.cos(w * t), 0.0, 0.0])
    return x, xd, xdd


def device(tmp: Path, dev_port: int, br_port: int, duration: float, **opts):
    cmd = [
        sys.executable,
        str(executable_path("prr_sim", "udp_device")),
        "--scenario",
        "free_motion",
        "--port",
        str(dev_port),
        "--peer-port",
        str(br_port),
        "--duration",
        str(duration),
        "--start-on-command",
        "--log",
        str(tmp / "device.npz"),
        "--summary",
        str(tmp / "device.json"),
    ]
    for k, v in opts.items():
        flag = f"--{k.replace('_', '-')}"
        cmd += [flag] if v is True else [flag, str(v)]
    out = open(tmp / "udp_device.out", "w")
    return subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)


def run_loop(tmp: Path, duration: float = 3.0, record: bool = False, **device_opts) -> dict:
    """Run the loop once; returns the device summary and log, the bridge output, set-points
    and (``record``) the joint states received here as (monotonic s, stamp ns, wall ns)."""
    tmp.mkdir(parents=True, exist_ok=True)
    os.environ["ROS_LOG_DIR"] = str(tmp)
    dev_port, br_port = free_ports(2)
    x0 = load_scenario("free_motion").start_pose
    bridge = ros.start(
        "prr_hardware",
        "hardware_bridge",
        {"port": br_port, "peer_port": dev_port, "min_subscribers": 2},  # controller, us
        tmp,
    )
    ctl = ros.start(
        "prr_control",
        "impedance_controller",
        {"sync": "latest", "use_sim_time": False, "expected_setpoint_publisher": SOURCE},
        tmp,
    )
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node(SOURCE, context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    pub = publisher(node, topics.DESIRED_TRAJECTORY)
    sent: list[tuple[int, np.ndarray]] = []
    received: list[tuple[float, int, int]] = []
    motion_start: list[int] = []  # the stamp (ns) REST_NS after the device's first sample

    def on_joint_state(m) -> None:
        stamp = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
        if not motion_start:
            motion_start.append(stamp + REST_NS)
        if record:
            received.append((time.monotonic(), stamp, time.time_ns()))

    node.create_subscription(
        topics.TOPIC_TYPES[topics.JOINT_STATES],
        topics.JOINT_STATES,
        on_joint_state,
        topics.TOPIC_QOS[topics.JOINT_STATES],
    )

    def publish_setpoint():
        stamp = ((time.time_ns() - LAG_NS) // DT_NS) * DT_NS
        t = (stamp - motion_start[0]) * 1e-9 if motion_start else 0.0
        x, xd, xdd = desired(t, x0)
        pub.publish(convert.setpoint_to_msg(stamp, x, xd, xdd, NOMINAL))
        sent.append((stamp, x))

    dev = None
    try:
        ros.wait_for(
            lambda: (
                node.count_subscribers(topics.JOINT_STATES) >= 2  # the controller and us
                and node.count_subscribers(topics.JOINT_COMMAND) >= 1
                and pub.get_subscription_count() >= 1
            ),
            30.0,
            lambda: ex.spin_once(timeout_sec=0.01),
            "bridge and controller",
        )
        for _ in range(10):  # the controller has set-points before the loop starts
            publish_setpoint()
            ex.spin_once(timeout_sec=0.005)
        node.create_timer(PERIOD, publish_setpoint)
        dev = device(tmp, dev_port, br_port, duration, **device_opts)
        ros.wait_for(
            lambda: dev.poll() is not None,
            60.0 + 3 * duration,
            lambda: ex.spin_once(timeout_sec=0.01),
            "the device to finish",
        )
    finally:
        if dev is not None and dev.poll() is None:
            dev.kill()
        ros.stop(ctl)
        ros.stop(bridge)
        node.destroy_node()
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)
    summary = json.loads((tmp / "device.json").read_text())
    log = dict(np.load(tmp / "device.npz"))
    text = ros.output(bridge)
    epoch = int(re.search(r"stamp epoch (\d+) ns", text).group(1))
    return {
        "summary": summary,
        "log": log,
        "bridge": text,
        "epoch": epoch,
        "sent": sent,
        "received": received,
    }


def tracking_error(res: dict) -> np.ndarray:
    """|x_true - x_d| (m) per sample, x_d the newest set-point not after the sample."""
    st = np.array([s for s, _ in res["sent"]])
    xs = np.array([x for _, x in res["sent"]])
    log = res["log"]
    stamp = res["epoch"] + log["sample"] * DT_NS
    i = np.searchsorted(st, stamp, side="right") - 1
    ok = i >= 0
    return np.linalg.norm(log["x_true"][ok, :2] - xs[i[ok], :2], axis=1)


def trips_while_running(res: dict) -> list[int]:
    """Samples after which the bridge tripped while the device was still running."""
    last = res["summary"]["steps"]
    after = [int(m) for m in re.findall(r"watchdog: .* after sample (\d+)", res["bridge"])]
    return [s for s in after if s < last - 1]


def report(name: str, res: dict, err: np.ndarray) -> str:
    s = res["summary"]
    line = next((ln for ln in res["bridge"].splitlines() if ln.startswith("hardware_bridge: ")), "")
    return (
        f"{name}: {s['steps']} steps, {s['steps_per_wall_s']:.0f} per wall s, overruns "
        f"{s['overruns']}, zero-torque steps {s['zero_torque_steps']}, command age p50 "
        f"{s['command_age_p50']} p99 {s['command_age_p99']} samples, links {s['link_out']} "
        f"{s['link_in']}; tracking error rms {np.sqrt(np.mean(err**2)) * 1e3:.2f} mm, max "
        f"{err.max() * 1e3:.2f} mm; trips while running {trips_while_running(res)}\n  {line}"
    )


AGE_P99 = 8
"""Samples: the oldest command (p99) a stable loop applies, the lossy one included."""
JITTER_S = 0.002
"""The lossy run's delay jitter on each link (s)."""
LOSSY_AGE = 2 * round(JITTER_S * 1e9 / DT_NS) + 1
"""Samples the lossy links add to a command's age: the jitter each way, and one drop."""


def host_keeps_real_time(res: dict) -> str:
    """Why the undisturbed run shows the host cannot close a 1 kHz loop with room for the
    lossy links ('' if it can)."""
    s = res["summary"]
    if s["overruns"] or s["command_age_p99"] is None or s["command_age_p99"] > AGE_P99 - LOSSY_AGE:
        return (
            f"host too loaded for a 1 kHz real-time test: undisturbed run had overruns "
            f"{s['overruns']}, command age p99 {s['command_age_p99']} samples, round trip p50 "
            f"{s['round_trip_us']['p50']:.0f} us"
        )
    return ""
