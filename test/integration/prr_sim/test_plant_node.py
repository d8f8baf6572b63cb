"""The mujoco_plant node in its own process, commanded over topics (DDS on loopback)."""

import re
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from helpers import ros
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message

from prr_model.kinematics import Kinematics
from prr_msgs_py import convert, qos, stamps, topics
from prr_sim.scenario import load_scenario


class Commander:
    """Echoes a torque command for every joint state, or stays silent when told.

    Its writer's liveliness is asserted by its commands only (MANUAL_BY_TOPIC), like the
    controller's: silent for longer than the lease, it is gone. ``delay_from`` ..
    ``delay_until``: those samples are answered ``delay`` s late, while a steady timer
    keeps the writer alive (a slow controller on a loaded host). From sample ``lag_from`` on,
    sample k is answered with a command for sample k - ``lag`` (a controller that works on
    old states)."""

    def __init__(self, node, torque=(0.0, 0.0, 0.0)):
        self.node = node
        self.torque = np.asarray(torque, dtype=float)
        self.states, self.clock, self.diag, self.poses = [], [], [], []
        self.silent_from = None
        self.silent_until = None
        self.nan_at = None
        self.delay_from = self.delay_until = None
        self.delay = 0.0
        self.lag_from, self.lag = None, 0
        self.drop_once_at = None  # this sample's first delivery goes unanswered (a lost command)
        self.pub = node.create_publisher(
            topics.TOPIC_TYPES[topics.JOINT_COMMAND],
            topics.JOINT_COMMAND,
            qos.asserted(qos.COMMAND_QOS),
        )
        node.create_subscription(
            topics.TOPIC_TYPES[topics.JOINT_STATES],
            topics.JOINT_STATES,
            self.on_state,
            qos.STATE_QOS,
        )
        node.create_subscription(
            topics.TOPIC_TYPES[topics.CLOCK], topics.CLOCK, self.on_clock, qos.CLOCK_QOS
        )
        node.create_subscription(DiagnosticArray, "/diagnostics", self.diag.append, 10)
        # serialized, read after the run (the commander must keep up with the plant), with
        # the plant's publish time (system clock, ns)
        node.create_subscription(
            topics.TOPIC_TYPES[topics.GT_PLATFORM_POSE],
            topics.GT_PLATFORM_POSE,
            lambda data, info: self.poses.append((data, info["source_timestamp"])),
            qos.STATE_QOS,
            raw=True,
        )
        self.sent_ns = {}  # sample stamp -> system time (ns) just before its command went out
        self.js_sent_ns = {}  # sample stamp -> system time (ns) the plant published it

    def on_clock(self, msg):
        self.clock.append(stamps.stamp_to_ns(msg.clock))

    def on_state(self, msg, info):
        stamp, q, qd, tau = convert.joint_state_from_msg(msg)
        self.js_sent_ns[stamp] = info["source_timestamp"]
        self.states.append((stamp, q, qd, tau))
        k = stamp // 1_000_000
        if self.silent_from is not None and self.silent_from <= k < self.silent_until:
            return
        if self.nan_at is not None and k == self.nan_at:
            bad = topics.TOPIC_TYPES[topics.JOINT_COMMAND]()
            bad.header.stamp = stamps.ns_to_stamp(stamp)
            bad.name = ["chain1_active", "chain2_active", "chain3_active"]
            bad.effort = [float("nan"), 0.0, 0.0]
            self.pub.publish(bad)
        if k == self.drop_once_at:
            self.drop_once_at = None
            self.node.create_timer(0.05, self.pub.assert_liveliness)
            return
        if self.lag_from is not None and k >= self.lag_from:
            self._answer(stamp - self.lag * 1_000_000)
            return
        if self.delay_from is not None and self.delay_from <= k < self.delay_until:
            self._answer_later(stamp)
            return
        self._answer(stamp)

    def _answer(self, stamp):
        msg = convert.torque_command_to_msg(stamp, self.torque)
        self.sent_ns[stamp] = time.time_ns()
        self.pub.publish(msg)

    def _answer_later(self, stamp):
        keep_alive = self.node.create_timer(0.05, self.pub.assert_liveliness)
        done = []

        def answer():
            if done:
                return
            done.append(True)
            self.node.destroy_timer(keep_alive)
            self.node.destroy_timer(timer)
            self._answer(stamp)

        timer = self.node.create_timer(self.delay, answer)


