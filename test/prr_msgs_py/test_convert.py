"""numpy <-> message conversions: round trips, reordering, validation, message reuse."""

import copy
import math
import pickle
import re
import sys

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import PoseStamped, Transform, Twist, TwistStamped, WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from prr_msgs_py import (
    ACTIVE_JOINT_NAMES,
    CONTROLLER_MODES,
    FRAME_FTS,
    FRAME_PLATFORM_ALIGNED,
    FRAME_WORLD,
    IMPEDANCE_JOINT_NAME,
    JOINT_NAMES,
    MODE_NORMAL,
    MODE_REDUCED,
    MODE_ZERO_G,
    PLATFORM_JOINT_NAME,
    MessageError,
    impedance_from_msg,
    joint_state_from_msg,
    joint_state_to_msg,
    ns_to_stamp,
    pose_from_msg,
    pose_to_msg,
    setpoint_from_msg,
    torque_command_from_msg,
    torque_command_to_msg,
    trajectory_from_msg,
    trajectory_to_msg,
    twist_from_msg,
    twist_to_msg,
    wrench6_from_msg,
    wrench6_to_msg,
    wrench_from_msg,
    wrench_to_msg,
)

STAMP = 1_700_000_000_123_456_789
Q = np.array([0.1, -0.2, 0.3, 1.4, -1.5, 2.6])
QD = np.array([1.25, -2.5, 3.75, -0.125, 0.0625, -7.0])
TAU = np.array([0.5, -0.75, 1.0, 0.0, 0.0, 0.0])
TAU_A = np.array([1.5, -2.25, 0.125])
X = np.array([0.012, -0.034, 0.25])
XD = np.array([0.1, -0.2, 0.3])
XDD = np.array([-1.0, 2.0, -3.0])
F = np.array([4.0, -5.0, 0.25])
W6 = np.array([1.0, -2.0, 3.0, -0.4, 0.5, -0.6])
YAWS = [0.0, 0.3, -2.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi]
YAWS += [math.pi - 1e-12, -math.pi + 1e-12, math.pi - 1e-6, -math.pi + 1e-6]
BAD = [math.nan, math.inf, -math.inf]
K = np.array([800.0, 1200.0, 35.0])
ZETA = np.array([0.7, 1.0, 0.85])
IMP = (MODE_REDUCED, K, ZETA)


def raises_field(field: str):
    """Expect a MessageError whose text starts with ``field``."""
    return pytest.raises(MessageError, match="^" + re.escape(field))


def wire(msg):
    """Serialize and deserialize ``msg`` as DDS would (checks the field types on the wire)."""
    return deserialize_message(serialize_message(msg), type(msg))


@pytest.fixture(params=[False, True], ids=["unchecked", "checked"])
def field_checks(request, monkeypatch):
    """Run with rosidl's per-field type assertions off (default) and on."""
    for module in list(sys.modules.values()):
        if hasattr(module, "ros_python_check_fields"):
            monkeypatch.setattr(module, "ros_python_check_fields", "1" if request.param else "")
    assert JointState().header.stamp._check_fields is request.param
    return request.param


def quat(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


def yaw_error(a: float, b: float) -> float:
    return abs(math.remainder(a - b, 2 * math.pi))


def joint_msg(names, position, velocity, effort, stamp_ns=STAMP) -> JointState:
    msg = JointState(name=list(names), position=position, velocity=velocity, effort=effort)
    ns_to_stamp(stamp_ns, msg.header.stamp)
    return msg


# ---- MessageError


def test_message_error_names_field_and_pickles():
    err = MessageError("position[2]", "nan is not finite")
    assert isinstance(err, ValueError)
    assert str(err) == "position[2]: nan is not finite"
    assert err.field == "position[2]"
    back = pickle.loads(pickle.dumps(err))
    assert (back.field, back.problem, str(back)) == (err.field, err.problem, str(err))


# ---- joint state


def test_joint_state_to_msg_fields(field_checks):
    msg = joint_state_to_msg(STAMP, Q, QD, TAU)
    assert msg.name == list(JOINT_NAMES)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1_700_000_000, 123_456_789)
    assert msg.header.frame_id == ""
    assert list(msg.position) == Q.tolist()
    assert list(msg.velocity) == QD.tolist()
    assert list(msg.effort) == TAU.tolist()


def test_joint_state_round_trip_numpy_msg_numpy(field_checks):
    for msg in (joint_state_to_msg(STAMP, Q, QD, TAU), wire(joint_state_to_msg(STAMP, Q, QD, TAU))):
        stamp, q, qd, tau = joint_state_from_msg(msg)
        assert stamp == STAMP
        for got, want in ((q, Q), (qd, QD), (tau, TAU)):
            assert got.dtype == np.float64 and got.shape == (6,)
            np.testing.assert_array_equal(got, want)


def test_joint_state_round_trip_msg_numpy_msg(field_checks):
    original = joint_msg(JOINT_NAMES, Q.tolist(), QD.tolist(), TAU.tolist())
    again = joint_state_to_msg(*joint_state_from_msg(original))
    assert again == original


