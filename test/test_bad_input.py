"""Bad input on every input topic of every node: NaN, +-Inf, wrong array sizes, wrong joint
names, malformed stamps and structure, wrong frame ids.

Each node runs in-process (``helpers.ros.InProcessNode``); a message is handed to the
node's own subscription callback as the executor would hand it over. For every fault the
message is rejected (no output is derived from it, or the safe state where the node must
answer the sample), counted once in ``node.faults``, and the node carries on with the next
valid sample. Over all cases the controller never publishes a non-finite torque and the
plant never takes a bad command as the one to apply. A fault a node does not handle yet is
an ``xfail(strict=True)`` whose reason is the fix.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np
import pytest
from helpers.ros import InProcessNode
from rclpy.serialization import serialize_message

from prr_control.controller_node import ControllerNode
from prr_estimation.observer_node import ObserverNode
from prr_fts.fts_node import FtsNode
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_msgs_py import convert, topics
from prr_msgs_py.names import ACTIVE_JOINT_NAMES, JOINT_NAMES
from prr_reaction.classifier_node import ClassifierNode
from prr_reaction.planner_node import PlannerNode
from prr_sim.plant_node import PlantNode

MS = 1_000_000
NAN, INF = math.nan, math.inf
Fault = tuple[str, Callable]  # (id, mutate: message -> None), applied to a copy of a valid one


# ---------------------------------------------------------------- valid messages
_KIN = Kinematics(load_params())
_CFG = _KIN.inverse(np.zeros(3))
Q0 = np.concatenate([_CFG.qa, _CFG.qp])


def joint_state(k: int):
    """The plant's joint state of sample k, at the home pose, at rest."""
    return convert.joint_state_to_msg(k * MS, Q0, np.zeros(6), np.zeros(6))


def command(k: int, tau=(0.5, -0.5, 0.25)):
    """The controller's torque command of sample k."""
    return convert.torque_command_to_msg(k * MS, tau)


def setpoint(k: int):
    """The planner's set-point of sample k: 1 cm from home, nominal impedance."""
    return convert.setpoint_to_msg(
        k * MS,
        (0.01, 0.0, 0.0),
        np.zeros(3),
        np.zeros(3),
        (0, (2000.0, 2000.0, 85.0), (1.0, 1.0, 1.0)),
    )


def estimate(k: int):
    """The observer's estimate of sample k (prr_msgs/Estimate): home, at rest, no contact."""
    z = (0.0, 0.0, 0.0)
    return convert.estimate_to_msg(k * MS, z, z, z, z, z, np.zeros(6))


def classification(k: int):
    """The classifier's verdict on sample k: collision."""
    return convert.classification_to_msg(k * MS, False, 0.1, 0, (0.8, 0.1, 0.1))


def sensor(k: int, force: float = 0.0):
    """The contact partner's sensor wrench of sample k (``force`` N along x)."""
    return convert.wrench6_to_msg(k * MS, (force, 0.0, 0.0, 0.0, 0.0, 0.0))


def event(k: int, kind: str = "detection"):
    """A planner event at sample k."""
    return convert.event_to_msg(k * MS, kind)


def deliver(node, topic: str, msg) -> None:
    """Hand ``msg`` to the node's subscription(s) of ``topic``, as the executor does."""
    subs = [s for s in node.subscriptions if s.topic_name == node.resolve_topic_name(topic)]
    assert subs, f"{node.get_name()} has no subscription to {topic}"
    for s in subs:
        s.callback(serialize_message(msg) if s.raw else msg)


# ---------------------------------------------------------------- fault catalogues
def _set(path: str, value) -> Callable:
    """A mutation setting the attribute or item at a dotted path (``points.0.transforms``)."""

    def mutate(msg) -> None:
        *parts, last = path.split(".")
        obj = msg
        for p in parts:
            obj = obj[int(p)] if p.isdigit() else getattr(obj, p)
        if last.isdigit():
            obj[int(last)] = value
        else:
            setattr(obj, last, value)

    return mutate


def _stamp_fault() -> Fault:
    return "stamp-nanosec-out-of-range", _set("header.stamp.nanosec", 1_500_000_000)


def _values(msg, field: str) -> list[float]:
    return list(getattr(msg, field))


def _resize(field: str, n: int) -> Callable:
    def mutate(msg) -> None:
        v = _values(msg, field)
        setattr(msg, field, (v + [0.0] * n)[:n])

    return mutate


