"""Fault injection: kill a node of the running graph (SIGKILL) and check the safe state.

The whole graph of config/graph.yaml runs in lockstep; after 300 commanded samples (the
classifier: 100) one node is killed. Expected, and asserted:

- observer or planner killed: the controller commands the safe state (zero-g: zero torque
  for this horizontal robot) within its set-point timeout once the planner's liveliness
  is lost (a lease after the kill, two for the observer: the planner stops asserting its
  writer once its own input is gone), says it lost the planner's set-points, and keeps
  answering every sample at once; the planner / classifier say they
  lost the observer's estimates;
- controller killed: the plant applies zero torque within its lockstep timeout and says so;
- classifier killed before the contact (strategy retraction + opening, which needs the
  class): the planner degrades to retraction only, says so, and still reacts;
- observer stopped (SIGSTOP) for 100 safe-state samples, then resumed: the lockstep
  controller waits for the planner again, and the contact is released as undisturbed.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
import yaml
from helpers import ros
from rclpy.executors import SingleThreadedExecutor

from prr_bringup.graph import executable_path, load_graph, share_dir
from prr_model.params import load_params
from prr_msgs_py import convert, topics, wire
from prr_msgs_py.qos import LEASE
from prr_runtime.node_tools import UP_LINE

SAMPLE_NS = round(load_params().sample_time * 1e9)
SETPOINT_TIMEOUT = yaml.safe_load(
    (share_dir("prr_control") / "config" / "impedance_controller.yaml").read_text()
)["impedance_controller"]["ros__parameters"]["setpoint_timeout"]


def _start(spec, log_dir):
    cmd = [sys.executable, str(executable_path(spec.package, spec.executable)), *spec.ros_args()]
    path = log_dir / f"{spec.executable}.out"
    proc = subprocess.Popen(cmd, stdout=open(path, "w"), stderr=subprocess.STDOUT)
    proc.log_path = path
    return proc


@pytest.fixture
def listener():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("kill_test_listener", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    cmds: list[tuple[float, int, np.ndarray]] = []
    heard = {"classifications": 0, "events": []}

    # classifications counted and commands decoded the graph's fast way (raw bytes, the
    # fixed layout), so that this listener keeps up with the graph it times
    def on_classification(_data: bytes):
        heard["classifications"] += 1

    def on_event(msg):
        heard["events"].append(convert.event_from_msg(msg).kind)

    node.create_subscription(
        topics.TOPIC_TYPES[topics.PLANNER_EVENTS],
        topics.PLANNER_EVENTS,
        on_event,
        topics.TOPIC_QOS[topics.PLANNER_EVENTS],
    )

    node.create_subscription(
        topics.TOPIC_TYPES[topics.CLASSIFICATION],
        topics.CLASSIFICATION,
        on_classification,
        topics.TOPIC_QOS[topics.CLASSIFICATION],
        raw=True,
    )

    def on_cmd(data: bytes):
        stamp, tau = convert.torque_command_from_msg(wire.TORQUE_COMMAND.message(data))
        cmds.append((time.monotonic(), stamp, tau))

    node.create_subscription(
        topics.TOPIC_TYPES[topics.JOINT_COMMAND],
        topics.JOINT_COMMAND,
        on_cmd,
        topics.TOPIC_QOS[topics.JOINT_COMMAND],
        raw=True,
    )
    yield ex, cmds, heard
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)


def _run_and_kill(
    listener,
    tmp_path,
    victim: str,
    scenario: str,
    kill_after: int,
    over=None,
    until=None,
    stall: int = 0,
    safe: int = 0,
):
    """Kill ``victim`` after ``kill_after`` commands heard here (``stall`` > 0: SIGSTOP it
    instead, and SIGCONT once ``stall`` safe-state commands are heard). Listen 3 wall s
    more, until ``safe`` safe-state commands are heard (or 20 wall s from the kill), and
    until the planner event ``until`` (if given) is heard or a command stamped 5 simulated
    s is (a loaded host can run the 7 processes at a few hundred samples per s, and can
    starve a node past its neighbours' wall-clock timeouts). The plant starts when the other
    nodes are up, so the classifier is heard from the first samples (it is not one of the
    plant's ``min_subscribers``), and the kill waits until this listener has heard it too.
    Returns the kill's monotonic and system time, the commands heard before it, all the
    commands heard, and every node's log."""
    ex, cmds, heard = listener
    overrides = {"mujoco_plant": {"duration": 0.0, "min_subscribers": 2}, **(over or {})}
    specs = load_graph(scenario, overrides, compose=False)  # each node its own process
    spin = lambda: ex.spin_once(timeout_sec=0.01)  # noqa: E731
    procs = {s.executable: _start(s, tmp_path) for s in specs if s.executable != "mujoco_plant"}
    try:
        ros.wait_for(
            lambda: all(UP_LINE in p.log_path.read_text() for p in procs.values()),
            120.0,
            spin,
            "the nodes to come up",
        )
        plant = next(s for s in specs if s.executable == "mujoco_plant")
        procs["mujoco_plant"] = _start(plant, tmp_path)
        ros.wait_for(
            lambda: len(cmds) > kill_after and heard["classifications"] > 0,
            120.0,
            spin,
            f"{kill_after} commands and a classification",
        )
        procs[victim].send_signal(signal.SIGSTOP if stall else signal.SIGKILL)
        t_kill, t_kill_wall = time.monotonic(), time.time()
        n_kill = len(cmds)
        if stall:
            ros.wait_for(
                lambda: _safe_count(cmds[n_kill:]) >= stall,
                60.0,
                spin,
                f"{stall} safe-state commands",
            )
            procs[victim].send_signal(signal.SIGCONT)

        ros.wait_for(
            lambda: (
                time.monotonic() > t_kill + 3.0
                and (until is None or until in heard["events"] or cmds[-1][1] >= 5e9)
                and (_safe_count(cmds[n_kill:]) >= safe or time.monotonic() > t_kill + 20.0)
            ),
            120.0,
            spin,
            f"the planner event {until!r}" if until else "3 s",
        )
    finally:
        for p in procs.values():
            ros.stop(p)
    logs = {n: p.log_path.read_text() for n, p in procs.items()}
    return t_kill, t_kill_wall, n_kill, cmds, logs


def _safe_count(cmds) -> int:
    """How many of these (time, stamp, torque) commands are the safe state (zero torque)."""
    return sum(np.all(tau == 0.0) for _, _, tau in cmds)


def _all_logs(logs: dict[str, str]) -> str:
    """Every node's log, one after the other, for a failure message."""
    return "\n".join(f"--- {n}\n{text}" for n, text in logs.items())


def _first_log_time(log: str, text: str) -> float:
    """System time (s) of the first line of a node's log that holds ``text``."""
    line = next(line for line in log.splitlines() if text in line)
    return float(re.search(r"\[(\d+\.\d+)\]", line).group(1))


@pytest.mark.parametrize("victim", ["momentum_observer", "reactive_planner"])
def test_killing_an_upstream_node_brings_the_safe_state(listener, tmp_path, victim):
    t_kill, t_kill_wall, n_kill, cmds, logs = _run_and_kill(
        listener, tmp_path, victim, "free_motion", 300, safe=101
    )
    after = cmds[n_kill:]
    safe = [(t, s) for t, s, tau in after if np.all(tau == 0.0)]
    assert safe, f"no safe-state command after killing {victim}"
    heard = safe[0][0] - t_kill
    ctl = logs["impedance_controller"]
    took = _first_log_time(ctl, "safe state") - t_kill_wall
    lost = re.search(r"lost the planner's set-points: none for (\d+\.\d+) s", ctl)
    assert lost, f"the controller did not say it lost the planner:\n{ctl}"
    waited = float(lost[1])
    # in lockstep the plant steps only on a command: the robot runs on the set-points in
    # flight (the planner works one sample ahead), then waits. Counted from the last command
    # this listener had heard at the kill, so its lag adds to the 1 or 2 seen; a controller
    # that went on with stale set-points would command hundreds.
    ran_on = round((safe[0][1] - cmds[n_kill - 1][1]) / SAMPLE_NS) - 1
    print(
        f"{victim} killed: safe state {took * 1e3:.0f} ms later, of which the controller "
        f"waited {waited * 1e3:.0f} ms for the set-point; heard {heard * 1e3:.0f} ms; "
        f"{ran_on} samples commanded after the kill"
    )
    assert ran_on <= 20
    assert SETPOINT_TIMEOUT <= waited < SETPOINT_TIMEOUT + 0.5  # checked every 10 ms
    # before the sample reached the controller: up to 1 s (the whole took 1.5 s once in CI
    # and once here; the suspect is Fast DDS's 1 s health check of the dead reader's
    # shared-memory port holding the plant's publish, README), plus a loaded host's
    # delays. The controller's own log line, not this listener's lag.
    # and before the controller saw the planner gone: one liveliness lease per node between
    # the victim and the controller (the planner stops asserting once the observer is
    # gone), plus the planner's assertion period
    hops = 2 if victim == "momentum_observer" else 1
    assert took - waited < 1.0 + 0.5 + hops * LEASE + LEASE / 5
    # after the first timeout the controller answers at once: many safe samples, all zero
    # (waiting a timeout for each, it would answer 40 in the 20 s the listener waits for
    # 101 safe samples: the first and 100 later)
    t_first = safe[0][0]
    later = [tau for t, _, tau in after if t > t_first]
    assert len(later) >= 100 and all(np.all(tau == 0.0) for tau in later)
    if victim == "momentum_observer":
        assert "lost the observer's estimates" in logs["reactive_planner"]
        assert "lost the observer's estimates" in logs["clamping_classifier"]


def test_killing_the_controller_brings_zero_torque(listener, tmp_path):
    *_, n_kill, cmds, logs = _run_and_kill(
        listener, tmp_path, "impedance_controller", "free_motion", 300
    )
    assert len(cmds) - n_kill < 5  # nothing commands any more
    assert "within 1.0 s: zero torque" in logs["mujoco_plant"]


def test_killing_the_classifier_degrades_to_retraction(listener, tmp_path):
    *_, logs = _run_and_kill(
        listener,
        tmp_path,
        "clamping_classifier",
        "platform_collision",
        100,  # early: the listener lags the graph, and the kill must come 0.2 s before the contact
        {"reactive_planner": {"strategy": "retraction_opening"}},
        until="released",  # at 1.295 s simulated when no node is starved
    )
    planner = logs["reactive_planner"]
    everything = _all_logs(logs)
    assert "lost the classifier's classifications" in planner  # said once, at once
    assert "structure opening unavailable: retraction only" in planner
    assert "degraded no classification: retraction only" in planner  # at the contact
    assert "reaction_start retraction" in planner
    assert "released" in planner, everything  # the contact ended: the graph did not stall


def test_a_starved_observer_costs_the_safe_state_only_while_it_is_behind(listener, tmp_path):
    """The observer stops (a starved host) at about 0.3 s simulated, before the contact.
    The controller times out to the safe state, and the plant runs on with it; the
    observer runs again after 100 such samples. The planner's first set-point is then
    stamped behind, and the lockstep controller waits for set-points again. The contact at
    0.79 s gets its reaction and is released as in an undisturbed run (sample 1295).
    Before, the graph stayed in zero-g until the planner happened to catch up: released at
    sample 3920 after a 0.8 s stall."""
    _, _, n_kill, cmds, logs = _run_and_kill(
        listener,
        tmp_path,
        "momentum_observer",
        "platform_collision",
        300,
        until="released",
        stall=100,
    )
    controller, planner = logs["impedance_controller"], logs["reactive_planner"]
    everything = _all_logs(logs)
    assert "lost the planner's set-points" in controller, everything
    assert "waiting for them again" in controller, everything
    released = re.search(r"sample (\d+): released", planner)
    assert released, everything
    zero_g = _safe_count(cmds[n_kill:])
    print(
        f"observer stopped for 100 safe samples: {zero_g} in the safe state, released at "
        f"sample {released.group(1)}"
    )
    assert int(released.group(1)) < 1500, everything
