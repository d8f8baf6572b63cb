"""ROS node ``clamping_classifier``: collision or clamping, and the clamping chain.

For the observer's estimate of sample k (``EST_ESTIMATE``: pose, twist, F^_ext and the
detection residual F^_fast, stamped k) it publishes the classification of sample k on ``CLASSIFICATION``
(prr_msgs/Classification) with the networks' probabilities and the line of action's
distances to the joints. The planner uses it one sample later.
"""

from __future__ import annotations

import zipfile

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_msgs_py import convert, topics, wire
from prr_msgs_py.stamps import NS_PER_S
from prr_reaction.classifier import MODEL_DIR, ContactClassifier
from prr_reaction.features import FastFeatures
from prr_runtime.gate import Admit
from prr_runtime.node_tools import (
    FaultCounter,
    ParameterError,
    declare,
    diagnostics,
    input_watch,
    publisher,
    run_node,
    sample_gate,
    source_guard,
    subscription,
)


class ClassifierNode(Node):
    """Thin adapter around :class:`ContactClassifier`."""

    def __init__(self, **kwargs):
        super().__init__("clamping_classifier", **kwargs)
        models = declare(
            self, "model_dir", "", "directory of clamp_fnn.npz and chain_fnn.npz (empty: shipped)"
        )
        try:
            params = load_params()
            self.classifier = ContactClassifier.load(
                Kinematics(params), models or MODEL_DIR, step=round(params.sample_time * NS_PER_S)
            )
        except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
            raise ParameterError(f"parameter 'model_dir': cannot load the networks: {exc}") from exc
        self.classifier.warm_up()  # before the first sample, not during it
        self.faults = FaultCounter(self.get_logger())
        diagnostics(
            self,
            "prr_reaction/clamping_classifier",
            self.faults,
            lambda: {"last_stamp_ns": self.gate.last},
        )
        self.gate = sample_gate(self, self.faults)
        self.pub = publisher(self, topics.CLASSIFICATION)
        subscription(
            self,
            topics.EST_ESTIMATE,
            self.on_estimate,
            raw=True,
            guard=source_guard(
                self, topics.EST_ESTIMATE, "expected_estimate_publisher", "momentum_observer"
            ),
        )
        self._last: bytes | None = None
        self._distances = FastFeatures(self.classifier.kin)
        self.watch = input_watch(
            self, "the observer's estimates", "no classification until they are back"
        )
        self.create_timer(0.05, self.watch.check, clock=Clock(clock_type=ClockType.STEADY_TIME))
        c = self.classifier
        self.get_logger().info(
            f"networks: clamp {c.clamp.feature_set} {[w.shape[1] for w in c.clamp.weights]}, "
            f"chain {c.chain.feature_set} {[w.shape[1] for w in c.chain.weights]}; output for the sample it used"
        )

    def on_estimate(self, data) -> None:
        """Classify the estimate of one sample (serialized ``prr_msgs/Estimate``)."""
        try:
            est = wire.read_estimate(data)
        except convert.MessageError as exc:
            self.faults("rejected estimate", str(exc))
            return
        stamp, x, F = est.stamp_ns, est.x, est.F
        verdict = self.gate.admit(stamp, "estimate")
        if verdict is Admit.FUTURE:
            return
        self.watch.seen(stamp)
        if verdict is Admit.RESENT:  # re-sent sample: answer again
            if self._last is not None:
                self.pub.publish(self._last)
            return
        if verdict is not Admit.NEW:
            return
        try:
            row = self._distances.row(F, x)  # F^_ext, d, d_A, d_B as the classifier has them
            c = self.classifier.classify(stamp, F, x, est.xd, est.F_fast)  # kept if it classifies
            raw = wire.classification_to_raw(
                stamp, c.clamping, c.p_clamping, c.chain, c.p_chain, row[3:6], row[6:9], row[9:12]
            )
        except ValueError as exc:
            self.faults("rejected estimate: cannot classify", str(exc))
            return
        self.gate.accept(stamp)
        self._last = raw
        self.pub.publish(raw)


def main(args=None) -> int:
    """Entry point of ``ros2 run prr_reaction clamping_classifier``."""
    return run_node(ClassifierNode, args=args)


if __name__ == "__main__":
    raise SystemExit(main())
