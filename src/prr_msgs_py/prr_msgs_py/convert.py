"""numpy <-> message conversions of the prr contract.

Every ``*_to_msg`` validates its inputs (finite, correct shape) before touching the message,
fills and returns ``msg`` if one is given instead of allocating a new one, and leaves ``msg``
unchanged when validation fails. Every ``*_from_msg`` validates the message and returns new
float64 arrays. Stamps are integer nanoseconds. Any violation raises ``MessageError`` whose text
starts with the offending field.

Planar conventions (all in the frame named by the message header):

- pose ``x = (x [m], y [m], x_r [rad])``, ``x_r`` the yaw about z; z = 0 and the orientation is
  the quaternion about z. Decoded yaw lies in [-pi, pi].
- twist ``xd = (v_x [m/s], v_y [m/s], w_z [rad/s])``.
- acceleration ``xdd = (a_x [m/s^2], a_y [m/s^2], alpha_z [rad/s^2])``.
- wrench ``F = (f_x [N], f_y [N], m_z [N m])``; full wrench ``w = (f_x, f_y, f_z [N],
  t_x, t_y, t_z [N m])``.

Typed messages of ``prr_msgs`` (the layouts, units and frames are in their ``.msg`` files):

- ``ImpedanceSetpoint`` (``setpoint_to_msg`` / ``setpoint_from_msg``): the desired planar pose,
  twist and acceleration in ``FRAME_WORLD`` and the controller's ``(mode, stiffness,
  damping_ratio)`` for the sample of the header stamp.
- ``Classification`` (``classification_to_msg`` / ``classification_from_msg``).
- ``PlannerEvent`` (``event_to_msg`` / ``event_from_msg``), kinds named as the planner names
  them (``EVENT_KINDS``).
- ``ContactMetrics`` (``metrics_to_msg`` / ``metrics_from_msg``).

Only shape and finiteness of stiffness and damping ratio are checked here; which values it
accepts is the controller's decision.
"""

import math
from array import array
from collections.abc import Sequence
from functools import lru_cache
from math import isfinite
from numbers import Integral, Real
from typing import NamedTuple

import numpy as np
from geometry_msgs.msg import (
    Point,
    PoseStamped,
    Quaternion,
    Twist,
    TwistStamped,
    Vector3,
    WrenchStamped,
)
from numpy.typing import ArrayLike, NDArray
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from prr_msgs.msg import (
    Classification,
    ContactMetrics,
    Estimate,
    ImpedanceSetpoint,
    PlannerEvent,
)
from prr_msgs_py.names import (
    ACTIVE_JOINT_NAMES,
    CONTROLLER_MODES,
    FRAME_FTS,
    FRAME_PLATFORM_ALIGNED,
    FRAME_WORLD,
    JOINT_NAMES,
)
from prr_msgs_py.stamps import ns_to_stamp, stamp_to_ns

PLANAR_TOL = 1e-9
UNIT_QUATERNION_TOL = 1e-6

Vec = NDArray[np.float64]
ImpedanceFields = tuple[int, Vec, Vec]
"""``(mode, stiffness (3,) [N/m, N/m, N m/rad], damping_ratio (3,) [-])`` as a set-point
message carries them; the validated command is :class:`prr_msgs_py.commands.Impedance`."""

_JOINT_NAMES_LIST = list(JOINT_NAMES)
_ACTIVE_JOINT_NAMES_LIST = list(ACTIVE_JOINT_NAMES)
_STIFFNESS_LABELS = ("k_x", "k_y", "k_r")
_DAMPING_LABELS = ("D_xi_x", "D_xi_y", "D_xi_r")
_MODES_TEXT = "0 normal, 1 reduced, 2 zero-g"
_XYZ = ("x", "y", "z")
_XYZW = ("x", "y", "z", "w")


class MessageError(ValueError):
    """A message or array violates the prr contract; ``field`` names the offending field."""

    def __init__(self, field: str, problem: str) -> None:
        super().__init__(f"{field}: {problem}")
        self.field = field
        self.problem = problem

    def __reduce__(self):
        return type(self), (self.field, self.problem)


def _non_finite(values: Sequence[float], field: str, labels: Sequence[str] | None) -> MessageError:
    i = next(i for i, v in enumerate(values) if not isfinite(v))
    where = f"{field}[{i}]" if labels is None else f"{field}[{i}] ({labels[i]})"
    return MessageError(where, f"{values[i]} is not finite")