def _drop_joint(msg) -> None:
    msg.name = list(msg.name)[:-1]
    for f in ("position", "velocity", "effort"):
        if len(getattr(msg, f)):
            setattr(msg, f, _values(msg, f)[:-1])


def _add_joint(msg) -> None:
    msg.name = [*msg.name, "chain4_active"]
    for f in ("position", "velocity", "effort"):
        if len(getattr(msg, f)):
            setattr(msg, f, [*_values(msg, f), 0.0])


def _names(names: tuple[str, ...], fields: tuple[str, ...]) -> Callable:
    def mutate(msg) -> None:
        msg.name = list(names)
        for f in fields:
            setattr(msg, f, [0.1] * len(names))

    return mutate


def joint_faults(fields: tuple[str, ...], other_names: tuple[str, ...]) -> Iterator[Fault]:
    """Faults of a JointState whose ``fields`` hold one value per name."""
    n = len(JOINT_NAMES) if "position" in fields else len(ACTIVE_JOINT_NAMES)
    for f in fields:
        for label, v in (("nan", NAN), ("+inf", INF), ("-inf", -INF)):
            yield f"{f}-{label}", _set(f"{f}.1", v)
        yield f"{f}-empty", _resize(f, 0)
        yield f"{f}-short", _resize(f, n - 1)
        yield f"{f}-long", _resize(f, n + 1)
    for f in {"position", "velocity"} - set(fields):
        yield f"{f}-not-empty", _resize(f, n)
    yield "names-and-values-empty", _names((), fields)
    yield "name-unknown", _set("name.0", "bogus")
    yield "name-duplicate", lambda m: _set("name.1", m.name[0])(m)
    yield "name-missing", _drop_joint
    yield "name-extra", _add_joint
    yield "names-of-the-other-joint-topic", _names(other_names, fields)
    yield _stamp_fault()


def xyz_faults(prefix: str, label: str) -> Iterator[Fault]:
    """NaN and +-Inf in one component of a vector."""
    for name, v in (("nan", NAN), ("+inf", INF), ("-inf", -INF)):
        yield f"{label}-{name}", _set(prefix, v)


def trajectory_faults() -> Iterator[Fault]:
    """Faults of the set-point (prr_msgs/ImpedanceSetpoint)."""
    for label, v in (("nan", NAN), ("+inf", INF), ("-inf", -INF)):
        yield f"pose-x-{label}", _set("pose.0", v)
    yield "pose-phi-nan", _set("pose.2", NAN)
    yield "twist-nan", _set("twist.0", NAN)
    yield "acceleration-inf", _set("acceleration.2", INF)
    yield "stiffness-nan", _set("stiffness.1", NAN)
    yield "stiffness-inf", _set("stiffness.0", INF)
    yield "damping-nan", _set("damping_ratio.0", NAN)
    yield "mode-unknown", _set("mode", 3)
    yield "mode-255", _set("mode", 255)
    yield _stamp_fault()
    yield "frame-platform", _set("header.frame_id", "platform")


def pose_faults() -> Iterator[Fault]:
    """Faults of a planar PoseStamped in ``world``."""
    yield from xyz_faults("pose.position.x", "x")
    yield "orientation-nan", _set("pose.orientation.w", NAN)
    yield "orientation-inf", _set("pose.orientation.z", INF)
    yield "not-planar", _set("pose.position.z", 0.1)
    yield "orientation-not-unit", _set("pose.orientation.w", 2.0)
    yield (
        "rotation-about-x",
        lambda m: (
            _set("pose.orientation.x", 1.0)(m),
            _set("pose.orientation.w", 0.0)(m),
        ),
    )
    yield "unreachable-pose", _set("pose.position.x", 5.0)
    yield _stamp_fault()
    yield "frame-platform", _set("header.frame_id", "platform")


def twist_faults() -> Iterator[Fault]:
    """Faults of a planar TwistStamped in ``world``."""
    yield from xyz_faults("twist.linear.x", "v_x")
    yield "w_z-nan", _set("twist.angular.z", NAN)
    yield "not-planar-angular-x", _set("twist.angular.x", 0.5)
    yield "not-planar-linear-z", _set("twist.linear.z", 0.1)
    yield _stamp_fault()
    yield "frame-platform", _set("header.frame_id", "platform")


