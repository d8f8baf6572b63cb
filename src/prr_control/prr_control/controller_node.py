"""ROS node ``impedance_controller``: joint torque commands from joint states and set-points.

The only node on the plant's critical path. For joint-state sample k it commands the
torques of sample k, from the measurement of k and the set-point (desired pose, twist,
acceleration, mode and stiffness) stamped k that the planner sent one sample ahead.

``sync``:
- ``lockstep``: wait for the set-point of sample k (deterministic; the plant waits too),
  for as long as the planner is alive by DDS liveliness (:mod:`prr_runtime.liveness`): a
  slow planner on a loaded host is waited for. Once the planner has been gone for
  ``setpoint_timeout`` wall seconds: command the safe state, and answer the following
  samples with it at once, until a set-point comes. One that is
  stamped behind (the planner was starved and works off its backlog) makes the next
  sample wait again, so the planner catches up instead of the plant running on in zero-g.
- ``latest``: use the newest set-point not after k (real time); older than
  ``setpoint_timeout``: the safe state. Joint states are read from a depth-1 queue, so a
  controller that fell behind answers the newest sample instead of working off a backlog.

Safe state = zero-g (F_m = g_x, which is zero torque for the horizontal robot). It is
commanded, counted and logged whenever an input is NaN, malformed, stale or missing, or a
mode/stiffness command is invalid; a NaN never reaches the torque command.
"""

from __future__ import annotations

import time

import numpy as np
import yaml
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from prr_control.impedance import Compensation, ImpedanceController
from prr_control.setpoint_sync import Command, SetpointSync
from prr_model.dynamics import COULOMB_EPS
from prr_model.kinematics import WorkspaceError
from prr_model.params import load_params
from prr_msgs_py import convert, stamps, topics, wire
from prr_msgs_py.commands import MAX_STIFFNESS, CommandError, Impedance
from prr_msgs_py.names import FRAME_WORLD
from prr_runtime.gate import Admit
from prr_runtime.liveness import Liveliness
from prr_runtime.node_tools import (
    FaultCounter,
    ParameterError,
    assert_while,
    declare,
    diagnostics,
    log_sink,
    publisher,
    run_node,
    sample_gate,
    source_guard,
    subscription,
)