def _vector(
    value: ArrayLike, size: int, field: str, labels: Sequence[str] | None = None
) -> list[float]:
    """Validate a (size,) array-like of finite numbers; return it as a list of Python floats."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MessageError(field, f"not convertible to float64 ({exc})") from None
    if arr.shape != (size,):
        raise MessageError(field, f"expected shape ({size},), got {arr.shape}")
    values = arr.tolist()
    if not all(map(isfinite, values)):
        raise _non_finite(values, field, labels)
    return values


def _check_frame_id(frame_id: str) -> None:
    if not isinstance(frame_id, str):
        raise MessageError("frame_id", f"expected a str, got {type(frame_id).__name__}")


def _write_header(header: Header, stamp_ns: int, frame_id: str) -> None:
    try:
        ns_to_stamp(stamp_ns, header.stamp)
    except (TypeError, ValueError) as exc:
        raise MessageError("stamp_ns", str(exc)) from None
    if header.frame_id != frame_id:
        header.frame_id = frame_id


def _read_stamp(msg, frame_id: str | None = None) -> int:
    header = msg.header
    if frame_id is not None and header.frame_id != frame_id:
        raise MessageError("header.frame_id", f"expected {frame_id!r}, got {header.frame_id!r}")
    try:
        return stamp_to_ns(header.stamp)
    except (TypeError, ValueError) as exc:
        raise MessageError("header.stamp", str(exc)) from None


def _xyz(v: Point | Vector3, field: str) -> tuple[float, float, float]:
    x, y, z = v.x, v.y, v.z
    try:
        if isfinite(x) and isfinite(y) and isfinite(z):
            return x, y, z
    except TypeError:
        pass
    raise _bad_scalar((x, y, z), _XYZ, field)


def _xyzw(q: Quaternion, field: str) -> tuple[float, float, float, float]:
    x, y, z, w = q.x, q.y, q.z, q.w
    try:
        if isfinite(x) and isfinite(y) and isfinite(z) and isfinite(w):
            return x, y, z, w
    except TypeError:
        pass
    raise _bad_scalar((x, y, z, w), _XYZW, field)


def _bad_scalar(values: tuple, names: tuple[str, ...], field: str) -> MessageError:
    for name, value in zip(names, values, strict=True):
        if not isinstance(value, Real):
            return MessageError(f"{field}.{name}", f"{value!r} is not a number")
        if not isfinite(value):
            return MessageError(f"{field}.{name}", f"{value} is not finite")
    return MessageError(field, f"invalid values {values!r}")


def _fill_doubles(msg, attr: str, values: list[float]) -> None:
    current = getattr(msg, attr)
    if isinstance(current, array) and current.typecode == "d" and len(current) == len(values):
        current[:] = array("d", values)
    else:
        setattr(msg, attr, array("d", values))


def _clear_doubles(msg, attr: str) -> None:
    if len(getattr(msg, attr)):
        setattr(msg, attr, array("d"))


def _permutation(names, expected: tuple[str, ...], expected_list: list[str]) -> NDArray | None:
    """Return indices taking ``names`` order to ``expected`` order, None if already equal."""
    if names == expected_list:
        return None
    if not all(isinstance(name, str) for name in names):
        raise MessageError("name", f"entries must be strings, got {list(names)!r}")
    return _permutation_of(tuple(names), expected)


@lru_cache(maxsize=64)
def _permutation_of(names: tuple[str, ...], expected: tuple[str, ...]) -> NDArray:
    index: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in index:
            raise MessageError("name", f"duplicate joint name {name!r}")
        index[name] = i
    unknown = [name for name in names if name not in expected]
    missing = [name for name in expected if name not in index]
    if unknown or missing:
        raise MessageError(
            "name",
            f"expected a permutation of {list(expected)}; unknown {unknown}, missing {missing}",
        )
    perm = np.array([index[name] for name in expected], dtype=np.intp)
    perm.flags.writeable = False
    return perm


def _joint_values(value, field: str, names, perm: NDArray | None) -> Vec:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MessageError(field, f"not convertible to float64 ({exc})") from None
    if arr.shape != (len(names),):
        raise MessageError(
            field, f"expected {len(names)} values (one per name), got shape {arr.shape}"
        )
    values = value if isinstance(value, array) else arr.tolist()
    if not all(map(isfinite, values)):
        raise _non_finite(arr.tolist(), field, names)
    return arr if perm is None else arr[perm]


def joint_state_to_msg(
    stamp_ns: int,
    q: ArrayLike,
    qd: ArrayLike,
    tau: ArrayLike,
    msg: JointState | None = None,
) -> JointState:
    """Return a ``JointState`` of all 6 joints with ``name = JOINT_NAMES``.

    ``q`` [rad], ``qd`` [rad/s], ``tau`` [N m] are shape (6,) in ``JOINT_NAMES`` order (active
    joints, then elbows); on ``JOINT_STATES`` ``tau`` is the measured motor torque of the active
    joints and 0 for the elbows. ``stamp_ns`` [ns]; ``header.frame_id`` is empty.
    """
    q = _vector(q, 6, "q", JOINT_NAMES)
    qd = _vector(qd, 6, "qd", JOINT_NAMES)
    tau = _vector(tau, 6, "tau", JOINT_NAMES)
    if msg is None:
        msg = JointState()
    _write_header(msg.header, stamp_ns, "")
    if msg.name != _JOINT_NAMES_LIST:
        msg.name = list(JOINT_NAMES)
    _fill_doubles(msg, "position", q)
    _fill_doubles(msg, "velocity", qd)
    _fill_doubles(msg, "effort", tau)
    return msg


def joint_state_from_msg(msg: JointState) -> tuple[int, Vec, Vec, Vec]:
    """Return ``(stamp_ns, q [rad], qd [rad/s], tau [N m])``, arrays (6,) in ``JOINT_NAMES`` order.

    ``msg.name`` must be a permutation of ``JOINT_NAMES``; values are reordered by name.
    ``position``, ``velocity`` and ``effort`` must each hold one value per name.
    """
    names = msg.name
    perm = _permutation(names, JOINT_NAMES, _JOINT_NAMES_LIST)
    stamp_ns = _read_stamp(msg)
    q = _joint_values(msg.position, "position", names, perm)
    qd = _joint_values(msg.velocity, "velocity", names, perm)
    tau = _joint_values(msg.effort, "effort", names, perm)
    return stamp_ns, q, qd, tau


def torque_command_to_msg(
    stamp_ns: int, tau_a: ArrayLike, msg: JointState | None = None
) -> JointState:
    """Return the active-joint torque command: ``name = ACTIVE_JOINT_NAMES``, effort only.

    ``tau_a`` [N m] is shape (3,) in ``ACTIVE_JOINT_NAMES`` order; position and velocity are
    empty. ``stamp_ns`` [ns]; ``header.frame_id`` is empty.
    """
    tau_a = _vector(tau_a, 3, "tau_a", ACTIVE_JOINT_NAMES)
    if msg is None:
        msg = JointState()
    _write_header(msg.header, stamp_ns, "")
    if msg.name != _ACTIVE_JOINT_NAMES_LIST:
        msg.name = list(ACTIVE_JOINT_NAMES)
    _clear_doubles(msg, "position")
    _clear_doubles(msg, "velocity")
    _fill_doubles(msg, "effort", tau_a)
    return msg


def torque_command_from_msg(msg: JointState) -> tuple[int, Vec]:
    """Return ``(stamp_ns, tau_a [N m])``, ``tau_a`` (3,) in ``ACTIVE_JOINT_NAMES`` order.

    ``msg.name`` must be a permutation of ``ACTIVE_JOINT_NAMES`` (reordered by name), ``effort``
    must hold one value per name, ``position`` and ``velocity`` must be empty.
    """
    names = msg.name
    perm = _permutation(names, ACTIVE_JOINT_NAMES, _ACTIVE_JOINT_NAMES_LIST)
    stamp_ns = _read_stamp(msg)
    for field in ("position", "velocity"):
        if len(getattr(msg, field)):
            raise MessageError(field, "must be empty in a torque command")
    return stamp_ns, _joint_values(msg.effort, "effort", names, perm)


def planar_pose_values(px: float, py: float, yaw: float) -> tuple[float, ...]:
    """The 7 numbers of a planar pose in message order: position x, y, z, quaternion x, y, z, w."""
    half = 0.5 * yaw
    return (px, py, 0.0, 0.0, 0.0, math.sin(half), math.cos(half))


def planar_twist_values(vx: float, vy: float, wz: float) -> tuple[float, ...]:
    """The 6 numbers of a planar twist in message order: linear x, y, z, angular x, y, z."""
    return (vx, vy, 0.0, 0.0, 0.0, wz)


def planar_wrench_values(fx: float, fy: float, mz: float) -> tuple[float, ...]:
    """The 6 numbers of a planar wrench in message order: force x, y, z, torque x, y, z."""
    return (fx, fy, 0.0, 0.0, 0.0, mz)


def _read_planar_wrench(wrench, field: str) -> Vec:
    """``(f_x, f_y, m_z)`` of a Wrench; ``force.z``, ``torque.x`` and ``torque.y`` are ignored
    but must be finite."""
    fx, fy, _ = _xyz(wrench.force, f"{field}.force")
    _, _, mz = _xyz(wrench.torque, f"{field}.torque")
    return np.array((fx, fy, mz))


def _write_planar_pose(
    translation: Point | Vector3, rotation: Quaternion, px: float, py: float, yaw: float
) -> None:
    (
        translation.x,
        translation.y,
        translation.z,
        rotation.x,
        rotation.y,
        rotation.z,
        rotation.w,
    ) = planar_pose_values(px, py, yaw)


def _read_planar_pose(
    translation: Point | Vector3, rotation: Quaternion, t_field: str, r_field: str
) -> Vec:
    px, py, pz = _xyz(translation, t_field)
    qx, qy, qz, qw = _xyzw(rotation, r_field)
    return _planar_pose(px, py, pz, qx, qy, qz, qw, t_field, r_field)


def _planar_pose(
    px: float,
    py: float,
    pz: float,
    qx: float,
    qy: float,
    qz: float,
    qw: float,
    t_field: str,
    r_field: str,
) -> Vec:
    """``(x, y, yaw)`` of a pose's 7 finite numbers; MessageError unless planar."""
    if abs(pz) > PLANAR_TOL:
        raise MessageError(f"{t_field}.z", f"{pz} is not 0: the pose is not planar")
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if abs(norm - 1.0) > UNIT_QUATERNION_TOL:
        raise MessageError(r_field, f"not a unit quaternion (norm {norm})")
    if abs(qx) > PLANAR_TOL or abs(qy) > PLANAR_TOL:
        raise MessageError(r_field, f"rotation axis is not z (x={qx}, y={qy})")
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), qw * qw + qx * qx - qy * qy - qz * qz)
    return np.array((px, py, yaw))


