"""ROS node ``fts_evaluator``: contact metrics from the force-torque sensor and the planner.

Consumes the contact partner's wrench (``GT_CONTACT_WRENCH`` in simulation, a real
sensor's topic on hardware) and the planner's events. For every contact it publishes one
``CONTACT_METRICS`` message when the contact ends (and at shutdown for one still open),
and writes all contacts to ``output_json`` at shutdown. Peaks are compared with the
ISO/TS 15066 transient limit of ``body_region``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from rclpy.node import Node

from prr_fts.fts import ContactEvaluator, ContactMetrics
from prr_fts.iso import ISO_BODY_REGIONS
from prr_msgs_py import convert, topics, wire
from prr_msgs_py.names import FRAME_FTS
from prr_runtime.gate import Admit
from prr_runtime.node_tools import (
    FaultCounter,
    ParameterError,
    declare,
    diagnostics,
    publisher,
    run_node,
    sample_gate,
    subscription,
)


class FtsNode(Node):
    """Thin adapter around :class:`ContactEvaluator`."""

    def __init__(self, **kwargs):
        super().__init__("fts_evaluator", **kwargs)
        region = declare(
            self,
            "body_region",
            "lower_arm",
            "ISO/TS 15066 body region",
            choices=tuple(ISO_BODY_REGIONS),
        )
        self.output = declare(
            self, "output_json", "", "file for all contacts at shutdown ('' = none)"
        )
        out_dir = Path(self.output).resolve().parent
        if self.output and not (out_dir.is_dir() and os.access(out_dir, os.W_OK)):
            raise ParameterError(
                f"parameter 'output_json': directory of {self.output} does not exist or is not "
                "writable"
            )
        self.threshold = declare(
            self, "force_threshold", 0.0, "N: contact while |f| > this", 0.0, 100.0
        )
        self.dt = declare(self, "sample_time", 1e-3, "s", 1e-6, 1.0)
        self.eval = ContactEvaluator(self.dt, region)
        self.faults = FaultCounter(self.get_logger())
        self.resent = 0  # the plant re-sends a sample it has no command for: no fault
        diagnostics(
            self,
            "prr_fts/fts_evaluator",
            self.faults,
            lambda: {
                "last_stamp_ns": self.gate.last,
                "contacts": len(self.eval.contacts),
                "resent_samples": self.resent,
            },
        )
        self.gate = sample_gate(self, self.faults)
        self.pub = publisher(self, topics.CONTACT_METRICS)
        subscription(self, topics.GT_CONTACT_WRENCH, self.on_wrench, raw=True)
        subscription(self, topics.PLANNER_EVENTS, self.on_event)

    def on_wrench(self, data: bytes) -> None:
        """One (serialized) sensor sample."""
        try:
            stamp, w = convert.wrench6_from_msg(wire.WRENCH6.message(data), frame_id=FRAME_FTS)
        except convert.MessageError as exc:
            self.faults("rejected sensor wrench", str(exc))
            return
        verdict = self.gate.admit(stamp, "sensor sample")
        if verdict is Admit.RESENT:
            self.resent += 1
        if verdict is not Admit.NEW:
            return
        self.gate.accept(stamp)
        f = float(np.linalg.norm(w[:3]))
        done = self.eval.sample(stamp * 1e-9, f if f > self.threshold else 0.0)
        if done is not None:
            self.publish(done)

    def on_event(self, msg) -> None:
        """A planner event (detection, reaction start, ...)."""
        try:
            ev = convert.event_from_msg(msg)
        except convert.MessageError as exc:
            self.faults("rejected event", str(exc))
            return
        self.eval.event(ev.stamp_ns * 1e-9, ev.kind)

    def publish(self, c: ContactMetrics) -> None:
        """One ``prr_msgs/ContactMetrics`` per contact, in s and N."""
        text = f"contact {c.index}: peak {c.peak_force:.1f} N, duration " + (
            f"{c.duration * 1e3:.0f} ms" if c.duration is not None else "open"
        )
        self.pub.publish(convert.metrics_to_msg(**c.as_dict()))
        self.get_logger().info(text)

    def close(self) -> None:
        """Shutdown: write the JSON file, then report a contact still open if ROS still runs."""
        if self.output:
            self.eval.write_json(self.output, {"body_region": self.eval.region})
            print(
                f"fts_evaluator: {len(self.eval.contacts)} contacts written to {self.output}",
                flush=True,
            )
        if self.eval.contacts and self.eval.contacts[-1].end is None:
            try:
                self.publish(self.eval.contacts[-1])
            except Exception:  # the context may already be shut down by the signal
                pass


def main(args=None) -> int:
    """Entry point of ``ros2 run prr_fts fts_evaluator``."""
    return run_node(FtsNode, args=args)


if __name__ == "__main__":
    raise SystemExit(main())