def wrench_faults(frame: str, field: str = "wrench", header: bool = True) -> Iterator[Fault]:
    """Faults of a WrenchStamped, or of the wrench ``field`` of another message (the
    unused components must be finite too); ``header``: with the stamp and frame faults."""
    yield from xyz_faults(f"{field}.force.x", "f_x")
    yield "m_z-nan", _set(f"{field}.torque.z", NAN)
    yield "f_z-nan", _set(f"{field}.force.z", NAN)
    yield "t_x-inf", _set(f"{field}.torque.x", INF)
    if header:
        yield _stamp_fault()
        yield f"frame-{frame}", _set("header.frame_id", frame)


def estimate_faults(checks_reach: bool) -> Iterator[Fault]:
    """Faults of a prr_msgs/Estimate: of its pose, twist, both wrenches and the joint
    residual, and of its header (stamp, a frame other than world); ``checks_reach``: with an
    unreachable pose (the classifier checks it, the planner plans from it)."""
    for part, faults in (
        ("pose", pose_faults()),
        ("twist", twist_faults()),
        ("wrench", wrench_faults("platform", header=False)),
        ("detection_wrench", wrench_faults("platform", "detection_wrench", header=False)),
    ):
        for fault, mutate in faults:
            if fault.startswith(("stamp", "frame")) or (
                fault == "unreachable-pose" and not checks_reach
            ):
                continue
            yield f"{part}-{fault}", mutate
    for label, v in (("nan", NAN), ("+inf", INF), ("-inf", -INF)):
        yield f"detection_joint_torque-{label}", _set("detection_joint_torque.1", v)
    yield _stamp_fault()
    yield "frame-platform_aligned", _set("header.frame_id", "platform_aligned")


def classification_faults() -> Iterator[Fault]:
    """Faults of a classification (prr_msgs/Classification)."""
    yield "p-nan", _set("p_chain.0", NAN)
    yield "p-inf", _set("p_clamping", INF)
    yield "p-above-1", _set("p_chain.1", 1.5)
    yield "p-negative", _set("p_chain.2", -0.1)
    yield "contact-2", _set("contact", 2)
    yield "collision-with-chain", _set("chain", 2)
    yield "clamping-chain-0", lambda m: (_set("contact", 1)(m), _set("chain", 0)(m))
    yield "clamping-chain-4", lambda m: (_set("contact", 1)(m), _set("chain", 4)(m))
    yield _stamp_fault()


def event_faults() -> Iterator[Fault]:
    """Faults of a planner event (prr_msgs/PlannerEvent)."""
    yield "kind-unknown", _set("kind", 99)
    yield "chain-5", _set("chain", 5)
    yield "target-nan", lambda m: (_set("has_target", True)(m), _set("target.1", NAN)(m))
    yield "wrench-inf", lambda m: (_set("has_wrench", True)(m), _set("wrench.0", INF)(m))
    yield _stamp_fault()


# ---------------------------------------------------------------- per node: what must happen
def bad(make: Callable, mutate: Callable, k: int):
    """A valid message of sample k, then broken by ``mutate``."""
    msg = make(k)
    mutate(msg)
    return msg


def rejected_once(node) -> None:
    """Exactly one fault counted, as a rejected input."""
    counts = node.faults.counts
    assert node.faults.total == 1, counts
    assert any("rejected" in reason for reason in counts), counts


def stamps(msgs) -> list[int]:
    """Header stamps (ns) of published messages."""
    return [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs]


def observer_joint_states(mutate, stamp_fault: bool) -> None:
    with InProcessNode(ObserverNode) as n:
        deliver(n.node, topics.JOINT_STATES, joint_state(0))
        deliver(n.node, topics.JOINT_STATES, bad(joint_state, mutate, 1))
        deliver(n.node, topics.JOINT_STATES, joint_state(2))
        rejected_once(n.node)
        for topic in (topics.EST_PLATFORM_POSE, topics.EST_PLATFORM_TWIST):
            assert stamps(n.sent[topic]) == [0, 2 * MS]
        out = n.sent[topics.EST_EXTERNAL_WRENCH]
        assert stamps(out) == [0, 2 * MS]
        for m in out:
            convert.wrench_from_msg(m)  # raises on a non-finite value