def test_joint_state_accepts_array_likes_and_returns_float64():
    msg = joint_state_to_msg(np.int64(STAMP), [0, 1, 2, 3, 4, 5], tuple(QD), np.float32(TAU))
    stamp, q, qd, tau = joint_state_from_msg(msg)
    assert stamp == STAMP and type(stamp) is int
    np.testing.assert_array_equal(q, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    np.testing.assert_array_equal(qd, QD)
    np.testing.assert_array_equal(tau, TAU.astype(np.float32))
    assert q.dtype == np.float64


def test_joint_state_reorders_by_name():
    order = [4, 0, 5, 2, 1, 3]
    names = [JOINT_NAMES[i] for i in order]
    msg = joint_msg(names, Q[order].tolist(), QD[order].tolist(), TAU[order].tolist())
    stamp, q, qd, tau = joint_state_from_msg(msg)
    assert stamp == STAMP
    np.testing.assert_array_equal(q, Q)
    np.testing.assert_array_equal(qd, QD)
    np.testing.assert_array_equal(tau, TAU)
    assert q[JOINT_NAMES.index("chain1_elbow")] == msg.position[names.index("chain1_elbow")]


def test_joint_state_from_msg_does_not_alias_message():
    msg = joint_state_to_msg(STAMP, Q, QD, TAU)
    _, q, _, _ = joint_state_from_msg(msg)
    msg.position[0] = 99.0
    assert q[0] == Q[0]


@pytest.mark.parametrize("arg", ["q", "qd", "tau"])
@pytest.mark.parametrize("bad", BAD)
def test_joint_state_to_msg_rejects_non_finite(arg, bad):
    values = {"q": Q.copy(), "qd": QD.copy(), "tau": TAU.copy()}
    values[arg][2] = bad
    with raises_field(f"{arg}[2] (chain3_active)") as info:
        joint_state_to_msg(STAMP, **values)
    assert "not finite" in str(info.value)


@pytest.mark.parametrize("arg", ["q", "qd", "tau"])
@pytest.mark.parametrize("value", [np.zeros(5), np.zeros(7), np.zeros((6, 1)), 0.0, []])
def test_joint_state_to_msg_rejects_wrong_size(arg, value):
    values = {"q": Q, "qd": QD, "tau": TAU, arg: value}
    with raises_field(arg) as info:
        joint_state_to_msg(STAMP, **values)
    assert "expected shape (6,)" in str(info.value)


def test_joint_state_to_msg_rejects_non_numeric():
    with raises_field("qd"):
        joint_state_to_msg(STAMP, Q, ["a"] * 6, TAU)


@pytest.mark.parametrize("stamp_ns", [1.5, "1", 2**31 * 1_000_000_000])
def test_to_msg_rejects_bad_stamp(stamp_ns):
    with raises_field("stamp_ns"):
        joint_state_to_msg(stamp_ns, Q, QD, TAU)


@pytest.mark.parametrize("field", ["position", "velocity", "effort"])
@pytest.mark.parametrize("bad", BAD)
def test_joint_state_from_msg_rejects_non_finite(field, bad):
    msg = joint_state_to_msg(STAMP, Q, QD, TAU)
    getattr(msg, field)[4] = bad
    with raises_field(f"{field}[4] (chain2_elbow)") as info:
        joint_state_from_msg(msg)
    assert "not finite" in str(info.value)


@pytest.mark.parametrize("field", ["position", "velocity", "effort"])
@pytest.mark.parametrize("size", [0, 5, 7])
def test_joint_state_from_msg_rejects_size_mismatch(field, size):
    msg = joint_state_to_msg(STAMP, Q, QD, TAU)
    setattr(msg, field, [0.0] * size)
    with raises_field(field) as info:
        joint_state_from_msg(msg)
    assert "expected 6 values" in str(info.value)


@pytest.mark.parametrize(
    "names, problem",
    [
        (list(JOINT_NAMES[:5]), "missing ['chain3_elbow']"),
        ([*JOINT_NAMES[:5], "chain4_elbow"], "unknown ['chain4_elbow']"),
        ([*JOINT_NAMES, "chain4_elbow"], "unknown ['chain4_elbow']"),
        ([*JOINT_NAMES[:5], "chain1_active"], "duplicate joint name 'chain1_active'"),
        ([], "missing"),
    ],
)
def test_joint_state_from_msg_rejects_bad_names(names, problem):
    n = len(names)
    msg = joint_msg(names, [0.0] * n, [0.0] * n, [0.0] * n)
    with raises_field("name") as info:
        joint_state_from_msg(msg)
    assert problem in str(info.value)


def test_from_msg_rejects_bad_header_stamp():
    msg = joint_state_to_msg(STAMP, Q, QD, TAU)
    msg.header.stamp.nanosec = 1_000_000_000
    with raises_field("header.stamp"):
        joint_state_from_msg(msg)


def test_joint_state_reuse_fills_in_place(field_checks):
    msg = JointState()
    assert joint_state_to_msg(STAMP, Q, QD, TAU, msg=msg) is msg
    position = msg.position
    out = joint_state_to_msg(STAMP + 1, -Q, -QD, -TAU, msg=msg)
    assert out is msg and msg.position is position
    stamp, q, qd, tau = joint_state_from_msg(msg)
    assert stamp == STAMP + 1
    np.testing.assert_array_equal(q, -Q)
    np.testing.assert_array_equal(qd, -QD)
    np.testing.assert_array_equal(tau, -TAU)


def test_joint_state_reuse_overwrites_foreign_content():
    msg = joint_msg(["x", "y"], [1.0, 2.0], [], [3.0])
    msg.header.frame_id = "junk"
    joint_state_to_msg(STAMP, Q, QD, TAU, msg=msg)
    assert msg == joint_state_to_msg(STAMP, Q, QD, TAU)


def test_failed_fill_leaves_message_untouched():
    msg = joint_state_to_msg(STAMP, Q, QD, TAU)
    before = copy.deepcopy(msg)
    with raises_field("tau[5]"):
        joint_state_to_msg(STAMP + 1, -Q, -QD, [0, 0, 0, 0, 0, math.nan], msg=msg)
    with raises_field("stamp_ns"):
        joint_state_to_msg(-(2**63), -Q, -QD, -TAU, msg=msg)
    assert msg == before


# ---- torque command


def test_torque_command_to_msg_fields(field_checks):
    msg = torque_command_to_msg(STAMP, TAU_A)
    assert msg.name == list(ACTIVE_JOINT_NAMES)
    assert list(msg.effort) == TAU_A.tolist()
    assert len(msg.position) == 0 and len(msg.velocity) == 0
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1_700_000_000, 123_456_789)


