"""numpy <-> message conversions: round trips, reordering, validation, message reuse."""

import copy
import math
import pickle
import re
import sys

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from prr_msgs_py import (
    ACTIVE_JOINT_NAMES,
    CONTROLLER_MODES,
    FRAME_FTS,
    FRAME_PLATFORM_ALIGNED,
    FRAME_WORLD,
    JOINT_NAMES,
    MODE_NORMAL,
    MODE_REDUCED,
    MODE_ZERO_G,
    MessageError,
    joint_state_from_msg,
    joint_state_to_msg,
    ns_to_stamp,
    pose_from_msg,
    pose_to_msg,
    setpoint_from_msg,
    setpoint_to_msg,
    torque_command_from_msg,
    torque_command_to_msg,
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


# ---- typed messages of prr_msgs
def test_controller_mode_constants():
    assert CONTROLLER_MODES == (MODE_NORMAL, MODE_REDUCED, MODE_ZERO_G) == (0, 1, 2)


@pytest.mark.parametrize("mode", CONTROLLER_MODES)
@pytest.mark.parametrize("yaw", [0.3, -math.pi])
def test_setpoint_round_trip_numpy_msg_numpy(mode, yaw):
    x = np.array([X[0], X[1], yaw])
    msg = setpoint_to_msg(STAMP, x, XD, XDD, (mode, K, ZETA))
    assert msg.header.frame_id == FRAME_WORLD and msg.mode == mode
    for m in (msg, deserialize_message(serialize_message(msg), type(msg))):
        stamp, x2, xd2, xdd2, (mode2, k2, zeta2) = setpoint_from_msg(m, frame_id=FRAME_WORLD)
        assert stamp == STAMP and mode2 == mode and type(mode2) is int
        for got, want in ((x2, x), (xd2, XD), (xdd2, XDD), (k2, K), (zeta2, ZETA)):
            assert got.dtype == np.float64 and np.array_equal(got, want)


def test_setpoint_reuse_and_failed_fill_leaves_message_untouched():
    msg = setpoint_to_msg(STAMP, X, XD, XDD, IMP)
    before = copy.deepcopy(msg)
    with raises_field("impedance.mode"):
        setpoint_to_msg(STAMP + 1, -X, XD, XDD, (3, K, ZETA), msg=msg)
    with raises_field("xdd"):
        setpoint_to_msg(STAMP + 1, X, XD, [math.inf, 0, 0], IMP, msg=msg)
    assert msg == before
    assert setpoint_to_msg(STAMP + 1, -X, -XD, -XDD, (MODE_ZERO_G, -K, ZETA), msg=msg) is msg
    assert setpoint_from_msg(msg)[4][0] == MODE_ZERO_G and msg.header.stamp.nanosec == 123_456_790


@pytest.mark.parametrize(
    "impedance, field",
    [
        ((True, K, ZETA), "impedance.mode"),
        ((1.0, K, ZETA), "impedance.mode"),
        ((MODE_NORMAL, K[:2], ZETA), "impedance.stiffness"),
        ((MODE_NORMAL, K, [0.7, math.nan, 1.0]), "impedance.damping_ratio[1]"),
        (None, "impedance"),
    ],
)
def test_setpoint_to_msg_rejects_bad_impedance(impedance, field):
    with raises_field(field):
        setpoint_to_msg(STAMP, X, XD, XDD, impedance)


@pytest.mark.parametrize(
    "mutate, field",
    [
        (lambda m: setattr(m, "mode", 7), "mode"),
        (lambda m: m.stiffness.__setitem__(2, math.inf), "stiffness[2]"),
        (lambda m: m.pose.__setitem__(0, math.nan), "pose[0]"),
        (lambda m: setattr(m.header, "frame_id", "map"), "header.frame_id"),
    ],
)
def test_setpoint_from_msg_rejects(mutate, field):
    msg = setpoint_to_msg(STAMP, X, XD, XDD, IMP)
    mutate(msg)
    with raises_field(field):
        setpoint_from_msg(msg, frame_id=FRAME_WORLD)


def test_classification_round_trip_and_chain_convention():
    from prr_msgs.msg import Classification
    from prr_msgs_py.convert import (
        classification_from_msg,
        classification_to_msg,
        distances_from_msg,
    )

    d = ([0.01, 0.2, 0.3], [0.4, 0.5, 0.6], [0.0, 0.05, 0.07])
    msg = classification_to_msg(7_000_000, True, 0.93, 2, (0.01, 0.04, 0.95), *d)
    assert (msg.contact, msg.chain) == (Classification.CLAMPING, 3)
    assert classification_from_msg(msg) == (7_000_000, True, 0.93, 2, (0.01, 0.04, 0.95))
    assert all(np.array_equal(a, b) for a, b in zip(distances_from_msg(msg), d, strict=True))
    collision = classification_to_msg(8_000_000, False, 0.1, 1, (0.2, 0.5, 0.3), *d)
    assert (collision.contact, collision.chain) == (
        Classification.COLLISION,
        Classification.CHAIN_NONE,
    )
    assert classification_from_msg(collision)[3] == 1  # FNN 2's most probable chain
    with raises_field("p"):
        classification_to_msg(0, False, 1.5, 0, (0.3, 0.3, 0.4))
    with raises_field("chain"):
        classification_to_msg(0, False, 0.5, 3, (0.3, 0.3, 0.4))
    msg.chain = 0
    with raises_field("chain"):
        classification_from_msg(msg)


def test_planner_event_round_trip_every_kind():
    from prr_msgs.msg import PlannerEvent
    from prr_msgs_py.convert import EVENT_KINDS, event_from_msg, event_to_msg

    assert len(set(EVENT_KINDS.values())) == len(EVENT_KINDS) == 11
    for kind, value in EVENT_KINDS.items():
        assert getattr(PlannerEvent, kind.upper()) == value
        got = event_from_msg(event_to_msg(12_000_000, kind, "text"))
        assert (got.stamp_ns, got.kind, got.detail, got.target, got.chain) == (
            12_000_000, kind, "text", None, None
        )  # fmt: skip
    msg = event_to_msg(5, "reaction_start", "r", target=(0.01, 0.24, -0.0003), chain=1)
    ev = event_from_msg(deserialize_message(serialize_message(msg), PlannerEvent))
    assert np.array_equal(ev.target, (0.01, 0.24, -0.0003)) and ev.chain == 1 and msg.chain == 2
    ev = event_from_msg(event_to_msg(5, "detection", wrench=(10.0, 0, 0), ratio=1.5))
    assert np.array_equal(ev.wrench, (10.0, 0, 0)) and ev.ratio == 1.5 and ev.target is None
    with raises_field("kind"):
        event_to_msg(5, "explosion")
    msg.kind = 200
    with raises_field("kind"):
        event_from_msg(msg)


def test_contact_metrics_round_trip_with_missing_times():
    from prr_msgs_py.convert import metrics_from_msg, metrics_to_msg

    c = dict(
        index=2, start=1.101, end=None, detection=1.105, reaction_start=None, peak_force=87.5,
        peak_time=1.12, body_region="lower_arm", iso_transient_limit=320.0, below_iso=True,
        duration=None,
    )  # fmt: skip
    msg = metrics_to_msg(**c)
    assert math.isnan(msg.end) and math.isnan(msg.reaction_start) and not msg.released
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id) == (
        1,
        101_000_000,
        FRAME_FTS,
    )
    got = metrics_from_msg(msg)
    assert got == {**{k: v for k, v in c.items() if k != "duration"}, "released": False}
    assert metrics_from_msg(metrics_to_msg(**{**c, "end": 1.3}))["released"] is True
    with raises_field("detection"):
        metrics_to_msg(**{**c, "detection": math.nan})


