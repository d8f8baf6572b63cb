"""ROS node ``visualizer``: the run as ``visualization_msgs/MarkerArray`` for RViz and Foxglove.

Publishes ``topics.VISUALIZATION`` (frame ``world``) on a steady timer at ``rate`` Hz, off the
1 kHz sample path: its subscriptions (joint states, estimated wrench, classification,
set-point, with a queue of one, and the planner's events) only keep the newest bytes, and
each tick decodes those and draws :func:`prr_viz.markers.scene`. The robot is drawn from the
measured joint states (direct kinematics of ``prr_model``); each marker is stamped with the
joint-state sample it shows. Nothing of the graph consumes the markers, so the node changes
no other message; it is started with the graph on request (``load_graph(visualize=True)``).

    ros2 run prr_viz visualizer --ros-args -p use_sim_time:=true -p scenario:=platform_collision
"""

from __future__ import annotations

import collections

from geometry_msgs.msg import Point
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_msgs_py import convert, stamps, topics, wire
from prr_msgs_py.names import FRAME_WORLD
from prr_runtime.node_tools import (
    FaultCounter,
    ParameterError,
    declare,
    diagnostics,
    run_node,
    subscription,
)
from prr_sim.scenario import ScenarioError, load_scenario
from prr_viz import markers

MARKER_TYPES = {
    "lines": Marker.LINE_LIST,
    "points": Marker.SPHERE_LIST,
    "triangles": Marker.TRIANGLE_LIST,
    "arrow": Marker.ARROW,
    "strip": Marker.LINE_STRIP,
    "cylinder": Marker.CYLINDER,
    "text": Marker.TEXT_VIEW_FACING,
}
"""The Marker type of each :data:`prr_viz.markers.KINDS` entry."""

NAMESPACE_PREFIX = "prr/"


def to_marker(shape: markers.Shape, marker_id: int, stamp_ns: int, msg: Marker) -> Marker:
    """Fill ``msg`` with ``shape`` (frame ``FRAME_WORLD``, stamp of the sample shown)."""
    stamps.ns_to_stamp(stamp_ns, msg.header.stamp)
    msg.header.frame_id = FRAME_WORLD
    msg.ns, msg.id = NAMESPACE_PREFIX + shape.ns, marker_id
    msg.type = MARKER_TYPES[shape.kind]
    if not shape.visible:
        msg.action = Marker.DELETE
        msg.points = []
        msg.text = ""
        return msg
    msg.action = Marker.ADD
    msg.color = ColorRGBA(r=shape.color[0], g=shape.color[1], b=shape.color[2], a=shape.color[3])
    pts = shape.points
    s = float(shape.size)
    pos = msg.pose.position
    pos.x = pos.y = pos.z = 0.0
    if shape.kind in ("cylinder", "text"):
        c = pts.mean(axis=0)
        pos.x, pos.y, pos.z = float(c[0]), float(c[1]), float(c[2])
        msg.points = []
    else:
        msg.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in pts]
    sc = msg.scale
    if shape.kind in ("lines", "strip"):
        sc.x, sc.y, sc.z = s, 0.0, 0.0
    elif shape.kind == "points":
        sc.x = sc.y = sc.z = s
    elif shape.kind == "triangles":
        sc.x = sc.y = sc.z = 1.0
    elif shape.kind == "arrow":  # shaft diameter, head diameter, head length
        sc.x, sc.y, sc.z = s, 2.5 * s, 3.0 * s
    elif shape.kind == "cylinder":
        sc.x = sc.y = s
        sc.z = float(pts[1, 2] - pts[0, 2])
    else:
        sc.x, sc.y, sc.z = 0.0, 0.0, s
    msg.text = shape.text
    return msg