def test_torque_command_round_trips(field_checks):
    for msg in (torque_command_to_msg(STAMP, TAU_A), wire(torque_command_to_msg(STAMP, TAU_A))):
        stamp, tau_a = torque_command_from_msg(msg)
        assert stamp == STAMP and tau_a.dtype == np.float64
        np.testing.assert_array_equal(tau_a, TAU_A)
    original = joint_msg(ACTIVE_JOINT_NAMES, [], [], TAU_A.tolist())
    assert torque_command_to_msg(*torque_command_from_msg(original)) == original


def test_torque_command_reorders_by_name():
    msg = joint_msg(["chain3_active", "chain1_active", "chain2_active"], [], [], [3.0, 1.0, 2.0])
    _, tau_a = torque_command_from_msg(msg)
    np.testing.assert_array_equal(tau_a, [1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    "names, problem",
    [
        (["chain1_active", "chain2_active"], "missing ['chain3_active']"),
        (["chain1_active", "chain2_active", "chain1_elbow"], "unknown ['chain1_elbow']"),
        (["chain1_active", "chain2_active", "chain2_active"], "duplicate"),
        (list(JOINT_NAMES), "unknown"),
    ],
)
def test_torque_command_rejects_bad_names(names, problem):
    msg = joint_msg(names, [], [], [0.0] * len(names))
    with raises_field("name") as info:
        torque_command_from_msg(msg)
    assert problem in str(info.value)


@pytest.mark.parametrize("field", ["position", "velocity"])
def test_torque_command_rejects_position_or_velocity(field):
    msg = torque_command_to_msg(STAMP, TAU_A)
    setattr(msg, field, [0.0, 0.0, 0.0])
    with raises_field(field):
        torque_command_from_msg(msg)


def test_torque_command_rejects_bad_values():
    with raises_field("tau_a[1] (chain2_active)"):
        torque_command_to_msg(STAMP, [0.0, math.inf, 0.0])
    with raises_field("tau_a"):
        torque_command_to_msg(STAMP, np.zeros(6))
    msg = torque_command_to_msg(STAMP, TAU_A)
    msg.effort[0] = math.nan
    with raises_field("effort[0] (chain1_active)"):
        torque_command_from_msg(msg)
    msg.effort = [1.0, 2.0]
    with raises_field("effort"):
        torque_command_from_msg(msg)


def test_torque_command_reuse_clears_joint_state_content():
    msg = joint_state_to_msg(STAMP, Q, QD, TAU)
    out = torque_command_to_msg(STAMP + 5, TAU_A, msg=msg)
    assert out is msg
    assert msg == torque_command_to_msg(STAMP + 5, TAU_A)
    effort = msg.effort
    torque_command_to_msg(STAMP, -TAU_A, msg=msg)
    assert msg.effort is effort and list(effort) == (-TAU_A).tolist()


# ---- pose


@pytest.mark.parametrize("yaw", YAWS)
def test_pose_round_trip_numpy_msg_numpy(yaw, field_checks):
    x = np.array([0.5, -0.25, yaw])
    msg = pose_to_msg(STAMP, x)
    assert msg.header.frame_id == FRAME_WORLD
    p, o = msg.pose.position, msg.pose.orientation
    assert (p.x, p.y, p.z) == (0.5, -0.25, 0.0)
    assert (o.x, o.y, o.z, o.w) == quat(yaw)
    for m in (msg, wire(msg)):
        stamp, back = pose_from_msg(m)
        assert stamp == STAMP and back.dtype == np.float64
        assert (back[0], back[1]) == (0.5, -0.25)
        assert abs(back[2] - yaw) <= 1e-12
        assert -math.pi <= back[2] <= math.pi


@pytest.mark.parametrize("yaw", YAWS)
def test_pose_round_trip_msg_numpy_msg(yaw, field_checks):
    original = PoseStamped()
    ns_to_stamp(STAMP, original.header.stamp)
    original.header.frame_id = FRAME_WORLD
    original.pose.position.x, original.pose.position.y = 1.5, -2.5
    o = original.pose.orientation
    o.x, o.y, o.z, o.w = quat(yaw)
    again = pose_to_msg(*pose_from_msg(original))
    assert again.header == original.header
    assert again.pose.position == original.pose.position
    a, b = again.pose.orientation, original.pose.orientation
    np.testing.assert_allclose([a.x, a.y, a.z, a.w], [b.x, b.y, b.z, b.w], rtol=0, atol=1e-12)


def test_pose_yaw_is_wrapped_and_sign_of_quaternion_irrelevant():
    _, x = pose_from_msg(pose_to_msg(STAMP, [0.0, 0.0, 4.0]))
    assert abs(x[2] - (4.0 - 2 * math.pi)) <= 1e-12
    msg = pose_to_msg(STAMP, [0.0, 0.0, 1.0])
    o = msg.pose.orientation
    o.z, o.w = -o.z, -o.w
    assert abs(pose_from_msg(msg)[1][2] - 1.0) <= 1e-12


def test_pose_accepts_small_deviations():
    msg = pose_to_msg(STAMP, [0.0, 0.0, 0.7])
    o = msg.pose.orientation
    o.z, o.w = o.z * (1 + 5e-7), o.w * (1 + 5e-7)
    o.x = 5e-10
    msg.pose.position.z = 5e-10
    _, x = pose_from_msg(msg)
    assert yaw_error(x[2], 0.7) <= 1e-9


def test_pose_frame_and_reuse(field_checks):
    msg = PoseStamped()
    assert pose_to_msg(STAMP, X, frame_id="other", msg=msg) is msg
    assert msg.header.frame_id == "other"
    orientation = msg.pose.orientation
    pose_to_msg(STAMP + 3, -X, msg=msg)
    assert msg.header.frame_id == FRAME_WORLD and msg.pose.orientation is orientation
    stamp, x = pose_from_msg(msg, frame_id=FRAME_WORLD)
    assert stamp == STAMP + 3
    np.testing.assert_allclose(x, -X, rtol=0, atol=1e-12)
    with raises_field("header.frame_id"):
        pose_from_msg(msg, frame_id="platform")


def test_pose_rejects_non_unit_quaternion():
    msg = pose_to_msg(STAMP, X)
    msg.pose.orientation.w *= 1.01
    with raises_field("pose.orientation") as info:
        pose_from_msg(msg)
    assert "unit quaternion" in str(info.value)


@pytest.mark.parametrize("axis", ["x", "y"])
def test_pose_rejects_non_planar_quaternion(axis):
    msg = pose_to_msg(STAMP, [0.0, 0.0, 0.0])
    o = msg.pose.orientation
    setattr(o, axis, math.sin(1e-6))
    o.w = math.cos(1e-6)
    with raises_field("pose.orientation") as info:
        pose_from_msg(msg)
    assert "axis is not z" in str(info.value)


def test_pose_rejects_z_offset():
    msg = pose_to_msg(STAMP, X)
    msg.pose.position.z = 1e-6
    with raises_field("pose.position.z") as info:
        pose_from_msg(msg)
    assert "not planar" in str(info.value)


@pytest.mark.parametrize("bad", BAD)
@pytest.mark.parametrize(
    "path", ["pose.position.x", "pose.position.y", "pose.position.z", "pose.orientation.w"]
)
def test_pose_from_msg_rejects_non_finite(path, bad):
    msg = pose_to_msg(STAMP, X)
    *parents, leaf = path.split(".")
    obj = msg
    for parent in parents:
        obj = getattr(obj, parent)
    setattr(obj, leaf, bad)
    with raises_field(path) as info:
        pose_from_msg(msg)
    assert "not finite" in str(info.value)


def test_pose_to_msg_rejects_bad_input():
    with raises_field("x[2]"):
        pose_to_msg(STAMP, [0.0, 0.0, math.nan])
    with raises_field("x"):
        pose_to_msg(STAMP, [0.0, 0.0])
    with raises_field("frame_id"):
        pose_to_msg(STAMP, X, frame_id=None)


# ---- twist


def test_twist_round_trips(field_checks):
    msg = twist_to_msg(STAMP, XD)
    t = msg.twist
    assert (t.linear.x, t.linear.y, t.linear.z) == (0.1, -0.2, 0.0)
    assert (t.angular.x, t.angular.y, t.angular.z) == (0.0, 0.0, 0.3)
    assert msg.header.frame_id == FRAME_WORLD
    for m in (msg, wire(msg)):
        stamp, xd = twist_from_msg(m, frame_id=FRAME_WORLD)
        assert stamp == STAMP
        np.testing.assert_array_equal(xd, XD)
    assert twist_to_msg(*twist_from_msg(msg)) == msg


@pytest.mark.parametrize("path", ["twist.linear.z", "twist.angular.x", "twist.angular.y"])
def test_twist_rejects_non_planar(path):
    msg = twist_to_msg(STAMP, XD)
    _, part, leaf = path.split(".")
    setattr(getattr(msg.twist, part), leaf, 1e-6)
    with raises_field(path) as info:
        twist_from_msg(msg)
    assert "not planar" in str(info.value)
    setattr(getattr(msg.twist, part), leaf, 1e-10)
    np.testing.assert_array_equal(twist_from_msg(msg)[1], XD)


def test_twist_rejects_non_finite_and_reuses():
    msg = twist_to_msg(STAMP, XD)
    msg.twist.angular.z = math.nan
    with raises_field("twist.angular.z"):
        twist_from_msg(msg)
    with raises_field("xd[0]"):
        twist_to_msg(STAMP, [math.inf, 0.0, 0.0])
    assert twist_to_msg(STAMP + 1, -XD, frame_id="platform", msg=msg) is msg
    assert msg.header.frame_id == "platform"
    np.testing.assert_array_equal(twist_from_msg(msg)[1], -XD)
    assert isinstance(msg, TwistStamped)


# ---- wrench


def test_wrench_round_trips(field_checks):
    msg = wrench_to_msg(STAMP, F)
    w = msg.wrench
    assert msg.header.frame_id == FRAME_PLATFORM_ALIGNED
    assert (w.force.x, w.force.y, w.force.z) == (4.0, -5.0, 0.0)
    assert (w.torque.x, w.torque.y, w.torque.z) == (0.0, 0.0, 0.25)
    for m in (msg, wire(msg)):
        stamp, f = wrench_from_msg(m, frame_id=FRAME_PLATFORM_ALIGNED)
        assert stamp == STAMP
        np.testing.assert_array_equal(f, F)
    assert wrench_to_msg(*wrench_from_msg(msg)) == msg


def test_wrench_ignores_out_of_plane_but_requires_finite():
    msg = wrench_to_msg(STAMP, F)
    msg.wrench.force.z, msg.wrench.torque.x, msg.wrench.torque.y = 9.0, -8.0, 7.0
    np.testing.assert_array_equal(wrench_from_msg(msg)[1], F)
    msg.wrench.force.z = math.nan
    with raises_field("wrench.force.z"):
        wrench_from_msg(msg)
    msg.wrench.force.z = 0.0
    msg.wrench.torque.y = -math.inf
    with raises_field("wrench.torque.y"):
        wrench_from_msg(msg)


def test_wrench6_round_trips(field_checks):
    msg = wrench6_to_msg(STAMP, W6)
    w = msg.wrench
    assert msg.header.frame_id == FRAME_FTS
    assert (w.force.x, w.force.y, w.force.z) == (1.0, -2.0, 3.0)
    assert (w.torque.x, w.torque.y, w.torque.z) == (-0.4, 0.5, -0.6)
    for m in (msg, wire(msg)):
        stamp, w6 = wrench6_from_msg(m, frame_id=FRAME_FTS)
        assert stamp == STAMP and w6.shape == (6,)
        np.testing.assert_array_equal(w6, W6)
    assert wrench6_to_msg(*wrench6_from_msg(msg)) == msg


def test_wrench_validation_and_reuse():
    with raises_field("F[1]"):
        wrench_to_msg(STAMP, [0.0, math.nan, 0.0])
    with raises_field("w"):
        wrench6_to_msg(STAMP, F)
    with raises_field("w[3]"):
        wrench6_to_msg(STAMP, [0, 0, 0, math.inf, 0, 0])
    msg = WrenchStamped()
    assert wrench6_to_msg(STAMP, W6, msg=msg) is msg
    assert wrench_to_msg(STAMP + 1, F, frame_id=FRAME_FTS, msg=msg) is msg
    assert msg.header.frame_id == FRAME_FTS
    stamp, w6 = wrench6_from_msg(msg)
    assert stamp == STAMP + 1
    np.testing.assert_array_equal(w6, [4.0, -5.0, 0.0, 0.0, 0.0, 0.25])
    with raises_field("header.frame_id"):
        wrench_from_msg(msg, frame_id=FRAME_PLATFORM_ALIGNED)
    msg.wrench.torque.x = math.nan
    with raises_field("wrench.torque.x"):
        wrench6_from_msg(msg)


# ---- trajectory


@pytest.mark.parametrize("yaw", YAWS)
def test_trajectory_round_trip_numpy_msg_numpy(yaw, field_checks):
    x = np.array([X[0], X[1], yaw])
    msg = trajectory_to_msg(STAMP, x, XD, XDD)
    assert msg.header.frame_id == FRAME_WORLD
    assert msg.joint_names == ["platform"]
    assert len(msg.points) == 1
    point = msg.points[0]
    assert len(point.transforms) == len(point.velocities) == len(point.accelerations) == 1
    assert (point.time_from_start.sec, point.time_from_start.nanosec) == (0, 0)
    t = point.transforms[0]
    assert (t.translation.x, t.translation.y, t.translation.z) == (X[0], X[1], 0.0)
    assert (t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w) == quat(yaw)
    v, a = point.velocities[0], point.accelerations[0]
    assert (v.linear.x, v.linear.y, v.linear.z, v.angular.z) == (0.1, -0.2, 0.0, 0.3)
    assert (a.linear.x, a.linear.y, a.angular.x, a.angular.z) == (-1.0, 2.0, 0.0, -3.0)
    for m in (msg, wire(msg)):
        stamp, x2, xd2, xdd2 = trajectory_from_msg(m, frame_id=FRAME_WORLD)
        assert stamp == STAMP
        np.testing.assert_array_equal(x2[:2], X[:2])
        assert abs(x2[2] - yaw) <= 1e-12
        np.testing.assert_array_equal(xd2, XD)
        np.testing.assert_array_equal(xdd2, XDD)


def test_trajectory_round_trip_msg_numpy_msg(field_checks):
    original = trajectory_to_msg(STAMP, X, XD, XDD)
    again = trajectory_to_msg(*trajectory_from_msg(original))
    assert again.header == original.header
    assert again.joint_names == original.joint_names
    p, q = again.points[0], original.points[0]
    assert p.velocities == q.velocities and p.accelerations == q.accelerations
    assert p.transforms[0].translation == q.transforms[0].translation
    r, s = p.transforms[0].rotation, q.transforms[0].rotation
    np.testing.assert_allclose([r.z, r.w], [s.z, s.w], rtol=0, atol=1e-12)


def test_trajectory_reuse(field_checks):
    msg = trajectory_to_msg(STAMP, X, XD, XDD)
    point, transform = msg.points[0], msg.points[0].transforms[0]
    assert trajectory_to_msg(STAMP + 1, -X, -XD, -XDD, msg=msg) is msg
    assert msg.points[0] is point and point.transforms[0] is transform
    stamp, x, xd, xdd = trajectory_from_msg(msg)
    assert stamp == STAMP + 1
    np.testing.assert_allclose(x, -X, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(xd, -XD)
    np.testing.assert_array_equal(xdd, -XDD)


def test_trajectory_reuse_normalizes_foreign_content():
    msg = MultiDOFJointTrajectory(joint_names=["a", "b"])
    msg.header.frame_id = "map"
    msg.points = [MultiDOFJointTrajectoryPoint() for _ in range(3)]
    trajectory_to_msg(STAMP, X, XD, XDD, msg=msg)
    assert msg == trajectory_to_msg(STAMP, X, XD, XDD)
    msg.points[0].transforms = [Transform(), Transform()]
    msg.points[0].time_from_start = Duration(sec=1, nanosec=2)
    trajectory_to_msg(STAMP, X, XD, XDD, msg=msg)
    assert msg == trajectory_to_msg(STAMP, X, XD, XDD)


def _mutated_trajectory(mutate):
    msg = trajectory_to_msg(STAMP, X, XD, XDD)
    mutate(msg)
    return msg


@pytest.mark.parametrize(
    "mutate, field",
    [
        (lambda m: setattr(m, "joint_names", ["base"]), "joint_names"),
        (lambda m: setattr(m, "joint_names", []), "joint_names"),
        (lambda m: setattr(m, "points", []), "points"),
        (lambda m: m.points.append(MultiDOFJointTrajectoryPoint()), "points"),
        (lambda m: setattr(m.points[0], "velocities", []), "points[0].velocities"),
        (lambda m: m.points[0].transforms.append(Transform()), "points[0].transforms"),
        (lambda m: m.points[0].accelerations.append(Twist()), "points[0].accelerations"),
        (
            lambda m: setattr(m.points[0].time_from_start, "nanosec", 1000),
            "points[0].time_from_start",
        ),
        (
            lambda m: setattr(m.points[0].transforms[0].translation, "z", 0.1),
            "points[0].transforms[0].translation.z",
        ),
        (
            lambda m: setattr(m.points[0].transforms[0].rotation, "w", 2.0),
            "points[0].transforms[0].rotation",
        ),
        (
            lambda m: setattr(m.points[0].transforms[0].translation, "x", math.nan),
            "points[0].transforms[0].translation.x",
        ),
        (
            lambda m: setattr(m.points[0].velocities[0].linear, "z", 1.0),
            "points[0].velocities[0].linear.z",
        ),
        (
            lambda m: setattr(m.points[0].accelerations[0].angular, "x", 1.0),
            "points[0].accelerations[0].angular.x",
        ),
        (
            lambda m: setattr(m.points[0].accelerations[0].angular, "z", math.inf),
            "points[0].accelerations[0].angular.z",
        ),
    ],
)
def test_trajectory_from_msg_rejects(mutate, field):
    with raises_field(field):
        trajectory_from_msg(_mutated_trajectory(mutate))


def test_trajectory_to_msg_rejects_bad_input():
    with raises_field("xd[1]"):
        trajectory_to_msg(STAMP, X, [0.0, math.nan, 0.0], XDD)
    with raises_field("xdd"):
        trajectory_to_msg(STAMP, X, XD, np.zeros(6))
    with raises_field("x[2]"):
        trajectory_to_msg(STAMP, [0.0, 0.0, -math.inf], XD, XDD)


# ---- desired trajectory with the impedance command


def _assert_impedance(got, mode, k, zeta):
    assert got is not None
    got_mode, got_k, got_zeta = got
    assert got_mode == mode and type(got_mode) is int
    for arr, want in ((got_k, k), (got_zeta, zeta)):
        assert arr.dtype == np.float64 and arr.shape == (3,)
        np.testing.assert_array_equal(arr, want)


def test_controller_mode_constants():
    assert (MODE_NORMAL, MODE_REDUCED, MODE_ZERO_G) == (0, 1, 2)
    assert CONTROLLER_MODES == (MODE_NORMAL, MODE_REDUCED, MODE_ZERO_G)
    assert (PLATFORM_JOINT_NAME, IMPEDANCE_JOINT_NAME) == ("platform", "impedance")


@pytest.mark.parametrize("mode", CONTROLLER_MODES)
def test_setpoint_to_msg_fields(mode, field_checks):
    msg = trajectory_to_msg(STAMP, X, XD, XDD, impedance=(mode, K, ZETA))
    assert msg.header.frame_id == FRAME_WORLD
    assert msg.joint_names == ["platform", "impedance"]
    assert len(msg.points) == 1
    point = msg.points[0]
    assert len(point.transforms) == len(point.velocities) == len(point.accelerations) == 2
    assert (point.time_from_start.sec, point.time_from_start.nanosec) == (0, 0)
    single = trajectory_to_msg(STAMP, X, XD, XDD).points[0]
    assert point.transforms[0] == single.transforms[0]
    assert point.velocities[0] == single.velocities[0]
    assert point.accelerations[0] == single.accelerations[0]
    t, v, a = point.transforms[1], point.velocities[1], point.accelerations[1]
    assert (t.translation.x, t.translation.y, t.translation.z) == tuple(K)
    assert (t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w) == (0.0, 0.0, 0.0, 1.0)
    assert (v.linear.x, v.linear.y, v.linear.z) == tuple(ZETA)
    assert (v.angular.x, v.angular.y, v.angular.z) == (0.0, 0.0, float(mode))
    assert type(v.angular.z) is float
    assert a == Twist()


@pytest.mark.parametrize("mode", CONTROLLER_MODES)
@pytest.mark.parametrize("yaw", [0.3, -math.pi])
def test_setpoint_round_trip_numpy_msg_numpy(mode, yaw, field_checks):
    x = np.array([X[0], X[1], yaw])
    msg = trajectory_to_msg(STAMP, x, XD, XDD, impedance=(mode, K, ZETA))
    for m in (msg, wire(msg)):
        stamp, x2, xd2, xdd2, impedance = setpoint_from_msg(m, frame_id=FRAME_WORLD)
        assert stamp == STAMP
        np.testing.assert_array_equal(x2[:2], X[:2])
        assert abs(x2[2] - yaw) <= 1e-12
        np.testing.assert_array_equal(xd2, XD)
        np.testing.assert_array_equal(xdd2, XDD)
        _assert_impedance(impedance, mode, K, ZETA)
        _assert_impedance(impedance_from_msg(m), mode, K, ZETA)
        stamp3, x3, xd3, xdd3 = trajectory_from_msg(m, frame_id=FRAME_WORLD)
        assert stamp3 == STAMP
        for got, want in ((x3, x2), (xd3, xd2), (xdd3, xdd2)):
            np.testing.assert_array_equal(got, want)


def test_setpoint_of_one_joint_message_has_no_impedance(field_checks):
    msg = trajectory_to_msg(STAMP, X, XD, XDD)
    assert trajectory_to_msg(STAMP, X, XD, XDD, impedance=None) == msg
    assert msg.joint_names == ["platform"]
    for m in (msg, wire(msg)):
        assert impedance_from_msg(m) is None
        stamp, x, xd, xdd, impedance = setpoint_from_msg(m)
        assert impedance is None and stamp == STAMP
        np.testing.assert_allclose(x, X, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(xd, XD)
        np.testing.assert_array_equal(xdd, XDD)


@pytest.mark.parametrize("impedance", [None, IMP], ids=["one_joint", "impedance"])
def test_setpoint_round_trip_msg_numpy_msg(impedance, field_checks):
    original = trajectory_to_msg(STAMP, X, XD, XDD, impedance=impedance)
    again = trajectory_to_msg(*setpoint_from_msg(original))
    assert again.header == original.header
    assert again.joint_names == original.joint_names
    p, q = again.points[0], original.points[0]
    assert p.velocities == q.velocities and p.accelerations == q.accelerations
    assert p.transforms[0].translation == q.transforms[0].translation
    assert p.transforms[1:] == q.transforms[1:]
    r, s = p.transforms[0].rotation, q.transforms[0].rotation
    np.testing.assert_allclose([r.z, r.w], [s.z, s.w], rtol=0, atol=1e-12)


def test_setpoint_to_msg_accepts_array_likes_and_any_finite_values():
    mode = np.int64(MODE_ZERO_G)
    k, zeta = [0, -1, 2.5], np.float32([0.0, 1e9, -0.5])
    msg = trajectory_to_msg(STAMP, X, XD, XDD, impedance=(mode, k, zeta))
    _assert_impedance(impedance_from_msg(msg), MODE_ZERO_G, [0.0, -1.0, 2.5], zeta)
    msg = trajectory_to_msg(STAMP, X, XD, XDD, impedance=[MODE_NORMAL, tuple(K), list(ZETA)])
    _assert_impedance(impedance_from_msg(msg), MODE_NORMAL, K, ZETA)


def test_setpoint_reuse_switches_shape_both_ways(field_checks):
    one = trajectory_to_msg(STAMP, X, XD, XDD)
    two = trajectory_to_msg(STAMP, X, XD, XDD, impedance=IMP)
    msg = trajectory_to_msg(STAMP, X, XD, XDD)
    point, transform = msg.points[0], msg.points[0].transforms[0]
    for impedance, want in ((IMP, two), (None, one), (IMP, two), (IMP, two), (None, one)):
        assert trajectory_to_msg(STAMP, X, XD, XDD, impedance=impedance, msg=msg) is msg
        assert msg == want
        assert msg.points[0] is point and point.transforms[0] is transform
        if impedance is None:
            assert impedance_from_msg(msg) is None
        else:
            _assert_impedance(impedance_from_msg(msg), *IMP)
        assert wire(msg) == want


def test_setpoint_reuse_keeps_impedance_entry_and_updates_it(field_checks):
    msg = trajectory_to_msg(STAMP, X, XD, XDD, impedance=IMP)
    point = msg.points[0]
    entries = (point.transforms[1], point.velocities[1], point.accelerations[1])
    out = trajectory_to_msg(
        STAMP + 1, -X, -XD, -XDD, impedance=(MODE_ZERO_G, -K, 2 * ZETA), msg=msg
    )
    assert out is msg and msg.points[0] is point
    assert point.transforms[1] is entries[0]
    assert point.velocities[1] is entries[1]
    assert point.accelerations[1] is entries[2]
    stamp, x, xd, xdd, impedance = setpoint_from_msg(msg)
    assert stamp == STAMP + 1
    np.testing.assert_allclose(x, -X, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(xd, -XD)
    np.testing.assert_array_equal(xdd, -XDD)
    _assert_impedance(impedance, MODE_ZERO_G, -K, 2 * ZETA)


def test_setpoint_reuse_normalizes_foreign_content():
    msg = MultiDOFJointTrajectory(joint_names=["a", "b", "c"])
    msg.header.frame_id = "map"
    point = MultiDOFJointTrajectoryPoint(time_from_start=Duration(sec=3))
    t = Transform()
    t.translation.z, t.rotation.x, t.rotation.w = 5.0, 1.0, 0.0
    point.transforms = [Transform(), t, Transform()]
    point.velocities = [Twist()]
    junk = Twist()
    junk.linear.z = junk.angular.x = 7.0
    point.accelerations = [Twist(), junk, Twist(), Twist()]
    msg.points = [point]
    trajectory_to_msg(STAMP, X, XD, XDD, impedance=IMP, msg=msg)
    assert msg == trajectory_to_msg(STAMP, X, XD, XDD, impedance=IMP)


def test_setpoint_failed_fill_leaves_message_untouched():
    for impedance in (None, IMP):
        msg = trajectory_to_msg(STAMP, X, XD, XDD, impedance=impedance)
        before = copy.deepcopy(msg)
        with raises_field("impedance.mode"):
            trajectory_to_msg(STAMP + 1, -X, -XD, -XDD, impedance=(3, K, ZETA), msg=msg)
        with raises_field("impedance.stiffness[2] (k_r)"):
            trajectory_to_msg(
                STAMP + 1, -X, XD, XDD, impedance=(0, [1, 2, math.nan], ZETA), msg=msg
            )
        with raises_field("xdd[0]"):
            trajectory_to_msg(STAMP + 1, X, XD, [math.inf, 0, 0], impedance=IMP, msg=msg)
        assert msg == before


@pytest.mark.parametrize(
    "impedance, field, problem",
    [
        ((3, K, ZETA), "impedance.mode", "not a controller mode"),
        ((-1, K, ZETA), "impedance.mode", "not a controller mode"),
        ((1.5, K, ZETA), "impedance.mode", "expected an int"),
        ((1.0, K, ZETA), "impedance.mode", "expected an int"),
        ((True, K, ZETA), "impedance.mode", "expected an int"),
        ((np.bool_(False), K, ZETA), "impedance.mode", "expected an int"),
        (("1", K, ZETA), "impedance.mode", "expected an int"),
        ((None, K, ZETA), "impedance.mode", "expected an int"),
        ((0, [math.nan, 1.0, 1.0], ZETA), "impedance.stiffness[0] (k_x)", "not finite"),
        ((0, [1.0, 1.0, -math.inf], ZETA), "impedance.stiffness[2] (k_r)", "not finite"),
        ((0, K, [1.0, math.inf, 1.0]), "impedance.damping_ratio[1] (D_xi_y)", "not finite"),
        ((0, K[:2], ZETA), "impedance.stiffness", "expected shape (3,)"),
        ((0, K, np.zeros(4)), "impedance.damping_ratio", "expected shape (3,)"),
        ((0, K, ["a", "b", "c"]), "impedance.damping_ratio", "not convertible"),
        ((0, K), "impedance", "expected (mode, stiffness (3,), damping_ratio (3,))"),
        ((0, K, ZETA, 1.0), "impedance", "expected (mode"),
        (1, "impedance", "expected (mode"),
        (MultiDOFJointTrajectory(), "impedance", "pass the message to reuse as msg="),
    ],
)
def test_setpoint_to_msg_rejects_bad_impedance(impedance, field, problem):
    with raises_field(field) as info:
        trajectory_to_msg(STAMP, X, XD, XDD, impedance=impedance)
    assert problem in str(info.value)


def _mutated_setpoint(mutate):
    msg = trajectory_to_msg(STAMP, X, XD, XDD, impedance=IMP)
    mutate(msg)
    return msg


def _set(path: str, value):
    """A mutation setting ``msg.<path>`` (dots and [i] indices) to ``value``."""

    def mutate(msg):
        *parents, leaf = re.findall(r"\w+|\[\d+\]", path)
        obj = msg
        for part in parents:
            obj = obj[int(part[1:-1])] if part.startswith("[") else getattr(obj, part)
        setattr(obj, leaf, value)

    return mutate


IMPEDANCE_REJECTS = [
    (_set("joint_names", ["impedance", "platform"]), "joint_names", "expected ['platform']"),
    (_set("joint_names", ["platform", "stiffness"]), "joint_names", "or ['platform', 'impedance']"),
    (_set("joint_names", ["platform", "impedance", "x"]), "joint_names", "got"),
    (_set("joint_names", ["platform"]), "points[0].transforms", "expected 1"),
    (
        lambda m: m.points[0].transforms.append(Transform()),
        "points[0].transforms",
        "expected 2 (one per joint name), got 3",
    ),
    (lambda m: m.points[0].velocities.pop(), "points[0].velocities", "got 1"),
    (lambda m: m.points[0].accelerations.pop(), "points[0].accelerations", "got 1"),
    (lambda m: setattr(m, "points", []), "points", "exactly one point"),
    (_set("points[0].time_from_start.sec", 1), "points[0].time_from_start", "must be 0"),
    (_set("points[0].velocities[1].angular.z", 3.0), "points[0].velocities[1].angular.z", "3.0"),
    (_set("points[0].velocities[1].angular.z", 1.5), "points[0].velocities[1].angular.z", "1.5"),
    (_set("points[0].velocities[1].angular.z", -1.0), "points[0].velocities[1].angular.z", "mode"),
    (
        _set("points[0].velocities[1].angular.z", 1.0 + 1e-12),
        "points[0].velocities[1].angular.z",
        "not a controller mode",
    ),
    (
        _set("points[0].velocities[1].angular.z", math.nan),
        "points[0].velocities[1].angular.z",
        "not finite (controller mode)",
    ),
    (_set("points[0].velocities[1].angular.x", 0.5), "points[0].velocities[1].angular.x", "not 0"),
    (_set("points[0].velocities[1].angular.y", -1e-12), "points[0].velocities[1].angular.y", "0"),
    (
        _set("points[0].transforms[1].translation.y", math.nan),
        "points[0].transforms[1].translation.y",
        "not finite (k_y)",
    ),
    (
        _set("points[0].transforms[1].translation.z", -math.inf),
        "points[0].transforms[1].translation.z",
        "not finite (k_r)",
    ),
    (
        _set("points[0].velocities[1].linear.x", math.inf),
        "points[0].velocities[1].linear.x",
        "not finite (D_xi_x)",
    ),
    (
        _set("points[0].transforms[1].rotation.z", 0.1),
        "points[0].transforms[1].rotation",
        "identity",
    ),
    (
        _set("points[0].transforms[1].rotation.w", -1.0),
        "points[0].transforms[1].rotation",
        "identity",
    ),
    (
        _set("points[0].transforms[1].rotation.x", math.nan),
        "points[0].transforms[1].rotation.x",
        "not finite",
    ),
    (
        _set("points[0].accelerations[1].linear.y", 1e-9),
        "points[0].accelerations[1].linear.y",
        "not 0",
    ),
    (
        _set("points[0].accelerations[1].angular.z", math.nan),
        "points[0].accelerations[1].angular.z",
        "not finite",
    ),
    (
        _set("points[0].transforms[0].translation.z", 0.1),
        "points[0].transforms[0].translation.z",
        "not planar",
    ),
    (
        _set("points[0].velocities[0].angular.x", 1.0),
        "points[0].velocities[0].angular.x",
        "not planar",
    ),
]


@pytest.mark.parametrize("mutate, field, problem", IMPEDANCE_REJECTS)
@pytest.mark.parametrize(
    "read",
    [setpoint_from_msg, trajectory_from_msg, impedance_from_msg],
    ids=["setpoint", "trajectory", "impedance"],
)
def test_setpoint_readers_reject(read, mutate, field, problem, field_checks):
    msg = _mutated_setpoint(mutate)
    with raises_field(field) as info:
        read(msg)
    assert problem in str(info.value)
    with raises_field(field):
        read(wire(msg))


@pytest.mark.parametrize(
    "mutate, field",
    [
        (_set("joint_names", ["platform", "impedance"]), "points[0].transforms"),
        (lambda m: m.joint_names.append("impedance"), "points[0].transforms"),
        (_set("joint_names", ["impedance"]), "joint_names"),
    ],
)
def test_one_joint_message_rejects_impedance_names_without_entries(mutate, field):
    msg = _mutated_trajectory(mutate)
    for read in (setpoint_from_msg, trajectory_from_msg, impedance_from_msg):
        with raises_field(field):
            read(msg)


def test_setpoint_readers_accept_tolerated_values():
    msg = trajectory_to_msg(STAMP, X, XD, XDD, impedance=(MODE_NORMAL, -K, np.zeros(3)))
    msg.points[0].velocities[1].angular.z = -0.0
    msg.points[0].accelerations[1].linear.x = -0.0
    _assert_impedance(impedance_from_msg(msg), MODE_NORMAL, -K, np.zeros(3))
    with raises_field("header.frame_id"):
        setpoint_from_msg(msg, frame_id="map")