def _write_planar_twist(twist: Twist, vx: float, vy: float, wz: float) -> None:
    linear, angular = twist.linear, twist.angular
    linear.x, linear.y, linear.z, angular.x, angular.y, angular.z = planar_twist_values(vx, vy, wz)


def _read_planar_twist(twist: Twist, field: str) -> Vec:
    vx, vy, vz = _xyz(twist.linear, f"{field}.linear")
    wx, wy, wz = _xyz(twist.angular, f"{field}.angular")
    return _planar_twist(vx, vy, vz, wx, wy, wz, field)


def _planar_twist(
    vx: float, vy: float, vz: float, wx: float, wy: float, wz: float, field: str
) -> Vec:
    """``(v_x, v_y, w_z)`` of a twist's 6 finite numbers; MessageError unless planar."""
    if abs(vz) > PLANAR_TOL or abs(wx) > PLANAR_TOL or abs(wy) > PLANAR_TOL:
        name, value = next(
            (n, v)
            for n, v in (("linear.z", vz), ("angular.x", wx), ("angular.y", wy))
            if abs(v) > PLANAR_TOL
        )
        raise MessageError(f"{field}.{name}", f"{value} is not 0: not planar")
    return np.array((vx, vy, wz))


def _set_xyz(vector: Vector3, x: float, y: float, z: float) -> None:
    vector.x = x
    vector.y = y
    vector.z = z


