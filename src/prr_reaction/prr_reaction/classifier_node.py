"""ROS node ``clamping_classifier``: collision or clamping, and the clamping chain.

For the observer's estimate of sample k (pose, twist, F^_ext and the detection residual
F^_fast, all stamped k) it publishes the classification of sample k on ``CLASSIFICATION``
(prr_msgs/Classification) with the networks' probabilities and the line of action's
distances to the joints. The planner uses it one sample later.
"""

from __future__ import annotations

import zipfile

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_msgs_py import topics, wire
from prr_reaction.classifier import MODEL_DIR, ContactClassifier
from prr_reaction.features import FastFeatures
from prr_runtime.gate import Admit
from prr_runtime.node_tools import (
    FaultCounter,
    ParameterError,
    StampSync,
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
            self.classifier = ContactClassifier.load(Kinematics(load_params()), models or MODEL_DIR)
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
        self.sync = StampSync(("pose", "twist", "wrench", "wrench_fast"))
        self.gate = sample_gate(self, self.faults)
        self.pub = publisher(self, topics.CLASSIFICATION)
        for kind in self.sync.names:
            topic, conv = wire.ESTIMATES[kind]
            subscription(
                self,
                topic,
                lambda m, kind=kind, conv=conv: self.on_estimate(kind, conv, m),
                raw=True,
                guard=source_guard(self, topic, "expected_estimate_publisher", "momentum_observer"),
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

    def on_estimate(self, kind: str, conv, msg) -> None:
        """Collect the estimates of a sample; classify when all are there."""
        done = self.sync.feed(kind, conv, msg, self.faults, self.gate)
        if done is None:
            return
        stamp, got = done
        self.watch.seen(stamp)
        x, F = got["pose"], got["wrench"]
        verdict = self.gate.admit(stamp, "estimate")
        if verdict is Admit.RESENT:  # re-sent sample: answer again
            if self._last is not None:
                self.pub.publish(self._last)
            return
        if verdict is not Admit.NEW:
            return
        try:
            c = self.classifier.classify(stamp, F, x, got["twist"], got["wrench_fast"])
            row = self._distances.row(F, x)  # F^_ext, d, d_A, d_B as the classifier has them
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