def _controller_commands(n) -> list[tuple[int, np.ndarray]]:
    """Every published torque command, decoded (which raises on NaN/Inf)."""
    return [convert.torque_command_from_msg(m) for m in n.sent[topics.JOINT_COMMAND]]


def _controller_run(deliveries, stamp_fault: bool) -> None:
    with InProcessNode(ControllerNode) as n:
        for topic, msg in deliveries:
            deliver(n.node, topic, msg)
        rejected_once(n.node)
        cmds = _controller_commands(n)
        if stamp_fault:  # the sample cannot be named: no answer (the plant counts a miss)
            assert [s for s, _ in cmds] == [0, 2 * MS]
        else:  # the sample is answered with the safe state (zero-g: zero torque here)
            assert [s for s, _ in cmds] == [0, MS, 2 * MS]
            assert np.all(cmds[1][1] == 0.0)
        assert np.abs(cmds[0][1]).max() > 1.0 and np.abs(cmds[-1][1]).max() > 1.0


def controller_joint_states(mutate, stamp_fault: bool) -> None:
    _controller_run(
        [(topics.DESIRED_TRAJECTORY, setpoint(k)) for k in range(3)]
        + [
            (topics.JOINT_STATES, joint_state(0)),
            (topics.JOINT_STATES, bad(joint_state, mutate, 1)),
            (topics.JOINT_STATES, joint_state(2)),
        ],
        stamp_fault,
    )


def controller_setpoints(mutate, stamp_fault: bool) -> None:
    _controller_run(
        [
            (topics.DESIRED_TRAJECTORY, setpoint(0)),
            (topics.DESIRED_TRAJECTORY, bad(setpoint, mutate, 1)),
            (topics.DESIRED_TRAJECTORY, setpoint(2)),
        ]
        + [(topics.JOINT_STATES, joint_state(k)) for k in range(3)],
        stamp_fault,
    )


def _plant_commands(mode: str) -> Callable:
    def run(mutate, stamp_fault: bool) -> None:
        with InProcessNode(PlantNode, mode=mode) as n:
            node = n.node
            deliver(node, topics.JOINT_COMMAND, bad(command, mutate, 0))
            rejected_once(node)
            assert node.cmd is None  # lockstep: nothing to apply for sample 0
            assert np.all(node.latest_cmd == 0.0) and node.latest_cmd_wall == -math.inf
            deliver(node, topics.JOINT_COMMAND, command(0))  # the valid one is taken
            applied = node.cmd if mode == "lockstep" else node.latest_cmd
            np.testing.assert_array_equal(applied, [0.5, -0.5, 0.25])

    return run


def _estimates(node, k: int, mutate=None) -> None:
    """The estimate of sample k (broken by ``mutate``, if given)."""
    deliver(node, topics.EST_ESTIMATE, estimate(k) if mutate is None else bad(estimate, mutate, k))


def classifier_estimates(mutate, stamp_fault: bool) -> None:
    with InProcessNode(ClassifierNode) as n:
        _estimates(n.node, 0)
        _estimates(n.node, 1, mutate)
        _estimates(n.node, 2)
        rejected_once(n.node)
        out = n.sent[topics.CLASSIFICATION]
        assert stamps(out) == [0, 2 * MS]
        for m in out:
            convert.classification_from_msg(m)


def planner_estimates(mutate, stamp_fault: bool) -> None:
    with InProcessNode(PlannerNode) as n:
        _estimates(n.node, 0)
        _estimates(n.node, 1, mutate)
        _estimates(n.node, 2)
        rejected_once(n.node)
        out = n.sent[topics.DESIRED_TRAJECTORY]
        assert stamps(out) == [0, MS, 3 * MS]  # nothing planned from sample 1
        for m in out:
            convert.setpoint_from_msg(m)  # raises on a non-finite value


def planner_classification(mutate, stamp_fault: bool) -> None:
    with InProcessNode(PlannerNode) as n:
        _estimates(n.node, 0)
        deliver(n.node, topics.CLASSIFICATION, bad(classification, mutate, 0))
        _estimates(n.node, 1)
        deliver(n.node, topics.CLASSIFICATION, classification(1))
        _estimates(n.node, 2)
        rejected_once(n.node)
        assert stamps(n.sent[topics.DESIRED_TRAJECTORY]) == [0, MS, 2 * MS, 3 * MS]