def pose_to_msg(
    stamp_ns: int,
    x: ArrayLike,
    frame_id: str = FRAME_WORLD,
    msg: PoseStamped | None = None,
) -> PoseStamped:
    """Return a ``PoseStamped`` of the planar pose ``x = (x [m], y [m], yaw [rad])``.

    Position z is 0, the orientation is the unit quaternion about z. ``stamp_ns`` [ns].
    """
    px, py, yaw = _vector(x, 3, "x")
    _check_frame_id(frame_id)
    if msg is None:
        msg = PoseStamped()
    _write_header(msg.header, stamp_ns, frame_id)
    _write_planar_pose(msg.pose.position, msg.pose.orientation, px, py, yaw)
    return msg


def pose_from_msg(msg: PoseStamped, frame_id: str | None = None) -> tuple[int, Vec]:
    """Return ``(stamp_ns, x)`` with ``x = (x [m], y [m], yaw [rad])``, yaw in [-pi, pi].

    Rejects a non-finite value, position z != 0, a non-unit quaternion (|norm - 1| > 1e-6) and
    a rotation axis other than z (|qx| or |qy| > 1e-9). If ``frame_id`` is given,
    ``header.frame_id`` must equal it.
    """
    stamp_ns = _read_stamp(msg, frame_id)
    pose = msg.pose
    return stamp_ns, _read_planar_pose(
        pose.position, pose.orientation, "pose.position", "pose.orientation"
    )


def twist_to_msg(
    stamp_ns: int,
    xd: ArrayLike,
    frame_id: str = FRAME_WORLD,
    msg: TwistStamped | None = None,
) -> TwistStamped:
    """Return a ``TwistStamped`` of the planar twist ``xd = (v_x [m/s], v_y [m/s], w_z [rad/s])``.

    ``linear.z``, ``angular.x`` and ``angular.y`` are 0. ``stamp_ns`` [ns].
    """
    vx, vy, wz = _vector(xd, 3, "xd")
    _check_frame_id(frame_id)
    if msg is None:
        msg = TwistStamped()
    _write_header(msg.header, stamp_ns, frame_id)
    _write_planar_twist(msg.twist, vx, vy, wz)
    return msg


def twist_from_msg(msg: TwistStamped, frame_id: str | None = None) -> tuple[int, Vec]:
    """Return ``(stamp_ns, xd)`` with ``xd = (v_x [m/s], v_y [m/s], w_z [rad/s])``.

    Rejects a non-finite value and ``linear.z``, ``angular.x`` or ``angular.y`` beyond 1e-9. If
    ``frame_id`` is given, ``header.frame_id`` must equal it.
    """
    stamp_ns = _read_stamp(msg, frame_id)
    return stamp_ns, _read_planar_twist(msg.twist, "twist")


def wrench_to_msg(
    stamp_ns: int,
    F: ArrayLike,
    frame_id: str = FRAME_PLATFORM_ALIGNED,
    msg: WrenchStamped | None = None,
) -> WrenchStamped:
    """Return a ``WrenchStamped`` of the planar wrench ``F = (f_x [N], f_y [N], m_z [N m])``.

    ``force.z``, ``torque.x`` and ``torque.y`` are 0. The default frame is the one of the
    estimated external wrench (force along world axes, moment about the platform centre).
    """
    fx, fy, mz = _vector(F, 3, "F")
    _check_frame_id(frame_id)
    if msg is None:
        msg = WrenchStamped()
    _write_header(msg.header, stamp_ns, frame_id)
    wrench = msg.wrench
    _set_xyz(wrench.force, fx, fy, 0.0)
    _set_xyz(wrench.torque, 0.0, 0.0, mz)
    return msg


def wrench_from_msg(msg: WrenchStamped, frame_id: str | None = None) -> tuple[int, Vec]:
    """Return ``(stamp_ns, F)`` with ``F = (f_x [N], f_y [N], m_z [N m])``.

    ``force.z``, ``torque.x`` and ``torque.y`` are ignored but must be finite. If ``frame_id``
    is given, ``header.frame_id`` must equal it.
    """
    stamp_ns = _read_stamp(msg, frame_id)
    return stamp_ns, _read_planar_wrench(msg.wrench, "wrench")


class EstimateData(NamedTuple):
    """One sample's estimate: ``x``, ``xd`` in world, ``F``, ``F_fast`` in platform_aligned.

    ``stamp_ns`` [ns]; ``x = (x [m], y [m], yaw [rad])``; ``xd = (v_x, v_y [m/s], w_z
    [rad/s])``; ``F``, ``F_fast = (f_x, f_y [N], m_z [N m])``; ``tau_fast`` [N m] at the
    active joints A1..A3; ``qd`` (6,) the joint rates of the estimated twist [rad/s] in
    ``JOINT_NAMES`` order.
    """

    stamp_ns: int
    x: Vec
    xd: Vec
    F: Vec
    F_fast: Vec
    tau_fast: Vec
    qd: Vec