@pytest.fixture
def ros_node():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("plant_test_commander", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    yield node, ex
    node.destroy_node()
    ex.shutdown()
    rclpy.try_shutdown(context=ctx)


def run_plant(ros_node, commander_setup, params, exit_timeout=60.0):
    node, ex = ros_node
    cmd = Commander(node)
    commander_setup(cmd)
    # the commander is this test's node, not the impedance_controller the plant expects
    proc = ros.start("prr_sim", "mujoco_plant", {"expected_command_publisher": "", **params})
    try:
        ros.wait_for(
            lambda: (
                node.count_publishers(topics.JOINT_STATES) > 0
                and cmd.pub.get_subscription_count() > 0
            ),
            30.0,
            lambda: ex.spin_once(timeout_sec=0.01),
            "the plant to match",
        )
        try:
            ros.wait_for(
                lambda: proc.poll() is not None,
                exit_timeout,
                lambda: ex.spin_once(timeout_sec=0.01),
                "plant exit",
            )
        except TimeoutError as exc:  # with what the plant printed, its stacks included
            ros.stop(proc, 5.0)
            raise TimeoutError(f"{exc}; the plant's output:\n{ros.output(proc)[-6000:]}") from exc
        ros.drain(  # collect what is still in flight
            lambda: ex.spin_once(timeout_sec=0.01),
            lambda: len(cmd.states) + len(cmd.clock) + len(cmd.diag) + len(cmd.poses),
        )
    finally:
        code = ros.stop(proc)
    return cmd, code, ros.output(proc)


def test_lockstep_clock_stamps_and_states(ros_node):
    cmd, code, out = run_plant(
        ros_node, lambda c: None, {"scenario": "free_motion", "realism": False, "duration": 0.5}
    )
    assert code == 0, out
    stamps_ = sorted({s[0] for s in cmd.states})
    assert stamps_ == [k * 1_000_000 for k in range(501)]  # samples 0..500, none missing
    # every clock_period = 10 samples, a re-sent sample's clock among them
    assert sorted(set(cmd.clock)) == [k * 10_000_000 for k in range(51)]
    # at rest with zero torque and no gravity in the plane: the pose stays the start pose
    start = load_scenario("free_motion").start_pose
    cfg = Kinematics(_params()).inverse(start)
    _, q, qd, tau = cmd.states[-1]
    np.testing.assert_allclose(q[:3], cfg.qa, atol=1e-9)
    np.testing.assert_allclose(q[3:], cfg.qp, atol=1e-9)
    np.testing.assert_allclose(qd, 0.0, atol=1e-9)
    np.testing.assert_allclose(tau, 0.0, atol=0.0)
    assert "lockstep misses 0" in out


CLOCK_RUN = {"scenario": "free_motion", "realism": False, "duration": 0.1}


def test_the_first_step_waits_for_the_clock_readers_it_is_told_of(ros_node):
    """The commander is the one /clock reader: the plant told of one steps without a word."""
    cmd, code, out = run_plant(ros_node, lambda c: None, {**CLOCK_RUN, "min_clock_subscribers": 1})
    assert code == 0 and "/clock subscribers" not in out, out
    assert len({s[0] for s in cmd.states}) == 101


def test_a_missing_clock_reader_delays_the_first_step_by_clock_wait_only(ros_node):
    """Told of more /clock readers than there are (a reader of an earlier test may still be
    matched for a moment, so not just one more): the plant waits ``clock_wait``, then steps
    without them, warned."""
    t0 = time.monotonic()
    over = {**CLOCK_RUN, "min_clock_subscribers": 50, "clock_wait": 1.5}
    cmd, code, out = run_plant(ros_node, lambda c: None, over)
    assert code == 0, out
    assert re.search(r"stepping with \d+ of 50 /clock subscribers", out), out
    assert time.monotonic() - t0 > 1.5
    assert len({s[0] for s in cmd.states}) == 101


def test_a_lost_command_is_asked_for_again(ros_node):
    """Sample 55's command never comes while the commander stays alive: the plant re-sends
    sample 55 after ``resend_interval``, with the last clock (of sample 50: a node that
    missed it would wait for a clock otherwise; the clock stays on its 10-sample period), and
    the run goes on with no miss."""

    def setup(c):
        c.torque = np.array([0.5, 0.5, 0.5])
        c.drop_once_at = 55

    cmd, code, out = run_plant(
        ros_node,
        setup,
        {"scenario": "free_motion", "realism": False, "duration": 0.1, "resend_interval": 0.2},
        exit_timeout=20.0,
    )
    assert code == 0, out
    assert "lockstep misses 0" in out and "zero-torque steps 0" in out, out
    received = [s[0] for s in cmd.states]
    assert received.count(55_000_000) >= 2  # sent, then sent again
    assert sorted(set(received)) == [k * 1_000_000 for k in range(101)]
    assert cmd.clock.count(50_000_000) >= 2  # sent, then sent again with sample 55
    assert all(c % 10_000_000 == 0 for c in cmd.clock)
    resent = int(out.split("re-sent samples ")[1].split()[0])
    assert resent >= 1


def test_nan_command_rejected_and_missed_samples_counted(ros_node):
    def setup(c):
        c.torque = np.array([0.5, 0.5, 0.5])
        c.nan_at = 20
        c.silent_from, c.silent_until = 100, 103

    cmd, code, out = run_plant(
        ros_node,
        setup,
        {"scenario": "free_motion", "realism": False, "duration": 0.3, "lockstep_timeout": 0.05},
    )
    assert code == 0, out
    assert "rejected torque command" in out
    assert "lockstep misses 3" in out
    assert "zero-torque steps 3" in out
    final = cmd.diag[-1].status[0]
    assert (final.name, final.hardware_id) == ("/mujoco_plant: prr_sim/mujoco_plant", "prr")
    values = {kv.key: kv.value for kv in final.values}
    assert values["lockstep_misses"] == "3"
    assert values["rejected torque command"] == "1"
    assert np.all(np.isfinite(np.array([s[1] for s in cmd.states])))


def test_lockstep_waits_for_a_slow_controller_that_is_alive(ros_node):
    """Samples 100-102 are answered 0.3 s late, six times the lockstep timeout: the
    controller is slow, not gone, and the run is the same as an undisturbed one."""

    def setup(c):
        c.torque = np.array([0.5, 0.5, 0.5])
        c.delay_from, c.delay_until, c.delay = 100, 103, 0.3

    cmd, code, out = run_plant(
        ros_node,
        setup,
        {"scenario": "free_motion", "realism": False, "duration": 0.2, "lockstep_timeout": 0.05},
    )
    assert code == 0, out
    assert "lockstep misses 0" in out and "zero-torque steps 0" in out, out
    assert sorted({s[0] for s in cmd.states}) == [k * 1_000_000 for k in range(201)]


def test_bad_parameter_refuses_to_start(tmp_path):
    proc = ros.start("prr_sim", "mujoco_plant", {"scenario": "does_not_exist"}, tmp_path)
    assert proc.wait(30) == 1
    text = ros.output(proc)
    assert "parameter 'scenario'" in text and "not found" in text
    proc = ros.start("prr_sim", "mujoco_plant", {"lockstep_timeout": -1.0}, tmp_path)
    assert proc.wait(30) == 1
    assert "lockstep_timeout" in ros.output(proc)


def test_a_stalled_lockstep_ends_the_run_with_an_error(ros_node):
    """The commander answers samples 0..49, then stays alive without answering (the
    observer refusing every joint state leaves the controller so): after ``stall_timeout``
    the plant says which sample waited and exits with 1, instead of waiting for ever."""

    def setup(c):
        c.torque = np.array([0.2, 0.2, 0.2])
        c.silent_from, c.silent_until = 50, 10**9
        c.node.create_timer(0.05, c.pub.assert_liveliness)

    t0 = time.monotonic()
    _cmd, code, out = run_plant(
        ros_node,
        setup,
        {
            "scenario": "free_motion",
            "realism": False,
            "duration": 0.5,
            "stall_timeout": 2.0,
            "lockstep_timeout": 60.0,  # a starved commander's lapsed lease changes nothing
        },
    )
    assert code == 1, out
    assert "sample 50 unanswered for 2 s while the controller is alive" in out, out
    assert "simulated 0.050 s in 50 steps" in out
    assert time.monotonic() - t0 < 30.0


def test_a_plant_without_its_subscribers_gives_up_with_exit_1(tmp_path):
    """No joint-state reader of the 5 it waits for: after ``startup_timeout`` the plant says
    how many it had and exits with 1 (before, with 0: a run that never started looked
    like a complete one)."""
    proc = ros.start(
        "prr_sim",
        "mujoco_plant",
        {"scenario": "free_motion", "min_subscribers": 5, "startup_timeout": 1.0},
        tmp_path,
    )
    try:
        assert proc.wait(60) == 1
    finally:
        ros.stop(proc)
    out = ros.output(proc)
    assert re.search(r"only \d of 5 subscribers: giving up", out), out


def test_realtime_mode_refuses_commands_for_old_samples(ros_node):
    """From sample 200 the commander answers sample k with a command for k - 30: older than
    the command held (until k - 30 passes 199), then more than ``max_command_age`` (20)
    samples old. Either way the plant steps with zero torque to the end, the rules of
    udp_device's target (before, it applied every command that was not from the future)."""

    def setup(c):
        c.torque = np.array([0.2, 0.2, 0.2])
        c.lag_from, c.lag = 200, 30

    cmd, code, out = run_plant(
        ros_node,
        setup,
        REALTIME_RUN,
    )
    assert code == 0, out
    final = {kv.key: kv.value for kv in cmd.diag[-1].status[0].values}
    steps, zero = int(final["steps"]), int(final["zero_torque_steps"])
    assert steps == 600
    # from sample 221 on no command is fresh: the held one answers sample 199 at the latest
    # (the later ones answer older samples until sample 230), and from sample 230 on every
    # command answers a sample 30 or more samples old. A loaded host can only add zero steps
    # (before the first command, or later arrivals), so 379 of the 600 at least.
    assert 379 <= zero < 600, out
    assert "stale torque command ignored" in out
    assert re.search(r"rejected \{[^}]*'stale torque command ignored': \d+", out), out


REALTIME_RUN = {
    "scenario": "free_motion",
    "realism": False,
    "duration": 0.6,
    "mode": "realtime",
    "min_subscribers": 1,
}


def _params():
    from prr_model.params import load_params

    return load_params()


def test_realtime_mode_holds_commands_and_times_out_to_zero_torque(ros_node):
    def setup(c):
        c.torque = np.array([0.2, 0.2, 0.2])
        c.silent_from, c.silent_until = 300, 10**9  # goes silent after 0.3 s

    cmd, code, out = run_plant(
        ros_node,
        setup,
        REALTIME_RUN,
    )
    assert code == 0, out
    assert "no valid command for 5.0 ms: zero torque" in out
    final = {kv.key: kv.value for kv in cmd.diag[-1].status[0].values}
    steps, zero = int(final["steps"]), int(final["zero_torque_steps"])
    assert steps == 600
    # the silent 300 steps, plus the start before the first command (longer on a loaded
    # machine: 480 seen), and some commanded steps in between
    assert 250 <= zero < 600  # and at least one step with the held command
    # every sample's ground truth, once, also for the samples whose command never came
    # (published at their deadline instead of with their command), and it is the pose of
    # that sample's joint state (to MuJoCo's loop closure, ~1e-8; one sample is ~1e-4 here)
    pose_type = topics.TOPIC_TYPES[topics.GT_PLATFORM_POSE]
    poses = [convert.pose_from_msg(deserialize_message(b, pose_type)) for b, _ in cmd.poses]
    stamps_ = [s for s, _ in poses]
    assert len(stamps_) == len(set(stamps_))
    assert set(stamps_) == {s[0] for s in cmd.states}
    assert max(stamps_) >= 599 * 1_000_000
    kin, poses = Kinematics(_params()), dict(poses)
    for stamp, q, _, _ in cmd.states:
        np.testing.assert_allclose(poses[stamp], kin.pose_from_chains(q[:3], q[3:]), atol=1e-6)
    # a commanded sample's ground truth waits for its command (or its deadline): it leaves
    # the plant after the command left here. Before fdaab6d it left with the joint state,
    # before this commander had even heard the sample (0 of the samples).
    after = [
        t > cmd.sent_ns[stamp]
        for stamp, (_, t) in zip(stamps_, cmd.poses, strict=True)
        if stamp in cmd.sent_ns
    ]
    # a command that comes after the sample's deadline finds its ground truth gone already:
    # judge the order only where this commander answers well within the 1 ms sample
    answer_ms = np.median([cmd.sent_ns[s] - cmd.js_sent_ns[s] for s in cmd.sent_ns]) / 1e6
    print(
        f"{sum(after)} of {len(after)} commanded samples: ground truth after the command "
        f"(commander's answer p50 {answer_ms:.3f} ms)"
    )
    if answer_ms > 0.6:
        pytest.skip(f"host too loaded to judge the order: answer p50 {answer_ms:.3f} ms")
    assert len(after) > 100 and sum(after) > len(after) / 4  # 0 before fdaab6d
