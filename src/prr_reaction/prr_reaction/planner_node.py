"""ROS node ``reactive_planner``: the desired platform trajectory, one sample ahead.

On the observer's estimate of sample k (pose and F^_ext, both stamped k) it publishes
the set-point of sample k + 1 on ``DESIRED_TRAJECTORY``: pose, twist, acceleration and
the controller's mode and stiffness in one message. The planner therefore adds one
sample of delay (the same in lockstep and real time); on its first estimate it also
sends the set-point of that sample so the controller can start.
"""

from __future__ import annotations

import numpy as np
from rclpy.node import Node

from prr_control.impedance import NOMINAL_STIFFNESS
from prr_msgs_py import convert, qos, topics
from prr_msgs_py.node_tools import FaultCounter, ParameterError, declare, run_node
from prr_sim.scenario import ScenarioError, load_scenario

from .loop import task_limits
from .planner import ReactivePlanner, Setpoint


class PlannerNode(Node):
    """Thin adapter around :class:`ReactivePlanner`."""

    def __init__(self, **kwargs):
        super().__init__("reactive_planner", **kwargs)
        name = declare(
            self, "scenario", "free_motion", "scenario name or YAML path (start pose, task)"
        )
        stiffness = declare(
            self, "stiffness", list(NOMINAL_STIFFNESS), "nominal K_d (N/m, N/m, N m/rad)", 0.0, 1e5
        )
        damping = declare(self, "damping_ratio", [1.0, 1.0, 1.0], "D_xi per axis", 0.01, 10.0)
        self.dt_ns = declare(
            self, "sample_time_ns", 1_000_000, "sample time (ns)", 1, 1_000_000_000
        )
        try:
            sc = load_scenario(name)
        except (ScenarioError, FileNotFoundError) as exc:
            raise ParameterError(f"parameter 'scenario': {exc}") from exc
        self.planner = ReactivePlanner(
            sc.start_pose, sc.task.waypoints, task_limits(sc), self.dt_ns * 1e-9, stiffness, damping
        )
        self.faults = FaultCounter(self.get_logger())
        self.poses: dict[int, np.ndarray] = {}
        self.wrenches: dict[int, np.ndarray] = {}
        self.last = -1
        self.started = False
        self.sent: list[Setpoint] = []
        self.pub = self.create_publisher(
            topics.TOPIC_TYPES[topics.DESIRED_TRAJECTORY],
            topics.DESIRED_TRAJECTORY,
            qos.COMMAND_QOS,
        )
        self.create_subscription(
            topics.TOPIC_TYPES[topics.EST_PLATFORM_POSE],
            topics.EST_PLATFORM_POSE,
            self.on_pose,
            qos.STATE_QOS,
        )
        self.create_subscription(
            topics.TOPIC_TYPES[topics.EST_EXTERNAL_WRENCH],
            topics.EST_EXTERNAL_WRENCH,
            self.on_wrench,
            qos.STATE_QOS,
        )
        self._msg = topics.TOPIC_TYPES[topics.DESIRED_TRAJECTORY]()
        self.get_logger().info(
            f"scenario '{sc.name}': task of {self.planner.task.duration:.3f} s; delay 1 sample"
        )

    def on_pose(self, msg) -> None:
        """Store the estimated pose of a sample."""
        try:
            stamp, x = convert.pose_from_msg(msg)
        except convert.MessageError as exc:
            self.faults("rejected pose", str(exc))
            return
        self.poses[stamp] = x
        self._try(stamp)

    def on_wrench(self, msg) -> None:
        """Store the estimated external wrench of a sample."""
        try:
            stamp, F = convert.wrench_from_msg(msg)
        except convert.MessageError as exc:
            self.faults("rejected wrench", str(exc))
            return
        self.wrenches[stamp] = F
        self._try(stamp)

    def _try(self, stamp: int) -> None:
        if stamp not in self.poses or stamp not in self.wrenches:
            return
        x, F = self.poses.pop(stamp), self.wrenches.pop(stamp)
        for d in (self.poses, self.wrenches):
            for s in [s for s in d if s < stamp]:
                del d[s]
        if stamp == self.last:  # a re-sent sample (start-up handshake): answer again
            for sp in self.sent:
                self.publish(sp)
            return
        if stamp < self.last:
            self.faults("stale estimate ignored", f"stamp {stamp} ns after {self.last} ns")
            return
        self.last = stamp
        k = stamp // self.dt_ns
        self.sent = [] if self.started else [self.planner.initial(k)]
        self.started = True
        self.sent.append(self.planner.step(k, F, x))
        for sp in self.sent:
            self.publish(sp)

    def publish(self, sp: Setpoint) -> None:
        """Send one set-point stamped with the sample it is for."""
        imp = sp.impedance
        msg = convert.trajectory_to_msg(
            sp.stamp_sample * self.dt_ns,
            sp.x,
            sp.xd,
            sp.xdd,
            impedance=(int(imp.mode), imp.stiffness, imp.damping_ratio),
            msg=self._msg,
        )
        self.pub.publish(msg)


def main(args=None) -> int:
    """Entry point of ``ros2 run prr_reaction reactive_planner``."""
    return run_node(PlannerNode, args=args)


if __name__ == "__main__":
    raise SystemExit(main())