def estimate_values(
    x: ArrayLike,
    xd: ArrayLike,
    F: ArrayLike,
    F_fast: ArrayLike,
    tau_fast: ArrayLike,
    qd: ArrayLike,
) -> tuple[float, ...]:
    """The 34 float64 of an ``Estimate`` in message order (validated; units at
    :class:`EstimateData`)."""
    return (
        *planar_pose_values(*_vector(x, 3, "x")),
        *planar_twist_values(*_vector(xd, 3, "xd")),
        *planar_wrench_values(*_vector(F, 3, "F")),
        *planar_wrench_values(*_vector(F_fast, 3, "F_fast")),
        *_vector(tau_fast, 3, "tau_fast", ACTIVE_JOINT_NAMES),
        *_vector(qd, 6, "qd", JOINT_NAMES),
    )


def estimate_to_msg(
    stamp_ns: int,
    x: ArrayLike,
    xd: ArrayLike,
    F: ArrayLike,
    F_fast: ArrayLike,
    tau_fast: ArrayLike,
    qd: ArrayLike,
    msg: Estimate | None = None,
) -> Estimate:
    """Return a ``prr_msgs/Estimate`` of one sample (units and frames at
    :class:`EstimateData`; header frame world)."""
    v = estimate_values(x, xd, F, F_fast, tau_fast, qd)
    if msg is None:
        msg = Estimate()
    _write_header(msg.header, stamp_ns, FRAME_WORLD)
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z, o.x, o.y, o.z, o.w = v[0:7]
    lin, ang = msg.twist.linear, msg.twist.angular
    lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = v[7:13]
    for wrench, i in ((msg.wrench, 13), (msg.detection_wrench, 19)):
        f, t = wrench.force, wrench.torque
        f.x, f.y, f.z, t.x, t.y, t.z = v[i : i + 6]
    msg.detection_joint_torque = array("d", v[25:28])
    msg.joint_velocity = array("d", v[28:34])
    return msg


def estimate_from_msg(msg: Estimate) -> EstimateData:
    """The :class:`EstimateData` of an ``Estimate``.

    Rejects a frame other than world, a non-finite value, a pose or twist that is not
    planar (as :func:`pose_from_msg`, :func:`twist_from_msg`); the wrenches' ``force.z``,
    ``torque.x`` and ``torque.y`` are ignored but must be finite.
    """
    stamp_ns = _read_stamp(msg, FRAME_WORLD)
    pose = msg.pose
    x = _read_planar_pose(pose.position, pose.orientation, "pose.position", "pose.orientation")
    xd = _read_planar_twist(msg.twist, "twist")
    F = _read_planar_wrench(msg.wrench, "wrench")
    F_fast = _read_planar_wrench(msg.detection_wrench, "detection_wrench")
    tau = _fixed3(msg.detection_joint_torque, "detection_joint_torque", ACTIVE_JOINT_NAMES)
    qd = _fixed(msg.joint_velocity, 6, "joint_velocity", JOINT_NAMES)
    return EstimateData(stamp_ns, x, xd, F, F_fast, tau, qd)


def estimate_from_values(stamp_ns: int, v: Sequence[float]) -> EstimateData:
    """The :class:`EstimateData` of an ``Estimate``'s 34 float64 in message order (as
    :func:`estimate_values` gives them), all finite, and its stamp [ns]: the checks and
    results of :func:`estimate_from_msg` for a message with these numbers."""
    x = _planar_pose(*v[0:7], "pose.position", "pose.orientation")
    xd = _planar_twist(*v[7:13], "twist")
    F = np.array((v[13], v[14], v[18]))
    F_fast = np.array((v[19], v[20], v[24]))
    return EstimateData(stamp_ns, x, xd, F, F_fast, np.array(v[25:28]), np.array(v[28:34]))


def wrench6_to_msg(
    stamp_ns: int,
    w: ArrayLike,
    frame_id: str = FRAME_FTS,
    msg: WrenchStamped | None = None,
) -> WrenchStamped:
    """Return a ``WrenchStamped`` of ``w = (f_x, f_y, f_z [N], t_x, t_y, t_z [N m])``.

    The default frame is the force-torque sensor of the contact partner. ``stamp_ns`` [ns].
    """
    fx, fy, fz, tx, ty, tz = _vector(w, 6, "w")
    _check_frame_id(frame_id)
    if msg is None:
        msg = WrenchStamped()
    _write_header(msg.header, stamp_ns, frame_id)
    wrench = msg.wrench
    _set_xyz(wrench.force, fx, fy, fz)
    _set_xyz(wrench.torque, tx, ty, tz)
    return msg


def wrench6_from_msg(msg: WrenchStamped, frame_id: str | None = None) -> tuple[int, Vec]:
    """Return ``(stamp_ns, w)`` with ``w = (f_x, f_y, f_z [N], t_x, t_y, t_z [N m])``.

    If ``frame_id`` is given, ``header.frame_id`` must equal it.
    """
    stamp_ns = _read_stamp(msg, frame_id)
    wrench = msg.wrench
    force = _xyz(wrench.force, "wrench.force")
    torque = _xyz(wrench.torque, "wrench.torque")
    return stamp_ns, np.array(force + torque)


