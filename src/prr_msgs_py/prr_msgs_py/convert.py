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

Desired trajectory (``trajectory_to_msg``; decoded by ``setpoint_from_msg``, or in parts by
``trajectory_from_msg`` and ``impedance_from_msg``): one ``MultiDOFJointTrajectory`` point, the
setpoint at the header stamp, so that the controller receives all of it atomically. Entry 0
(``joint_names[0] = "platform"``) is the platform's ``x``, ``xd``, ``xdd`` in ``transforms[0]``,
``velocities[0]``, ``accelerations[0]``. The optional entry 1 (``joint_names[1] = "impedance"``)
is the impedance controller's command ``(mode, stiffness, damping_ratio)`` for the same sample:

- ``transforms[1].translation = (k_x [N/m], k_y [N/m], k_r [N m/rad])`` (stiffness),
  ``transforms[1].rotation`` the identity;
- ``velocities[1].linear = (D_xi_x, D_xi_y, D_xi_r)`` (damping ratios [-]),
  ``velocities[1].angular = (0, 0, mode)``, the mode as a float holding one of
  ``CONTROLLER_MODES``;
- ``accelerations[1]`` all zero.

Only shape and finiteness of stiffness and damping ratio are checked here; which values it
accepts is the controller's decision.
"""

import math
from array import array
from collections.abc import Sequence
from functools import lru_cache
from math import isfinite
from numbers import Integral, Real

import numpy as np
from geometry_msgs.msg import (
    Point,
    PoseStamped,
    Quaternion,
    Transform,
    Twist,
    TwistStamped,
    Vector3,
    WrenchStamped,
)
from numpy.typing import ArrayLike, NDArray
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from prr_msgs_py.names import (
    ACTIVE_JOINT_NAMES,
    CONTROLLER_MODES,
    FRAME_FTS,
    FRAME_PLATFORM_ALIGNED,
    FRAME_WORLD,
    IMPEDANCE_JOINT_NAME,
    JOINT_NAMES,
    PLATFORM_JOINT_NAME,
)
from prr_msgs_py.stamps import ns_to_stamp, stamp_to_ns

PLANAR_TOL = 1e-9
UNIT_QUATERNION_TOL = 1e-6

Vec = NDArray[np.float64]
Impedance = tuple[int, Vec, Vec]
"""``(mode, stiffness (3,) [N/m, N/m, N m/rad], damping_ratio (3,) [-])``."""

_JOINT_NAMES_LIST = list(JOINT_NAMES)
_ACTIVE_JOINT_NAMES_LIST = list(ACTIVE_JOINT_NAMES)
_TRAJECTORY_JOINT_NAMES = [PLATFORM_JOINT_NAME]
_SETPOINT_JOINT_NAMES = [PLATFORM_JOINT_NAME, IMPEDANCE_JOINT_NAME]
_STIFFNESS_LABELS = ("k_x", "k_y", "k_r")
_DAMPING_LABELS = ("D_xi_x", "D_xi_y", "D_xi_r")
_MODE_LABELS = ("reserved, 0", "reserved, 0", "controller mode")
_MODE_OF_WIRE = {float(mode): mode for mode in CONTROLLER_MODES}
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
    if abs(pz) > PLANAR_TOL:
        raise MessageError(f"{t_field}.z", f"{pz} is not 0: the pose is not planar")
    qx, qy, qz, qw = _xyzw(rotation, r_field)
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
    wrench = msg.wrench
    fx, fy, _ = _xyz(wrench.force, "wrench.force")
    _, _, mz = _xyz(wrench.torque, "wrench.torque")
    return stamp_ns, np.array((fx, fy, mz))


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


def _items(point: MultiDOFJointTrajectoryPoint, attr: str, cls: type, n: int) -> list:
    """Return ``point.<attr>`` as ``n`` instances of ``cls``, reusing the existing ones."""
    items = getattr(point, attr)
    if len(items) == n and all(isinstance(item, cls) for item in items):
        return items
    fresh = [item if isinstance(item, cls) else cls() for item in items[:n]]
    fresh.extend(cls() for _ in range(n - len(fresh)))
    setattr(point, attr, fresh)
    return getattr(point, attr)


def _only(items, field: str, what: str):
    if len(items) != 1:
        raise MessageError(field, f"expected exactly one {what}, got {len(items)}")
    return items[0]


def _per_joint(items, n: int, field: str) -> None:
    if len(items) != n:
        raise MessageError(field, f"expected {n} (one per joint name), got {len(items)}")


def _impedance_values(impedance) -> tuple[float, list[float], list[float]]:
    """Validate ``(mode, stiffness, damping_ratio)``; return the mode as its float wire value."""
    try:
        mode, stiffness, damping_ratio = impedance
    except (TypeError, ValueError):
        hint = (
            "; pass the message to reuse as msg=..."
            if isinstance(impedance, MultiDOFJointTrajectory)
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
    return float(mode), k, zeta


def trajectory_to_msg(
    stamp_ns: int,
    x: ArrayLike,
    xd: ArrayLike,
    xdd: ArrayLike,
    impedance: tuple[int, ArrayLike, ArrayLike] | None = None,
    msg: MultiDOFJointTrajectory | None = None,
) -> MultiDOFJointTrajectory:
    """Return the one-point desired trajectory of the platform in ``FRAME_WORLD``.

    ``x = (x [m], y [m], yaw [rad])`` goes to ``transforms[0]`` (translation z = 0, rotation
    about z), ``xd = (v_x [m/s], v_y [m/s], w_z [rad/s])`` to ``velocities[0]`` and
    ``xdd = (a_x [m/s^2], a_y [m/s^2], alpha_z [rad/s^2])`` to ``accelerations[0]``.
    ``time_from_start`` is 0: the point is the desired state at ``stamp_ns`` [ns].

    Without ``impedance``, ``joint_names = ["platform"]`` and the point has one transform,
    velocity and acceleration. With ``impedance = (mode, stiffness, damping_ratio)`` (``mode``
    an int in ``CONTROLLER_MODES``, ``stiffness = (k_x [N/m], k_y [N/m], k_r [N m/rad])``,
    ``damping_ratio = (D_xi_x, D_xi_y, D_xi_r)`` [-], both finite, any sign),
    ``joint_names = ["platform", "impedance"]`` and entry 1 carries the impedance as described
    in the module docstring. ``msg`` is refilled in either shape; pass it by keyword.
    """
    px, py, yaw = _vector(x, 3, "x")
    vx, vy, wz = _vector(xd, 3, "xd")
    ax, ay, alpha = _vector(xdd, 3, "xdd")
    if impedance is None:
        names = _TRAJECTORY_JOINT_NAMES
    else:
        mode, (kx, ky, kr), (zx, zy, zr) = _impedance_values(impedance)
        names = _SETPOINT_JOINT_NAMES
    n = len(names)
    if msg is None:
        msg = MultiDOFJointTrajectory()
    _write_header(msg.header, stamp_ns, FRAME_WORLD)
    if msg.joint_names != names:
        msg.joint_names = list(names)
    points = msg.points
    if len(points) == 1 and isinstance(points[0], MultiDOFJointTrajectoryPoint):
        point = points[0]
    else:
        point = MultiDOFJointTrajectoryPoint()
        msg.points = [point]
    transforms = _items(point, "transforms", Transform, n)
    velocities = _items(point, "velocities", Twist, n)
    accelerations = _items(point, "accelerations", Twist, n)
    transform = transforms[0]
    _write_planar_pose(transform.translation, transform.rotation, px, py, yaw)
    _write_planar_twist(velocities[0], vx, vy, wz)
    _write_planar_twist(accelerations[0], ax, ay, alpha)
    if impedance is not None:
        transform = transforms[1]
        _set_xyz(transform.translation, kx, ky, kr)
        rotation = transform.rotation
        rotation.x = 0.0
        rotation.y = 0.0
        rotation.z = 0.0
        rotation.w = 1.0
        velocity = velocities[1]
        _set_xyz(velocity.linear, zx, zy, zr)
        _set_xyz(velocity.angular, 0.0, 0.0, mode)
        acceleration = accelerations[1]
        _set_xyz(acceleration.linear, 0.0, 0.0, 0.0)
        _set_xyz(acceleration.angular, 0.0, 0.0, 0.0)
    time_from_start = point.time_from_start
    time_from_start.sec = 0
    time_from_start.nanosec = 0
    return msg


def setpoint_values(
    x: ArrayLike, xd: ArrayLike, xdd: ArrayLike, impedance: tuple[int, ArrayLike, ArrayLike]
) -> tuple[float, ...]:
    """The 38 numbers of ``trajectory_to_msg(stamp, x, xd, xdd, impedance)`` in message order.

    Validated as there: transforms[0], transforms[1], velocities[0], velocities[1],
    accelerations[0], accelerations[1] (units and layout in the module docstring).
    """
    px, py, yaw = _vector(x, 3, "x")
    vx, vy, wz = _vector(xd, 3, "xd")
    ax, ay, alpha = _vector(xdd, 3, "xdd")
    mode, (kx, ky, kr), (zx, zy, zr) = _impedance_values(impedance)
    return (
        *planar_pose_values(px, py, yaw),
        *(kx, ky, kr, 0.0, 0.0, 0.0, 1.0),
        *planar_twist_values(vx, vy, wz),
        *(zx, zy, zr, 0.0, 0.0, mode),
        *planar_twist_values(ax, ay, alpha),
        *(0.0,) * 6,
    )


def _labelled_xyz(v: Vector3, field: str, labels: Sequence[str]) -> tuple[float, float, float]:
    try:
        return _xyz(v, field)
    except MessageError as err:
        axis = err.field.rpartition(".")[2]
        if axis not in _XYZ:
            raise
        raise MessageError(err.field, f"{err.problem} ({labels[_XYZ.index(axis)]})") from None


def _require_zero(values: tuple[float, ...], names: tuple[str, ...], field: str) -> None:
    for name, value in zip(names, values, strict=True):
        if value != 0.0:
            raise MessageError(f"{field}.{name}", f"{value} is not 0 in the impedance entry")


def _read_impedance(transform: Transform, velocity: Twist, acceleration: Twist) -> Impedance:
    k = _labelled_xyz(
        transform.translation, "points[0].transforms[1].translation", _STIFFNESS_LABELS
    )
    field = "points[0].transforms[1].rotation"
    rotation = _xyzw(transform.rotation, field)
    if rotation != (0.0, 0.0, 0.0, 1.0):
        raise MessageError(field, f"expected the identity (0, 0, 0, 1), got {rotation}")
    zeta = _labelled_xyz(velocity.linear, "points[0].velocities[1].linear", _DAMPING_LABELS)
    field = "points[0].velocities[1].angular"
    wx, wy, wire_mode = _labelled_xyz(velocity.angular, field, _MODE_LABELS)
    _require_zero((wx, wy), ("x", "y"), field)
    mode = _MODE_OF_WIRE.get(wire_mode)
    if mode is None:
        raise MessageError(f"{field}.z", f"{wire_mode} is not a controller mode ({_MODES_TEXT})")
    field = "points[0].accelerations[1]"
    _require_zero(_xyz(acceleration.linear, f"{field}.linear"), _XYZ, f"{field}.linear")
    _require_zero(_xyz(acceleration.angular, f"{field}.angular"), _XYZ, f"{field}.angular")
    return mode, np.array(k), np.array(zeta)


def setpoint_from_msg(
    msg: MultiDOFJointTrajectory, frame_id: str | None = None
) -> tuple[int, Vec, Vec, Vec, Impedance | None]:
    """Return ``(stamp_ns, x, xd, xdd, impedance)`` of a desired-trajectory message.

    ``impedance`` is ``(mode, stiffness (3,), damping_ratio (3,))`` (``mode`` an int in
    ``CONTROLLER_MODES``) or None for the one-joint message; the rest as in
    ``trajectory_from_msg``. Validates the whole message in one pass:
    ``joint_names`` must be ``["platform"]`` or ``["platform", "impedance"]``, exactly one point
    with one transform, velocity and acceleration per joint name, ``time_from_start`` 0, finite
    and planar platform values, and an impedance entry laid out as in the module docstring (mode
    exactly one of the integer wire values, identity rotation, zero accelerations). If
    ``frame_id`` is given, ``header.frame_id`` must equal it.
    """
    names = list(msg.joint_names)
    if names == _TRAJECTORY_JOINT_NAMES:
        n = 1
    elif names == _SETPOINT_JOINT_NAMES:
        n = 2
    else:
        raise MessageError(
            "joint_names",
            f"expected {_TRAJECTORY_JOINT_NAMES} or {_SETPOINT_JOINT_NAMES}, got {names}",
        )
    stamp_ns = _read_stamp(msg, frame_id)
    point = _only(msg.points, "points", "point")
    transforms = point.transforms
    velocities = point.velocities
    accelerations = point.accelerations
    _per_joint(transforms, n, "points[0].transforms")
    _per_joint(velocities, n, "points[0].velocities")
    _per_joint(accelerations, n, "points[0].accelerations")
    t = point.time_from_start
    if t.sec != 0 or t.nanosec != 0:
        raise MessageError(
            "points[0].time_from_start",
            f"must be 0 (the point is the state at header.stamp), got {t.sec} s {t.nanosec} ns",
        )
    transform = transforms[0]
    x = _read_planar_pose(
        transform.translation,
        transform.rotation,
        "points[0].transforms[0].translation",
        "points[0].transforms[0].rotation",
    )
    xd = _read_planar_twist(velocities[0], "points[0].velocities[0]")
    xdd = _read_planar_twist(accelerations[0], "points[0].accelerations[0]")
    if n == 1:
        return stamp_ns, x, xd, xdd, None
    return stamp_ns, x, xd, xdd, _read_impedance(transforms[1], velocities[1], accelerations[1])


def trajectory_from_msg(
    msg: MultiDOFJointTrajectory, frame_id: str | None = None
) -> tuple[int, Vec, Vec, Vec]:
    """Return ``(stamp_ns, x, xd, xdd)`` of a one-point platform trajectory.

    Units as in ``trajectory_to_msg``; yaw in [-pi, pi]. Accepts both shapes and validates the
    whole message, the impedance entry included, exactly as ``setpoint_from_msg`` does (see
    there for the requirements); the impedance is discarded.
    """
    return setpoint_from_msg(msg, frame_id)[:4]


def impedance_from_msg(msg: MultiDOFJointTrajectory) -> Impedance | None:
    """Return the impedance command ``(mode, stiffness (3,), damping_ratio (3,))`` or None.

    None for the one-joint message (``joint_names = ["platform"]``). ``mode`` is an int in
    ``CONTROLLER_MODES``, ``stiffness = (k_x [N/m], k_y [N/m], k_r [N m/rad])``,
    ``damping_ratio = (D_xi_x, D_xi_y, D_xi_r)`` [-]. Validates the whole message as
    ``setpoint_from_msg`` does.
    """
    return setpoint_from_msg(msg)[4]