class VisualizerNode(Node):
    """Thin adapter: newest inputs in, :func:`prr_viz.markers.scene` out, at ``rate`` Hz."""

    def __init__(self, **kwargs):
        super().__init__("visualizer", **kwargs)
        scenario = declare(
            self, "scenario", "", "scenario whose contact partner is drawn ('' = none)"
        )
        self.rate = declare(
            self,
            "rate",
            30.0,
            "Hz of /prr/visualization (steady wall clock)",
            0.5,
            100.0,
            apply=self._set_rate,
        )
        d = markers.Style()
        self.style = markers.Style(
            force_scale=declare(
                self, "force_scale", d.force_scale, "m of force arrow per N", 1e-5, 1.0
            ),
            min_force=declare(
                self,
                "min_force",
                d.min_force,
                "N of |f^| below which no line of action, arrow or clamp is drawn",
                0.0,
                1e4,
            ),
        )
        self.partner = None
        if scenario:
            try:
                self.partner = load_scenario(scenario).partner
            except (ScenarioError, FileNotFoundError) as exc:
                raise ParameterError(f"parameter 'scenario': {exc}") from exc
        self.kin = Kinematics(load_params())
        self.faults = FaultCounter(self.get_logger())
        self.latest: dict[str, bytes] = {}
        self.recent_cls: collections.deque[bytes] = collections.deque(maxlen=50)
        self.phase, self.target = "", None
        self.reaction_cls = None  # the classification a running reaction started on
        self.drawn = -1  # stamp of the joint state last drawn
        self.published = 0
        self.pub = self.create_publisher(
            MarkerArray, topics.VISUALIZATION, topics.VISUALIZATION_QOS
        )
        self.msg = MarkerArray(markers=[Marker() for _ in markers.NAMESPACES])
        for name in (
            topics.JOINT_STATES,
            topics.EST_EXTERNAL_WRENCH,
            topics.CLASSIFICATION,
            topics.DESIRED_TRAJECTORY,
        ):
            subscription(self, name, lambda data, n=name: self._keep(n, data), raw=True, depth=1)
        subscription(self, topics.PLANNER_EVENTS, self.on_event)
        diagnostics(
            self,
            "prr_viz/visualizer",
            self.faults,
            lambda: {
                "published": self.published,
                "last_stamp_ns": self.drawn,
                "rate_hz": self.rate,
                "phase": self.phase or "task",
            },
        )
        self.timer = None
        self._set_rate(self.rate)

    def _set_rate(self, rate: float) -> None:
        if self.timer is not None:
            self.destroy_timer(self.timer)
        self.rate = float(rate)
        self.timer = self.create_timer(
            1.0 / self.rate, self.tick, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )

    def _keep(self, name: str, data: bytes) -> None:
        self.latest[name] = data
        if name == topics.CLASSIFICATION:
            self.recent_cls.append(data)

    def on_event(self, msg) -> None:
        """A planner event: the phase text, and the target of a reaction."""
        try:
            ev = convert.event_from_msg(msg)
        except convert.MessageError as exc:
            self.faults("rejected event", str(exc))
            return
        stamp, kind = ev.stamp_ns, ev.kind
        self.phase = kind
        if kind == "reaction_start":
            self.target = ev.target
            self.reaction_cls = self._classification_before(stamp)
        elif kind in markers.RETARGETS and ev.target is not None:
            self.target = ev.target
        elif kind in markers.IDLE_PHASES:
            self.target, self.reaction_cls = None, None

    def _decode(self, name: str, read):
        data = self.latest.get(name)
        if data is None:
            return None
        try:
            return read(data)
        except convert.MessageError as exc:
            self.latest.pop(name)
            self.faults(f"rejected {name}", str(exc))
            return None

    def _classification(self) -> markers.Classification | None:
        c = self._decode(
            topics.CLASSIFICATION,
            lambda d: convert.classification_from_msg(wire.CLASSIFICATION.message(d)),
        )
        return None if c is None else markers.Classification(*c[1:])

    def _classification_before(self, stamp: int) -> markers.Classification | None:
        """The newest classification of a sample before ``stamp`` (ns): what the planner had."""
        best = None
        for data in self.recent_cls:
            try:
                c = convert.classification_from_msg(wire.CLASSIFICATION.message(data))
            except convert.MessageError:
                continue
            if c[0] < stamp and (best is None or c[0] > best[0]):
                best = c
        return None if best is None else markers.Classification(*best[1:])

    def tick(self) -> None:
        """Draw the newest joint state, if there is one not drawn yet."""
        js = self._decode(
            topics.JOINT_STATES, lambda d: convert.joint_state_from_msg(wire.JOINT_STATE.message(d))
        )
        if js is None or js[0] == self.drawn:
            return
        stamp, q = js[0], js[1]
        wrench = self._decode(topics.EST_EXTERNAL_WRENCH, wire.ESTIMATES["wrench"][1])
        cls = self.reaction_cls or self._classification()
        sp = self._decode(
            topics.DESIRED_TRAJECTORY,
            lambda d: convert.setpoint_from_msg(wire.SETPOINT.message(d), frame_id=FRAME_WORLD),
        )
        try:
            cfg = markers.robot_from_joints(self.kin, q)
            shapes = markers.scene(
                self.kin,
                cfg,
                F=None if wrench is None else wrench[1],
                classification=cls,
                phase=self.phase,
                mode=None if sp is None else sp[4][0],
                desired=None if sp is None else sp[1],
                target=self.target,
                partner=self.partner,
                style=self.style,
            )
        except ValueError as exc:  # includes WorkspaceError of a desired pose out of reach
            self.faults("cannot draw the sample", str(exc))
            return
        for i, (shape, m) in enumerate(zip(shapes, self.msg.markers, strict=True)):
            to_marker(shape, i, stamp, m)
        self.pub.publish(self.msg)
        self.drawn = stamp
        self.published += 1


def main(args=None) -> int:
    """Entry point of ``ros2 run prr_viz visualizer``."""
    return run_node(VisualizerNode, args=args)


if __name__ == "__main__":
    raise SystemExit(main())