def _impedance_values(impedance) -> tuple[int, list[float], list[float]]:
    """Validate ``(mode, stiffness, damping_ratio)``; return it with lists of floats."""
    try:
        mode, stiffness, damping_ratio = impedance
    except (TypeError, ValueError):
        hint = (
            "; pass the message to reuse as msg=..."
            if isinstance(impedance, ImpedanceSetpoint)
            else ""
        )
        raise MessageError(
            "impedance",
            "expected (mode, stiffness (3,), damping_ratio (3,)), "
            f"got {type(impedance).__name__}{hint}",
        ) from None
    if isinstance(mode, bool) or not isinstance(mode, Integral):
        raise MessageError("impedance.mode", f"expected an int, got {type(mode).__name__} {mode!r}")
    if mode not in CONTROLLER_MODES:
        raise MessageError("impedance.mode", f"{mode} is not a controller mode ({_MODES_TEXT})")
    k = _vector(stiffness, 3, "impedance.stiffness", _STIFFNESS_LABELS)
    zeta = _vector(damping_ratio, 3, "impedance.damping_ratio", _DAMPING_LABELS)
    return int(mode), k, zeta


def setpoint_values(
    x: ArrayLike, xd: ArrayLike, xdd: ArrayLike, impedance: tuple[int, ArrayLike, ArrayLike]
) -> tuple[int, list[float]]:
    """``(mode, the 15 float64 of an ImpedanceSetpoint in message order)``, validated as in
    ``setpoint_to_msg``: pose, twist, acceleration, stiffness, damping ratio."""
    px = _vector(x, 3, "x")
    vx = _vector(xd, 3, "xd")
    ax = _vector(xdd, 3, "xdd")
    mode, k, zeta = _impedance_values(impedance)
    return mode, px + vx + ax + k + zeta


def setpoint_to_msg(
    stamp_ns: int,
    x: ArrayLike,
    xd: ArrayLike,
    xdd: ArrayLike,
    impedance: tuple[int, ArrayLike, ArrayLike],
    msg: ImpedanceSetpoint | None = None,
) -> ImpedanceSetpoint:
    """Return the ``ImpedanceSetpoint`` of sample ``stamp_ns`` [ns] in ``FRAME_WORLD``.

    ``x = (x [m], y [m], phi [rad])``, ``xd = (v_x [m/s], v_y [m/s], w_z [rad/s])``,
    ``xdd = (a_x [m/s^2], a_y [m/s^2], alpha_z [rad/s^2])``; ``impedance = (mode, stiffness,
    damping_ratio)`` with ``mode`` an int in ``CONTROLLER_MODES``, ``stiffness = (k_x [N/m],
    k_y [N/m], k_r [N m/rad])`` and ``damping_ratio = (D_xi_x, D_xi_y, D_xi_r)`` [-], both
    finite, any sign (which values it accepts is the controller's decision).
    """
    mode, v = setpoint_values(x, xd, xdd, impedance)
    if msg is None:
        msg = ImpedanceSetpoint()
    _write_header(msg.header, stamp_ns, FRAME_WORLD)
    msg.pose, msg.twist, msg.acceleration = v[0:3], v[3:6], v[6:9]
    msg.mode = mode
    msg.stiffness, msg.damping_ratio = v[9:12], v[12:15]
    return msg


def _fixed3(value, field: str, labels: Sequence[str] | None = None) -> Vec:
    """A float64[3] field of a message (or a wire view) as a new finite (3,) array."""
    return _fixed(value, 3, field, labels)