def fts_sensor(mutate, stamp_fault: bool) -> None:
    with InProcessNode(FtsNode) as n:
        deliver(n.node, topics.GT_CONTACT_WRENCH, sensor(0))
        deliver(n.node, topics.GT_CONTACT_WRENCH, bad(sensor, mutate, 1))
        deliver(n.node, topics.GT_CONTACT_WRENCH, sensor(2, 10.0))
        rejected_once(n.node)
        (c,) = n.node.eval.contacts  # the contact starts at sample 2, finite peak
        assert c.start == pytest.approx(2e-3) and c.peak_force == pytest.approx(10.0)


def fts_events(mutate, stamp_fault: bool) -> None:
    with InProcessNode(FtsNode) as n:
        deliver(n.node, topics.GT_CONTACT_WRENCH, sensor(0, 10.0))
        deliver(n.node, topics.PLANNER_EVENTS, bad(event, mutate, 0))
        rejected_once(n.node)
        (c,) = n.node.eval.contacts
        assert c.detection is None
        deliver(n.node, topics.PLANNER_EVENTS, event(0))
        assert c.detection == pytest.approx(0.0)


# ---------------------------------------------------------------- the matrix
INPUTS = [
    # node, topic, run, faults, {fault id: xfail reason}
    (
        "mujoco_plant/lockstep",
        topics.JOINT_COMMAND,
        _plant_commands("lockstep"),
        list(joint_faults(("effort",), JOINT_NAMES)),
        {},
    ),
    (
        "mujoco_plant/realtime",
        topics.JOINT_COMMAND,
        _plant_commands("realtime"),
        list(joint_faults(("effort",), JOINT_NAMES)),
        {},
    ),
    (
        "momentum_observer",
        topics.JOINT_STATES,
        observer_joint_states,
        list(joint_faults(("position", "velocity", "effort"), ACTIVE_JOINT_NAMES)),
        {},
    ),
    (
        "impedance_controller",
        topics.JOINT_STATES,
        controller_joint_states,
        list(joint_faults(("position", "velocity", "effort"), ACTIVE_JOINT_NAMES)),
        {},
    ),
    (
        "impedance_controller",
        topics.DESIRED_TRAJECTORY,
        controller_setpoints,
        list(trajectory_faults()),
        {},
    ),
    (
        "clamping_classifier",
        topics.EST_ESTIMATE,
        classifier_estimates,
        list(estimate_faults(checks_reach=True)),
        {},
    ),
    (
        "reactive_planner",
        topics.EST_ESTIMATE,
        planner_estimates,
        list(estimate_faults(checks_reach=False)),  # planned from, not checked
        {},
    ),
    (
        "reactive_planner",
        topics.CLASSIFICATION,
        planner_classification,
        list(classification_faults()),
        {},
    ),
    (
        "fts_evaluator",
        topics.GT_CONTACT_WRENCH,
        fts_sensor,
        list(wrench_faults("world")),
        {},
    ),
    ("fts_evaluator", topics.PLANNER_EVENTS, fts_events, list(event_faults()), {}),
]


def _cases():
    for node, topic, run, faults, xfails in INPUTS:
        assert set(xfails) <= {f for f, _ in faults}, (node, topic)
        for fault, mutate in faults:
            marks = (
                [pytest.mark.xfail(strict=True, reason=xfails[fault])] if fault in xfails else []
            )
            yield pytest.param(
                run, mutate, fault, id=f"{node}-{topic.rsplit('/', 1)[-1]}-{fault}", marks=marks
            )


@pytest.mark.parametrize("run, mutate, fault", list(_cases()))
def test_bad_input_is_rejected_and_counted(run, mutate, fault):
    run(mutate, stamp_fault=fault.startswith("stamp"))


def test_every_subscribed_topic_is_covered():
    """A new subscription of a node needs its row in INPUTS."""
    covered = {(node.split("/")[0], topic) for node, topic, *_ in INPUTS}
    for name, cls in (
        ("mujoco_plant", PlantNode),
        ("momentum_observer", ObserverNode),
        ("impedance_controller", ControllerNode),
        ("clamping_classifier", ClassifierNode),
        ("reactive_planner", PlannerNode),
        ("fts_evaluator", FtsNode),
    ):
        with InProcessNode(cls) as n:
            subscribed = {topics.graph_name(s.topic_name) for s in n.node.subscriptions}
        assert {(name, t) for t in subscribed} <= covered, name
