"""ROS node ``momentum_observer``: platform pose, twist and F^_ext from joint states.

For every joint-state sample k it publishes ``EST_ESTIMATE`` (prr_msgs/Estimate: all of
the following in one message, for the classifier and the planner) and, for tools, the
standard ``EST_PLATFORM_POSE`` (world), ``EST_PLATFORM_TWIST`` (world),
``EST_EXTERNAL_WRENCH`` (``platform_aligned``: force in world axes, moment about the
platform centre) and the detection residual on ``EST_DETECTION_WRENCH``
(``platform_aligned``) and ``EST_DETECTION_JOINT_TORQUE`` (active joints), all stamped k.
A standard topic nobody subscribes to is not encoded. Stale samples, and samples stamped ahead of the node's clock by
more than ``future_tolerance``, are ignored and counted; invalid ones (NaN, wrong size or names,
outside the workspace) are rejected, counted and produce no output.
"""

from __future__ import annotations

import numpy as np
import yaml
from rclpy.node import Node

from prr_estimation.observer import (
    DEFAULT_DETECTION_FILTER,
    DEFAULT_DETECTION_GAIN,
    DEFAULT_GAIN,
    MomentumObserver,
)
from prr_model.dynamics import COULOMB_EPS
from prr_model.kinematics import WorkspaceError
from prr_model.params import load_params
from prr_msgs_py import convert, topics, wire
from prr_runtime.gate import Admit
from prr_runtime.node_tools import (
    FaultCounter,
    ParameterError,
    declare,
    diagnostics,
    publisher,
    run_node,
    sample_gate,
    source_guard,
    subscription,
)


class ObserverNode(Node):
    """Thin adapter around :class:`MomentumObserver`."""

    def __init__(self, **kwargs):
        super().__init__("momentum_observer", **kwargs)
        gain = declare(
            self, "gain", list(DEFAULT_GAIN), "observer gain K_o per axis (1/s)", 0.1, 1000.0
        )
        det_gain = declare(
            self,
            "detection_gain",
            list(DEFAULT_DETECTION_GAIN),
            "gain of the detection residual per axis (1/s)",
            0.1,
            1000.0,
        )
        det_filter = declare(
            self,
            "detection_filter",
            DEFAULT_DETECTION_FILTER,
            "low-pass of the detection residual (1/s)",
            0.1,
            1000.0,
        )
        eps = declare(
            self, "coulomb_eps", COULOMB_EPS, "Coulomb smoothing velocity (rad/s)", 1e-6, 10.0
        )
        friction = declare(self, "friction", True, "model friction in beta")
        path = declare(self, "robot_params", "", "robot parameter file (empty: the installed one)")
        try:
            params = load_params(path or None)
        except (OSError, ValueError, KeyError, TypeError, yaml.YAMLError) as exc:
            raise ParameterError(f"parameter 'robot_params': {exc}") from exc
        self.observer = MomentumObserver(
            params,
            gain=gain,
            coulomb_eps=eps,
            friction=friction,
            detection_gain=det_gain,
            detection_filter=det_filter,
        )
        self.observer.warm_up()  # before the first sample, not during it
        self.faults = FaultCounter(self.get_logger())
        diagnostics(
            self,
            "prr_estimation/momentum_observer",
            self.faults,
            lambda: {"samples": self.observer.samples, "last_stamp_ns": self.gate.last},
        )
        self.gate = sample_gate(self, self.faults)
        self.pub_estimate = publisher(self, topics.EST_ESTIMATE)
        self.pubs = [  # the standard topics: (publisher, encoder, which output)
            (publisher(self, topics.EST_PLATFORM_POSE), wire.pose_to_raw, 0),
            (publisher(self, topics.EST_PLATFORM_TWIST), wire.twist_to_raw, 1),
            (publisher(self, topics.EST_EXTERNAL_WRENCH), wire.wrench_to_raw, 2),
            (publisher(self, topics.EST_DETECTION_WRENCH), wire.wrench_to_raw, 3),
            (publisher(self, topics.EST_DETECTION_JOINT_TORQUE), wire.torque_command_to_raw, 4),
        ]
        guard = source_guard(self, topics.JOINT_STATES, "expected_joint_state_publisher")
        subscription(self, topics.JOINT_STATES, self.on_joint_state, raw=True, guard=guard)
        self._out: tuple | None = None  # the last sample's: stamp, Estimate bytes, values
        self.get_logger().info(f"gain {gain} 1/s, model {params.source}; output delay 0 samples")

    def on_joint_state(self, data: bytes) -> None:
        """Estimate from one (serialized) joint-state sample and publish with its stamp."""
        try:
            stamp, q, qd, tau = convert.joint_state_from_msg(wire.JOINT_STATE.message(data))
        except convert.MessageError as exc:
            self.faults("rejected joint state", str(exc))
            return
        verdict = self.gate.admit(stamp, "joint state")
        if verdict is Admit.RESENT:  # the start-up handshake re-sends sample 0: answer again
            self._publish()
            return
        if verdict is not Admit.NEW:
            return
        try:
            out = self.observer.update(q, qd, tau)
        except (WorkspaceError, ValueError, np.linalg.LinAlgError) as exc:
            self.faults("joint state outside the model", str(exc))
            return
        self.gate.accept(stamp)
        values = (out.x, out.xd, out.F_ext, out.F_fast, out.tau_fast)
        self._out = (stamp, wire.estimate_to_raw(stamp, *values, out.qd), values)
        self._publish()

    def _publish(self) -> None:
        if self._out is None:
            return
        stamp, estimate, values = self._out
        self.pub_estimate.publish(estimate)
        for pub, encode, i in self.pubs:
            if pub.get_subscription_count():
                pub.publish(encode(stamp, values[i]))


def main(args=None) -> int:
    """Entry point of ``ros2 run prr_estimation momentum_observer``."""
    return run_node(ObserverNode, args=args)


if __name__ == "__main__":
    raise SystemExit(main())