def _fixed(value, size: int, field: str, labels: Sequence[str] | None = None) -> Vec:
    """A float64[size] field of a message (or a wire view) as a new finite array."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MessageError(field, f"not convertible to float64 ({exc})") from None
    if arr.shape != (size,):
        raise MessageError(field, f"expected {size} values, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise _non_finite(arr.tolist(), field, labels)
    return arr


def setpoint_from_msg(
    msg: ImpedanceSetpoint, frame_id: str | None = None
) -> tuple[int, Vec, Vec, Vec, ImpedanceFields]:
    """Return ``(stamp_ns, x, xd, xdd, (mode, stiffness, damping_ratio))`` of a set-point.

    Units as in ``setpoint_to_msg``; arrays (3,) float64, ``mode`` an int in
    ``CONTROLLER_MODES``. Rejects a non-finite value and an unknown mode. If ``frame_id`` is
    given, ``header.frame_id`` must equal it.
    """
    stamp_ns = _read_stamp(msg, frame_id)
    x = _fixed3(msg.pose, "pose")
    xd = _fixed3(msg.twist, "twist")
    xdd = _fixed3(msg.acceleration, "acceleration")
    mode = msg.mode
    if mode not in CONTROLLER_MODES:
        raise MessageError("mode", f"{mode} is not a controller mode ({_MODES_TEXT})")
    k = _fixed3(msg.stiffness, "stiffness", _STIFFNESS_LABELS)
    zeta = _fixed3(msg.damping_ratio, "damping_ratio", _DAMPING_LABELS)
    return stamp_ns, x, xd, xdd, (int(mode), k, zeta)


# ------------------------------------------------------------------ classification
def _probabilities(p_clamping, p_chain, field: str) -> list[float]:
    try:
        p = [float(p_clamping), *(float(v) for v in p_chain)]
    except (TypeError, ValueError) as exc:
        raise MessageError(field, f"not numbers ({exc})") from None
    if len(p) != 4 or not all(isfinite(v) and 0.0 <= v <= 1.0 for v in p):
        raise MessageError(field, f"probabilities must be 4 numbers in [0, 1], got {p}")
    return p


def classification_values(
    p_clamping: float,
    p_chain: ArrayLike,
    d: ArrayLike,
    d_base: ArrayLike,
    d_elbow: ArrayLike,
) -> list[float]:
    """The 13 float64 of a ``Classification`` in message order, validated: probabilities in
    [0, 1], distances [m] finite and >= 0."""
    p = _probabilities(p_clamping, p_chain, "p")
    dist = _vector(d, 3, "d") + _vector(d_base, 3, "d_base") + _vector(d_elbow, 3, "d_elbow")
    if min(dist) < 0.0:
        raise MessageError("d", f"distances must be >= 0, got {dist}")
    return p + dist


def classification_to_msg(
    stamp_ns: int,
    clamping: bool,
    p_clamping: float,
    chain: int,
    p_chain: ArrayLike,
    d: ArrayLike = (0.0, 0.0, 0.0),
    d_base: ArrayLike = (0.0, 0.0, 0.0),
    d_elbow: ArrayLike = (0.0, 0.0, 0.0),
    msg: Classification | None = None,
) -> Classification:
    """The ``Classification`` of sample ``stamp_ns`` [ns] (frame ``FRAME_WORLD``).

    ``chain`` is FNN 2's most probable chain, 0-based (0..2) here; the message carries it as
    1..3 for a clamping and ``CHAIN_NONE`` for a collision. ``d``, ``d_base``, ``d_elbow`` [m]:
    distances of the line of action to the coupling, base and elbow joints of each chain.
    """
    values = classification_values(p_clamping, p_chain, d, d_base, d_elbow)
    if isinstance(chain, bool) or not isinstance(chain, Integral) or chain not in (0, 1, 2):
        raise MessageError("chain", f"chain must be 0, 1 or 2, got {chain!r}")
    if msg is None:
        msg = Classification()
    _write_header(msg.header, stamp_ns, FRAME_WORLD)
    clamping = bool(clamping)
    msg.contact = Classification.CLAMPING if clamping else Classification.COLLISION
    msg.chain = int(chain) + 1 if clamping else Classification.CHAIN_NONE
    msg.p_clamping = values[0]
    msg.p_chain, msg.d, msg.d_base, msg.d_elbow = (
        values[1:4],
        values[4:7],
        values[7:10],
        values[10:13],
    )
    return msg


def classification_from_msg(
    msg: Classification,
) -> tuple[int, bool, float, int, tuple[float, float, float]]:
    """``(stamp_ns, clamping, p_clamping, chain 0-2, p_chain)`` of a classification.

    ``chain`` is the clamped chain, or for a collision FNN 2's most probable chain (the
    argmax of ``p_chain``, as the classifier computes it). Rejects an unknown ``contact``, a
    chain that does not fit it and probabilities outside [0, 1].
    """
    stamp_ns = _read_stamp(msg)
    p = _probabilities(msg.p_clamping, msg.p_chain, "p")
    contact, chain = msg.contact, msg.chain
    if contact == Classification.CLAMPING:
        if chain not in (1, 2, 3):
            raise MessageError("chain", f"a clamping needs chain 1..3, got {chain}")
        index = int(chain) - 1
    elif contact == Classification.COLLISION:
        if chain != Classification.CHAIN_NONE:
            raise MessageError(
                "chain", f"a collision has chain {Classification.CHAIN_NONE}, got {chain}"
            )
        index = int(np.argmax(p[1:]))
    else:
        raise MessageError("contact", f"{contact} is neither COLLISION (0) nor CLAMPING (1)")
    return stamp_ns, contact == Classification.CLAMPING, p[0], index, (p[1], p[2], p[3])


def distances_from_msg(msg: Classification) -> tuple[Vec, Vec, Vec]:
    """``(d, d_base, d_elbow)`` [m], each (3,): the line of action's distances per chain."""
    return _fixed3(msg.d, "d"), _fixed3(msg.d_base, "d_base"), _fixed3(msg.d_elbow, "d_elbow")


# ------------------------------------------------------------------ planner events
EVENT_KINDS: dict[str, int] = {
    kind: getattr(PlannerEvent, kind.upper())
    for kind in (
        "detection",
        "reaction_start",
        "opening_added",
        "opening_ineffective",
        "escalation",
        "zero_g",
        "released",
        "resumed",
        "degraded",
        "hold_moved",
        "line_refined",
    )
}
"""The planner's event kinds (``prr_reaction.planner.Event.kind``) -> ``PlannerEvent.kind``."""
_KIND_NAMES = {value: kind for kind, value in EVENT_KINDS.items()}


class EventData(NamedTuple):
    """A planner event as read from a ``PlannerEvent``; chain 0-based, None where unset."""

    stamp_ns: int
    kind: str
    detail: str = ""
    target: Vec | None = None
    wrench: Vec | None = None
    ratio: float = 0.0
    chain: int | None = None
    opening: float = 0.0
    step: int = 0
    waypoints: int = 0