# ---- the observer's estimate (prr_msgs/Estimate)


def test_estimate_round_trips_with_the_standard_topics_values(field_checks):
    from prr_msgs_py.convert import estimate_from_msg, estimate_to_msg

    x, xd, Ff, tau = (0.1, -0.05, 0.3), (0.2, -0.1, 0.5), (1.0, 2.0, -0.1), (0.4, -0.2, 0.1)
    qd = (0.5, -0.25, 0.125, 1.0, -2.0, 0.0)
    msg = estimate_to_msg(STAMP, x, xd, F, Ff, tau, qd)
    assert msg.header.frame_id == FRAME_WORLD
    # every part equals the standard message of the same values
    assert msg.pose == pose_to_msg(STAMP, x).pose
    assert msg.twist == twist_to_msg(STAMP, xd).twist
    assert msg.wrench == wrench_to_msg(STAMP, F).wrench
    assert msg.detection_wrench == wrench_to_msg(STAMP, Ff).wrench
    assert list(msg.detection_joint_torque) == list(tau)
    assert list(msg.joint_velocity) == list(qd)
    for m in (msg, wire(msg)):
        est = estimate_from_msg(m)
        assert est.stamp_ns == STAMP
        for got, want in zip(est[1:], (x, xd, F, Ff, tau, qd), strict=True):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)


def test_estimate_rejections_name_the_field():
    from prr_msgs_py.convert import estimate_from_msg, estimate_to_msg

    z = (0.0, 0.0, 0.0)
    cases = [
        ("header.frame_id", lambda m: setattr(m.header, "frame_id", FRAME_PLATFORM_ALIGNED)),
        ("pose.position.z", lambda m: setattr(m.pose.position, "z", 0.1)),
        ("twist.angular", lambda m: setattr(m.twist.angular, "x", 0.2)),
        ("detection_wrench.force", lambda m: setattr(m.detection_wrench.force, "y", math.nan)),
        ("detection_joint_torque", lambda m: m.detection_joint_torque.__setitem__(2, math.inf)),
        ("joint_velocity", lambda m: m.joint_velocity.__setitem__(4, math.nan)),
    ]
    for field, mutate in cases:
        msg = estimate_to_msg(STAMP, z, z, z, z, z, z * 2)
        mutate(msg)
        with raises_field(field):
            estimate_from_msg(msg)
    with raises_field("tau_fast"):
        estimate_to_msg(STAMP, z, z, z, z, (0.0, math.nan, 0.0), z * 2)
    with raises_field("qd"):
        estimate_to_msg(STAMP, z, z, z, z, z, z)