class ControllerNode(Node):
    """Thin adapter around :class:`ImpedanceController`."""

    def __init__(self, **kwargs):
        super().__init__("impedance_controller", **kwargs)
        self.sync = declare(
            self, "sync", "lockstep", "set-point synchronisation", choices=("lockstep", "latest")
        )
        self.timeout = declare(
            self,
            "setpoint_timeout",
            0.5,
            "wall s without a set-point (lockstep: with the planner gone) before the safe state",
            1e-4,
            60.0,
        )
        self.startup_timeout = declare(
            self, "startup_timeout", 30.0, "wall s to wait for the first set-point", 1e-4, 3600.0
        )
        comp = Compensation(
            coriolis=declare(self, "compensate_coriolis", True, "compensate c_x"),
            gravity=declare(self, "compensate_gravity", True, "compensate g_x"),
            inertia=declare(self, "compensate_inertia", True, "feed forward M_x xdd_d"),
            friction=declare(self, "compensate_friction", True, "compensate F_fr,x"),
        )
        zg_fr = declare(self, "zero_g_friction", False, "friction compensation in zero-g mode")
        eps = declare(
            self, "coulomb_eps", COULOMB_EPS, "Coulomb smoothing velocity (rad/s)", 1e-6, 10.0
        )
        path = declare(self, "robot_params", "", "robot parameter file (empty: the installed one)")
        try:
            params = load_params(path or None)
        except (OSError, ValueError, KeyError, TypeError, yaml.YAMLError) as exc:
            raise ParameterError(f"parameter 'robot_params': {exc}") from exc
        lim = declare(
            self,
            "torque_limit",
            params.torque_limit,
            "N m per active joint (0: every command is zero torque)",
            0.0,
            1000.0,
            apply=lambda v: setattr(self.ctl, "torque_limit", float(v)),
        )
        max_k = declare(
            self,
            "max_stiffness",
            list(MAX_STIFFNESS),
            "largest accepted stiffness (N/m, N/m, N m/rad)",
            0.0,
            1e6,
            apply=self._set_max_stiffness,
        )
        self.ctl = ImpedanceController(
            params,
            comp,
            zero_g_friction=zg_fr,
            coulomb_eps=eps,
            torque_limit=lim,
            max_stiffness=max_k,
        )
        self.ctl.warm_up()  # before the first sample, not during it
        self.faults = FaultCounter(self.get_logger())
        diagnostics(
            self,
            "prr_control/impedance_controller",
            self.faults,
            lambda: {
                "last_joint_state_ns": self.last_js,
                "safe_state_commands": self.safe_count,
                "planner_lost": self.pairing.planner_lost,
                "torque_limit": self.ctl.torque_limit,
            },
        )
        # set-point entries: (x, xd, xdd, Impedance), or None for an invalid one
        self.pairing = SetpointSync(
            self.sync,
            self.timeout,
            self.startup_timeout,
            fault=self.faults,
            log=log_sink(self),
        )
        self.js_gate = sample_gate(self, self.faults)
        self.sp_gate = sample_gate(self, self.faults)
        self.safe_count = 0
        self._imp_key: tuple | None = None
        self._imp: Impedance | None = None
        self.planner_live = Liveliness([topics.DESIRED_TRAJECTORY], time.monotonic())
        self.js_guard = source_guard(self, topics.JOINT_STATES, "expected_joint_state_publisher")
        self.sp_guard = source_guard(
            self, topics.DESIRED_TRAJECTORY, "expected_setpoint_publisher", "reactive_planner"
        )
        self.pub = publisher(self, topics.JOINT_COMMAND, asserted=True)
        assert_while(self, [self.pub], lambda: self.sync == "latest" or self.planner_live.alive())
        subscription(
            self,
            topics.JOINT_STATES,
            self.on_joint_state,
            raw=True,
            depth=1 if self.sync == "latest" else None,
            guard=self.js_guard,
        )
        subscription(
            self,
            topics.DESIRED_TRAJECTORY,
            self.on_setpoint,
            raw=True,
            liveliness=self.planner_live,
            guard=self.sp_guard,
        )
        self.create_timer(0.01, self.check_timeout, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._cmd: bytes | None = None  # the last command, serialized
        self.get_logger().info(f"sync {self.sync}; adds no delay (commands the sample it measured)")

    @property
    def last_js(self) -> int:
        """Stamp (ns) of the last joint state the controller acted on, -1 before any."""
        return self.js_gate.last

    # ------------------------------------------------------------------ inputs
    def on_setpoint(self, data: bytes) -> None:
        """Store a (serialized) set-point by its stamp (None if invalid: that sample goes safe)."""
        fast = wire.read_setpoint(data)  # the set-point's bytes as the planner sends them
        try:
            if fast is None:
                msg = wire.SETPOINT.message(data)
                stamp = stamps.stamp_to_ns(msg.header.stamp)
            else:
                stamp = fast[0]
        except (ValueError, TypeError) as exc:
            self.faults("rejected set-point stamp", str(exc))
            return
        if self.sp_gate.admit(stamp, "set-point", count_stale=False) is Admit.FUTURE:
            return
        if self.sp_guard.present:
            self.faults("set-point ignored: a stranger publishes set-points", f"stamp {stamp} ns")
            return
        if not self.pairing.wants(stamp, self.last_js):
            return
        try:
            _, x, xd, xdd, imp = (
                fast if fast is not None else convert.setpoint_from_msg(msg, frame_id=FRAME_WORLD)
            )
            entry = (x, xd, xdd, self.impedance(imp))
        except (convert.MessageError, CommandError) as exc:
            self.faults("rejected set-point", str(exc))
            entry = None
        self.command(self.pairing.store(stamp, entry, time.monotonic()))

    def _set_max_stiffness(self, value) -> None:
        """A new stiffness limit applies to the next set-point, also to one already in use."""
        self.ctl.max_stiffness = tuple(float(a) for a in value)
        self._imp_key = None
        self._imp = None

    def impedance(self, imp) -> Impedance:
        """The validated impedance of a set-point; the planner repeats it for many samples,
        so the last one is kept instead of validated again (CommandError if invalid)."""
        key = None if imp is None else (int(imp[0]), tuple(imp[1]), tuple(imp[2]))
        if key != self._imp_key or self._imp is None:
            raw = Impedance() if key is None else Impedance(*key)
            self._imp = raw.validated(self.ctl.max_stiffness)
            self._imp_key = key
        return self._imp

    def on_joint_state(self, data: bytes) -> None:
        """Command the sample of this (serialized) joint state (now, or when its set-point
        arrives)."""
        try:
            msg = wire.JOINT_STATE.message(data)
            stamp = stamps.stamp_to_ns(msg.header.stamp)
        except (ValueError, TypeError) as exc:
            self.faults("rejected joint-state stamp", str(exc))
            return
        verdict = self.js_gate.admit(stamp, "joint state")
        if verdict is Admit.FUTURE:
            return
        if self.js_guard.present or self.sp_guard.present:  # whose sample is it? safe, keep none
            self.faults("a stranger publishes on the inputs: safe state", f"stamp {stamp} ns")
            self.publish(stamp, None)
            return
        if verdict is Admit.RESENT:  # the start-up handshake re-sends sample 0: answer again
            if self.pairing.pending is None and self._cmd is not None:
                self.pub.publish(self._cmd)
            return
        if verdict is not Admit.NEW:
            return
        try:
            _, q, qd, _ = convert.joint_state_from_msg(msg)
        except convert.MessageError as exc:
            self.faults("rejected joint state: safe state", str(exc))
            self.publish(stamp, None)
            return
        self.js_gate.accept(stamp)
        self.command(self.pairing.joint_state(stamp, q, qd, time.monotonic()))

    def check_timeout(self) -> None:
        """Safe state for a sample whose set-point has not come in time."""
        now = time.monotonic()
        self.command(self.pairing.check(now, self.planner_live.gone_for(now)))

    # ------------------------------------------------------------------ output
    def command(self, cmd: Command | None) -> None:
        """Compute and publish the torque of one sample (safe state if it cannot)."""
        if cmd is None:
            return
        stamp = cmd.stamp
        if cmd.setpoint is None:
            self.publish(stamp, None)
            return
        x, xd, xdd, imp = cmd.setpoint
        try:
            out = self.ctl.command(cmd.q, cmd.qd, x, xd, xdd, imp)
        except (ValueError, WorkspaceError, np.linalg.LinAlgError) as exc:
            self.faults("controller cannot compute: safe state", str(exc))
            self.publish(stamp, None)
            return
        if out.saturated:
            self.faults("torque saturated", f"sample {stamp} ns")
        self.publish(stamp, out.tau)

    def publish(self, stamp: int, tau) -> None:
        """Publish ``tau`` (or the safe state if None) stamped with the sample."""
        if tau is None or not np.isfinite(tau).all():
            tau = self.ctl.safe_command()
            self.safe_count += 1
        self.pairing.commanded = True
        self._cmd = wire.torque_command_to_raw(stamp, tau)
        self.pub.publish(self._cmd)


def main(args=None) -> int:
    """Entry point of ``ros2 run prr_control impedance_controller``."""
    return run_node(ControllerNode, args=args)


if __name__ == "__main__":
    raise SystemExit(main())