def event_to_msg(
    stamp_ns: int,
    kind: str,
    detail: str = "",
    *,
    target: ArrayLike | None = None,
    wrench: ArrayLike | None = None,
    ratio: float = 0.0,
    chain: int | None = None,
    opening: float = 0.0,
    step: int = 0,
    waypoints: int = 0,
) -> PlannerEvent:
    """The ``PlannerEvent`` of sample ``stamp_ns`` [ns].

    ``kind`` one of ``EVENT_KINDS``; ``target = (x [m], y [m], phi [rad])`` in world;
    ``wrench = (f_x [N], f_y [N], m_z [N m])`` in platform_aligned with its detection
    ``ratio`` [-]; ``chain`` 0-based (0..2) or None; ``opening`` [rad]; ``step`` and
    ``waypoints`` counts.
    """
    if kind not in EVENT_KINDS:
        raise MessageError("kind", f"unknown planner event {kind!r} (known: {list(EVENT_KINDS)})")
    if chain is not None and chain not in (0, 1, 2):
        raise MessageError("chain", f"chain must be 0, 1, 2 or None, got {chain!r}")
    msg = PlannerEvent()
    _write_header(msg.header, stamp_ns, FRAME_WORLD)
    msg.kind = EVENT_KINDS[kind]
    msg.detail = str(detail)
    if target is not None:
        msg.has_target, msg.target = True, _vector(target, 3, "target")
    if wrench is not None:
        msg.has_wrench, msg.wrench = True, _vector(wrench, 3, "wrench")
    msg.ratio, msg.opening = _vector((ratio, opening), 2, "ratio, opening")
    msg.chain = 0 if chain is None else int(chain) + 1
    msg.step, msg.waypoints = int(step), int(waypoints)
    return msg


def event_from_msg(msg: PlannerEvent) -> EventData:
    """The ``EventData`` of a planner event; MessageError for an unknown kind or chain."""
    stamp_ns = _read_stamp(msg)
    kind = _KIND_NAMES.get(msg.kind)
    if kind is None:
        raise MessageError("kind", f"{msg.kind} is not a planner event kind")
    if msg.chain not in (0, 1, 2, 3):
        raise MessageError("chain", f"{msg.chain} is not 0 (none) or 1..3")
    return EventData(
        stamp_ns,
        kind,
        msg.detail,
        _fixed3(msg.target, "target") if msg.has_target else None,
        _fixed3(msg.wrench, "wrench") if msg.has_wrench else None,
        float(msg.ratio),
        int(msg.chain) - 1 if msg.chain else None,
        float(msg.opening),
        int(msg.step),
        int(msg.waypoints),
    )


# ------------------------------------------------------------------ contact metrics
METRIC_TIMES = ("start", "detection", "reaction_start", "end", "peak_time")
"""The times [s] of a ``ContactMetrics``; None (NaN on the wire) where it did not happen."""


def _finite_or_nan(value, field: str) -> float:
    if value is None:
        return math.nan
    try:
        t = float(value)
    except (TypeError, ValueError) as exc:
        raise MessageError(field, f"not a number ({exc})") from None
    if not isfinite(t):
        raise MessageError(field, f"{t} is not finite (None for 'did not happen')")
    return t


def metrics_to_msg(
    *,
    index: int,
    start: float,
    end: float | None,
    detection: float | None,
    reaction_start: float | None,
    peak_force: float,
    peak_time: float,
    body_region: str,
    iso_transient_limit: float,
    below_iso: bool,
    **_derived,
) -> ContactMetrics:
    """The ``ContactMetrics`` of one contact from ``prr_fts.fts.ContactMetrics.as_dict()``
    (further derived keys are ignored). Times [s], forces [N]; header stamp = ``start``,
    frame ``FRAME_FTS``; ``released`` is ``end is not None``."""
    times = {
        k: _finite_or_nan(v, k)
        for k, v in zip(
            METRIC_TIMES, (start, detection, reaction_start, end, peak_time), strict=True
        )
    }
    if math.isnan(times["start"]):
        raise MessageError("start", "a contact has a start")
    msg = ContactMetrics()
    _write_header(msg.header, round(times["start"] * 1e9), FRAME_FTS)
    msg.index = int(index)
    for k, v in times.items():
        setattr(msg, k, v)
    msg.peak_force = _finite_or_nan(peak_force, "peak_force")
    msg.body_region = str(body_region)
    msg.iso_transient_limit = float(iso_transient_limit)
    msg.below_iso = bool(below_iso)
    msg.released = end is not None
    return msg


def metrics_from_msg(msg: ContactMetrics) -> dict:
    """The fields of a ``ContactMetrics`` as a dict (``as_dict`` keys of
    ``prr_fts.fts.ContactMetrics`` plus ``released``); NaN times become None."""
    out: dict = {"index": int(msg.index)}
    for k in METRIC_TIMES:
        v = float(getattr(msg, k))
        out[k] = None if math.isnan(v) else v
    if out["start"] is None or out["peak_time"] is None:
        raise MessageError("start", "a contact has a start and a peak time")
    out.update(
        peak_force=float(msg.peak_force),
        body_region=msg.body_region,
        iso_transient_limit=float(msg.iso_transient_limit),
        below_iso=bool(msg.below_iso),
        released=bool(msg.released),
    )
    return out
