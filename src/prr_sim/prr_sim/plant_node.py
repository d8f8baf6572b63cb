"""ROS node ``mujoco_plant``: the simulated robot on the plant's topics.

Consumes ``JOINT_COMMAND`` (active torques for a sample), publishes ``/clock`` (every
``clock_period`` samples: every node with use_sim_time wakes for it, and no node times
anything by it; the data's time is in the header stamps),
``JOINT_STATES`` and the ground truth (platform pose and twist, contact wrench at the
partner's force-torque sensor), every message stamped with the sample it belongs to.

Modes:
- ``lockstep`` (default): after publishing sample k the plant waits for the command
  stamped k, then steps. The first sample is re-sent until a command answers it (so
  discovery cannot lose it). The plant waits for as long as the controller is alive by DDS
  liveliness (:mod:`prr_runtime.liveness`), so a loaded host changes nothing; once the
  controller has been gone for ``lockstep_timeout`` (wall s), a sample that waited that
  long too is a counted miss: the plant steps with zero torque and says so. A sample left
  unanswered for ``stall_timeout`` (wall s the plant ran) while the controller is alive (the observer refusing
  every joint state, say) ends the run: an error naming the sample, exit code 1.
- ``realtime``: one step per ``sample_time`` of wall clock with the latest command, by the
  rules of ``udp_device``'s target (:mod:`prr_sim.command_rules`): a command older than
  the one held is refused, and no valid command for ``command_timeout`` (wall s), or one
  that answers a sample more than ``max_command_age`` samples old, means zero torque,
  logged. The plant
  measures the latency from publishing a joint state to receiving its command, and
  counts a deadline miss for every step taken without the command of its own sample
  (the summary line and /diagnostics give p50/p99 and the share). A sample's ground truth
  is published once its command is in (or at its deadline), so that in one process with
  the controller its publishes and their deliveries do not come before the command.

Bad commands (NaN, wrong size, wrong names, stale or future stamps) are rejected and
counted, never applied. Torques are clipped to the torque limit.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from prr_model.params import load_params
from prr_msgs_py import convert, stamps, topics, wire
from prr_runtime.liveness import Liveliness
from prr_runtime.node_tools import (
    END_LINE,
    FaultCounter,
    NodeGaveUpError,
    ParameterError,
    declare,
    hardware_id,
    make_executor,
    ok,
    publisher,
    run_node,
    source_guard,
    status_name,
    subscription,
)
from prr_sim import command_rules as rules
from prr_sim.plant import Plant, Realism
from prr_sim.scenario import DURATION, SEED_MAX, ScenarioError, load_scenario

TIMEOUT_LOG_PERIOD = 1.0
"""Wall s: real time logs the start of a spell without a valid command at most this often
(every spell is counted, in the summary)."""


class PlantNode(Node):
    """The MuJoCo plant behind the plant topics."""

    def __init__(self, **kwargs):
        super().__init__("mujoco_plant", **kwargs)
        self.scenario_name = declare(self, "scenario", "free_motion", "scenario name or YAML path")
        self.mode = declare(
            self, "mode", "lockstep", "stepping mode", choices=("lockstep", "realtime")
        )
        self.lockstep_timeout = declare(
            self,
            "lockstep_timeout",
            1.0,
            "wall s with the controller gone before zero torque (lockstep)",
            1e-4,
            60.0,
        )
        self.startup_timeout = declare(
            self,
            "startup_timeout",
            60.0,
            "wall s to wait for the first command (0: forever)",
            0.0,
            3600.0,
        )
        self.resend_interval = declare(
            self,
            "resend_interval",
            0.25,
            "wall s between re-sends of a sample still unanswered (lockstep)",
            0.01,
            60.0,
        )
        self.command_timeout = declare(
            self,
            "command_timeout",
            0.005,
            "wall s without a valid command before zero torque (realtime)",
            1e-4,
            1.0,
        )
        self.stall_timeout = declare(
            self,
            "stall_timeout",
            120.0,
            "lockstep: wall s a sample may wait for its command while the controller is alive "
            "before the plant gives up and exits with 1 (0: forever)",
            0.0,
            1e6,
        )
        self.max_command_age = declare(
            self,
            "max_command_age",
            20,
            "samples: a held command answering an older sample means zero torque (realtime)",
            0,
            100000,
        )
        self.duration = declare(
            self,
            "duration",
            -1.0,
            "simulated s to run (-1: the scenario's, 0: forever)",
            -1.0,
            DURATION.hi,
        )
        self.realism_on = declare(self, "realism", True, "sensor and plant imperfections on/off")
        self.seed = declare(
            self, "seed", -1, "realism random seed (-1: the scenario's)", -1, SEED_MAX
        )
        self.with_ground_truth = declare(
            self, "publish_ground_truth", True, "publish ground-truth topics"
        )
        self.clock_period = declare(
            self,
            "clock_period",
            10,
            "samples between /clock messages (1: every sample)",
            1,
            1000,
        )
        self.min_subscribers = declare(
            self,
            "min_subscribers",
            0,
            "joint-state subscribers to wait for before the first step",
            0,
            100,
        )
        self.min_clock_subscribers = declare(
            self,
            "min_clock_subscribers",
            0,
            "/clock subscribers (the graph's other sim-time nodes) to wait for before the "
            "first step: a node that matches the clock later refuses the samples as ahead of it",
            0,
            100,
        )
        self.clock_wait = declare(
            self,
            "clock_wait",
            10.0,
            "wall s to wait for min_clock_subscribers before stepping without them (warned)",
            0.0,
            3600.0,
        )
        try:
            self.scenario = load_scenario(self.scenario_name)
        except (ScenarioError, FileNotFoundError) as exc:
            raise ParameterError(f"parameter 'scenario': {exc}") from exc
        realism = self.scenario.realism if self.realism_on else Realism.off()
        if self.seed >= 0:
            realism = dataclasses.replace(realism, seed=self.seed)
        self.params = load_params()
        self.plant = Plant(self.params, realism, self.scenario.partner)
        self.plant.reset(self.scenario.start_pose)
        self.dt_ns = round(self.plant.dt * 1e9)
        if self.duration < 0:
            self.duration = self.scenario.duration
        self.max_samples = round(self.duration / self.plant.dt) if self.duration > 0 else None

        self.faults = FaultCounter(self.get_logger())
        self.pub_clock = publisher(self, topics.CLOCK)
        self.pub_js = publisher(self, topics.JOINT_STATES)
        self.pub_pose = publisher(self, topics.GT_PLATFORM_POSE)
        self.pub_twist = publisher(self, topics.GT_PLATFORM_TWIST)
        self.pub_wrench = publisher(self, topics.GT_CONTACT_WRENCH)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.controller = Liveliness([topics.JOINT_COMMAND], time.monotonic())
        self.cmd_guard = source_guard(
            self, topics.JOINT_COMMAND, "expected_command_publisher", "impedance_controller"
        )
        self.sub_cmd = subscription(
            self,
            topics.JOINT_COMMAND,
            self._on_command,
            raw=True,
            liveliness=self.controller,
            guard=self.cmd_guard,
        )
        # the current sample: the /clock message, and the serialized joint states and
        # ground truth that publish_sample(fill=False) re-sends (the first call fills)
        self._msgs: dict = {"clock": topics.TOPIC_TYPES[topics.CLOCK]()}
        self.cmd: np.ndarray | None = None  # command for the current sample (lockstep)
        self.latest_cmd = np.zeros(3)  # latest valid command (realtime)
        self.latest_cmd_wall = -np.inf
        self.latest_cmd_stamp = -1
        self._sent_wall: dict[int, float] = {}  # realtime: stamp -> wall time it was published
        self.latencies: collections.deque = collections.deque(maxlen=3_600_000)
        self.deadline_misses = 0
        self.steps = 0
        self.misses = 0
        self.resends = 0
        self.first_step_wall: float | None = None
        self.last_step_wall = 0.0
        self.duplicates = 0
        self.zero_torque_steps = 0
        self._in_timeout = False
        self.timeout_episodes = 0  # real time: spells without a valid command
        self._timeout_logged = -math.inf  # monotonic s of the last such log line
        self._spell_logged = False  # the current spell's start was logged
        self._diag_wall = time.monotonic()
        self._ignored = False  # a command was ignored while a stranger published
        self.executor_ = make_executor(self.context)
        self.executor_.add_node(self)
        self.get_logger().info(
            f"scenario '{self.scenario.name}', mode {self.mode}, realism {'on' if self.realism_on else 'off'}, "
            f"dt {self.plant.dt * 1e3:.3f} ms, duration {self.duration:g} s"
        )

    # ------------------------------------------------------------------ I/O
    @property
    def stamp_ns(self) -> int:
        """Stamp of the current sample (simulated ns)."""
        return self.plant.sample * self.dt_ns

    def _on_command(self, data: bytes) -> None:
        try:
            stamp, tau = convert.torque_command_from_msg(wire.TORQUE_COMMAND.message(data))
        except convert.MessageError as exc:
            self.faults("rejected torque command", str(exc))
            return
        if self.cmd_guard.present:
            self.faults("torque command ignored: a stranger publishes commands", f"{stamp} ns")
            self._ignored = True  # the controller's may have been among them
            return
        if self.mode == "lockstep":
            if stamp == self.stamp_ns - self.dt_ns and self.steps > 0:
                self.duplicates += 1  # the controller answering a re-sent sample again
                return
            if stamp < self.stamp_ns:
                self.faults(
                    "stale torque command ignored", f"stamp {stamp} ns < sample {self.stamp_ns} ns"
                )
                return
            if stamp > self.stamp_ns:
                self.faults(
                    "future torque command ignored", f"stamp {stamp} ns > sample {self.stamp_ns} ns"
                )
                return
            self.cmd = tau
        else:
            held = None if self.latest_cmd_stamp < 0 else self.latest_cmd_stamp
            why = rules.refusal(stamp, self.stamp_ns, held)  # stamps: ns on one grid
            if why == rules.FUTURE:
                self.faults(
                    "future torque command ignored", f"stamp {stamp} ns > sample {self.stamp_ns} ns"
                )
                return
            if why == rules.OLDER:
                self.faults(
                    "stale torque command ignored",
                    f"stamp {stamp} ns older than the held {self.latest_cmd_stamp} ns",
                )
                return
            now = time.monotonic()
            self.latest_cmd = tau
            self.latest_cmd_wall = now
            self.latest_cmd_stamp = stamp
            sent = self._sent_wall.get(stamp)
            if sent is not None and len(self.latencies) < self.latencies.maxlen:
                self.latencies.append(now - sent)

    def publish_sample(self, fill: bool = True, ground_truth: bool = True) -> None:
        """Publish clock, joint states and (``ground_truth``) the ground truth of the
        current sample.

        ``fill=False`` re-sends the messages of the sample without measuring again, so a
        re-send draws no new sensor noise. It re-sends the last ``/clock`` too (at most a
        clock period behind the sample, within every sample gate's tolerance): a node whose
        ``/clock`` reader matched after that clock went out would otherwise wait for a clock
        the stalled lockstep never sends, refusing the sample as ahead of its clock. The
        clock's stamps stay on the clock period, however often the host makes it re-send.
        """
        m = self._msgs
        if fill:
            ns = self.stamp_ns
            meas = self.plant.measure()
            m["js"] = wire.joint_state_to_raw(ns, meas.q, meas.qd, meas.tau)
            if self.plant.sample % self.clock_period == 0:
                stamps.clock_msg(ns, m["clock"])
                self.pub_clock.publish(m["clock"])
        else:
            self.pub_clock.publish(m["clock"])
        self.pub_js.publish(m["js"])
        if self.mode == "realtime":
            self._sent_wall[self.stamp_ns] = time.monotonic()
            self._sent_wall.pop(self.stamp_ns - 100 * self.dt_ns, None)
        if ground_truth:
            self.publish_ground_truth(fill)

    def publish_ground_truth(self, fill: bool = True) -> None:
        """Publish the platform pose, twist and sensor wrench of the current sample (the
        stored ones with ``fill=False``)."""
        if not self.with_ground_truth:
            return
        m = self._msgs
        if fill:  # the pose and twist only for a listener (a tool, the recorder)
            ns = self.stamp_ns
            gt = self.plant.ground_truth(loop_error=False)
            wanted = (
                self.pub_pose.get_subscription_count() or self.pub_twist.get_subscription_count()
            )
            m["pose"] = wire.pose_to_raw(ns, gt.pose) if wanted else None
            m["twist"] = wire.twist_to_raw(ns, gt.twist) if wanted else None
            w = np.zeros(6)
            if gt.sensor is not None:
                w[:2] = gt.sensor.force
                w[5] = gt.sensor.torque
            m["wrench"] = wire.wrench6_to_raw(ns, w)
        if m["pose"] is not None:
            self.pub_pose.publish(m["pose"])
            self.pub_twist.publish(m["twist"])
        self.pub_wrench.publish(m["wrench"])

    def _step(self, tau: np.ndarray | None) -> None:
        if tau is None:
            tau = np.zeros(3)
            self.zero_torque_steps += 1
        self.plant.step(tau)
        now = time.monotonic()
        if self.first_step_wall is None:
            self.first_step_wall = now
        self.last_step_wall = now
        self.steps += 1
        if self.steps % 1000 == 0 or now - self._diag_wall > 1.0:
            self._diag_wall = now
            self.publish_diagnostics()

    def publish_diagnostics(self) -> None:
        """Counters on /diagnostics (steps, misses, zero-torque steps, rejected inputs)."""
        values = {
            "sample": self.plant.sample,
            "steps": self.steps,
            "lockstep_misses": self.misses,
            "resent_samples": self.resends,
            "zero_torque_steps": self.zero_torque_steps,
            "loop_error_m": f"{self.plant.loop_error():.3e}",
            "steps_per_wall_s": f"{self.wall_rate():.1f}",
            **({"deadline_misses": self.deadline_misses} if self.mode == "realtime" else {}),
            **{k: v for k, v in self.faults.counts.items()},
        }
        level = (
            DiagnosticStatus.OK
            if self.faults.total == 0 and self.misses == 0
            else DiagnosticStatus.WARN
        )
        message = "running"
        if self.cmd_guard.present:
            level, message = DiagnosticStatus.ERROR, "a second publisher on the command topic"
            values["stranger"] = self.cmd_guard.describe()
        st = DiagnosticStatus(
            level=level,
            name=status_name(self, "prr_sim/mujoco_plant"),
            hardware_id=hardware_id(self),
            message=message,
            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
        )
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = stamps.ns_to_stamp(self.stamp_ns)
        self.pub_diag.publish(arr)

    def done(self) -> bool:
        """True when the configured duration has been simulated."""
        return self.max_samples is not None and self.plant.sample >= self.max_samples

    # ------------------------------------------------------------------ loops
    def run_lockstep(self) -> None:
        """Lockstep: one step per received command of the current sample."""
        ex = self.executor_
        t0 = time.monotonic()
        last_send = -np.inf
        filled = False
        self._wait_for_subscribers(t0)
        while ok(self.context) and self.cmd is None:  # start-up: re-send sample 0 until answered
            now = time.monotonic()
            if now - last_send > self.resend_interval:
                self.publish_sample(fill=not filled)
                filled = True
                last_send = now
            if self.startup_timeout > 0 and now - t0 > self.startup_timeout:
                self.get_logger().error(
                    f"no command within startup_timeout {self.startup_timeout} s: giving up"
                )
                raise NodeGaveUpError("no first command")
            ex.spin_once(timeout_sec=0.01)
        while ok(self.context) and not self.done():
            tau, self.cmd = self.cmd, None
            if tau is None:
                tau = self._wait_command()
            if tau is None and not ok(self.context):
                break  # stopped while waiting: no sample was missed
            if tau is None:
                self.misses += 1
                if not self._in_timeout:
                    self.get_logger().warning(
                        f"no command for sample {self.plant.sample} within {self.lockstep_timeout} s: zero torque"
                    )
                self._in_timeout = True
            elif self._in_timeout:
                self.get_logger().info(f"commands back at sample {self.plant.sample}")
                self._in_timeout = False
            self._step(tau)
            self.publish_sample()
        self.get_logger().info(self.summary())

    def _wait_for_subscribers(self, t0: float) -> None:
        """Wait until ``min_subscribers`` joint-state and ``min_clock_subscribers`` /clock
        subscribers are matched; raises :class:`NodeGaveUpError` after ``startup_timeout``."""
        ex = self.executor_
        clock_needed = self.min_clock_subscribers  # none once clock_wait is over
        while ok(self.context):
            js, ck = self.pub_js.get_subscription_count(), self.pub_clock.get_subscription_count()
            if ck < clock_needed and time.monotonic() - t0 > self.clock_wait:
                self.get_logger().warning(
                    f"stepping with {ck} of {clock_needed} /clock subscribers"
                )
                clock_needed = 0
            short = (
                [f"{js} of {self.min_subscribers} subscribers"] if js < self.min_subscribers else []
            )
            if ck < clock_needed:
                short.append(f"{ck} of {clock_needed} /clock subscribers")
            if not short:
                break
            if self.startup_timeout > 0 and time.monotonic() - t0 > self.startup_timeout:
                self.get_logger().error(f"only {', '.join(short)}: giving up")
                raise NodeGaveUpError("too few subscribers")
            ex.spin_once(timeout_sec=0.01)

    def _wait_command(self) -> np.ndarray | None:
        """The command of the current sample, or None (zero torque): after
        ``lockstep_timeout`` with the controller gone, or with a stranger publishing
        commands (whose may the one of this sample be?). Raises :class:`NodeGaveUpError`
        once the sample has waited ``stall_timeout`` with the controller alive, counting
        only time this loop ran (a process stopped by Ctrl-Z or a debugger does not age
        its sample)."""
        ex = self.executor_
        t0 = last_send = prev = time.monotonic()
        waited = 0.0  # wall s of this wait with the controller alive
        while self.cmd is None and ok(self.context):
            now = time.monotonic()
            if now - last_send > self.resend_interval and self.controller.alive():
                # a live controller answers a re-sent sample from its cache; a lost joint
                # state or command would otherwise stall the lockstep
                self.publish_sample(fill=False, ground_truth=False)
                self.resends += 1
                last_send = now
            if self.cmd_guard.present and now - t0 > self.lockstep_timeout:
                self.faults(
                    "a stranger publishes commands: zero torque", f"sample {self.plant.sample}"
                )
                return None
            if min(self.controller.gone_for(now), now - t0) > self.lockstep_timeout:
                return None
            if self._ignored and not self.cmd_guard.present:
                self._ignored = False  # the stranger left: ask the controller again
                self.publish_sample(fill=False, ground_truth=False)
            ex.spin_once(timeout_sec=0.01)
            after = time.monotonic()
            if self.controller.alive():
                waited += min(after - prev, 2 * self.resend_interval)
            prev = after
            if self.cmd is None and 0 < self.stall_timeout < waited:
                self.get_logger().error(
                    f"sample {self.plant.sample} unanswered for {self.stall_timeout:g} s while "
                    "the controller is alive: the graph has stopped answering (its nodes' "
                    "faults say why); giving up (stall_timeout 0 waits for ever, for "
                    "debugging). " + self.summary()
                )
                raise NodeGaveUpError("lockstep stalled")
        tau, self.cmd = self.cmd, None
        return tau

    def run_realtime(self) -> None:
        """Real time: step on the wall clock with the latest command (held)."""
        ex = self.executor_
        dt = self.plant.dt
        self._wait_for_subscribers(time.monotonic())
        # the ground truth of a sample goes out once its command is in (or at its deadline):
        # in one process with the controller its publishes would come first otherwise
        self.publish_sample(ground_truth=False)
        nxt = time.monotonic() + dt
        while ok(self.context) and not self.done():
            truth_due = True
            while True:  # drain incoming commands until the sample's deadline
                if truth_due and self.latest_cmd_stamp == self.stamp_ns:
                    self.publish_ground_truth()
                    truth_due = False
                left = nxt - time.monotonic()
                if left <= 0:
                    break
                ex.spin_once(timeout_sec=left)
            if truth_due:  # its command is late
                self.publish_ground_truth()
            now = time.monotonic()
            late = now - self.latest_cmd_wall > self.command_timeout
            held = self.latest_cmd_stamp // self.dt_ns
            old = rules.too_old(self.plant.sample, held, self.max_command_age)
            fresh = not late and not old
            if not fresh and not self._in_timeout:
                self.timeout_episodes += 1
                self._spell_logged = now - self._timeout_logged >= TIMEOUT_LOG_PERIOD
                if self._spell_logged:  # a log line costs loop time: one per period at most
                    self._timeout_logged = now
                    why = (
                        f"no valid command for {self.command_timeout * 1e3:.1f} ms"
                        if late
                        else f"the newest command answers sample {held} at sample "
                        f"{self.plant.sample}, more than {self.max_command_age} samples old"
                    )
                    self.get_logger().warning(f"{why}: zero torque (spell {self.timeout_episodes})")
            elif fresh and self._in_timeout and self._spell_logged:
                self.get_logger().info("commands back")
            self._in_timeout = not fresh
            if self.latest_cmd_stamp != self.stamp_ns:
                self.deadline_misses += 1  # the command of this sample is not here in time
            self._step(self.latest_cmd if fresh else None)
            self.publish_sample(ground_truth=False)
            nxt += dt
            if time.monotonic() - nxt > 0.1:  # fell far behind: resynchronise, do not burst
                nxt = time.monotonic() + dt
        self.publish_ground_truth()  # of the last sample published
        self.get_logger().info(self.summary())

    def spin(self) -> None:
        """Run the configured mode until the duration is reached or shutdown; at the
        duration's end print :data:`~prr_runtime.node_tools.END_LINE` (stdout), for the
        starter to stop the graph before its nodes miss the plant's samples."""
        if self.mode == "lockstep":
            self.run_lockstep()
        else:
            self.run_realtime()
        self.publish_diagnostics()
        if self.done():
            print(f"{END_LINE} {self.get_name()}", flush=True)

    def close(self) -> None:
        """Release the node from its executor before it is destroyed (run_node calls this)."""
        self.executor_.remove_node(self)
        self.executor_.shutdown()

    def wall_rate(self) -> float:
        """Steps per wall second since the first step."""
        if self.first_step_wall is None or self.steps < 2:
            return 0.0
        return (self.steps - 1) / max(self.last_step_wall - self.first_step_wall, 1e-9)

    def latency_stats(self) -> dict:
        """Realtime: joint state to command latency (ms, p50/p99) and deadline misses."""
        lat = np.asarray(self.latencies) * 1e3
        return {
            "latency_p50_ms": float(np.percentile(lat, 50)) if lat.size else float("nan"),
            "latency_p99_ms": float(np.percentile(lat, 99)) if lat.size else float("nan"),
            "deadline_misses": self.deadline_misses,
            "deadline_miss_share": self.deadline_misses / max(self.steps, 1),
        }

    def summary(self) -> str:
        """One line of counters for the log."""
        line = (
            f"simulated {self.plant.time:.3f} s in {self.steps} steps, {self.wall_rate():.1f} steps per wall s; "
            f"lockstep misses {self.misses}, "
            f"zero-torque steps {self.zero_torque_steps}, rejected {self.faults.counts or 0}, "
            f"re-sent samples {self.resends}"
        )
        if self.mode == "realtime":
            st = self.latency_stats()
            line += (
                f"; command latency p50 {st['latency_p50_ms']:.3f} ms p99 {st['latency_p99_ms']:.3f} ms, "
                f"deadline misses {st['deadline_misses']} ({100 * st['deadline_miss_share']:.3f} %), "
                f"spells without a command {self.timeout_episodes}"
            )
        return line


def main(args=None) -> int:
    """Entry point of ``ros2 run prr_sim mujoco_plant``."""
    return run_node(PlantNode, spin=lambda n: n.spin(), args=args)


if __name__ == "__main__":
    raise SystemExit(main())
