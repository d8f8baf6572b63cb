"""The planner's task: a start pose, waypoints and the trajectory limits between them.

The reactive planner takes its task from its own parameters (``start_pose``, ``waypoints``,
``speed``, ``angular_speed_deg``, ``acceleration``, ``jerk``) and its reaction from its
reaction parameters. A simulation scenario holds a task and a reaction too;
:func:`planner_parameters` turns them into those parameters, which is how bring-up starts
the planner for a scenario. Poses are (x m, y m, x_r) in the world frame, x_r in rad here
and in degrees in parameters and files.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from prr_model.kinematics import Kinematics, WorkspaceError
from prr_reaction.trajectory import DEFAULT_ANGULAR_SPEED_DEG, Limits, Segment, task_limits

DEFAULT_SPEED = Limits.speed
"""Translational speed of the task (m/s) when none is given: the trajectory's default."""
DEFAULT_ACCELERATION = Limits.acceleration
"""Acceleration limit of the task (m/s^2) when none is given."""
DEFAULT_JERK = Limits.jerk
"""Jerk limit of the task (m/s^3) when none is given."""
MAX_SPEED = 2.0
"""Largest task speed accepted (m/s)."""


@dataclasses.dataclass(frozen=True)
class Task:
    """Task trajectory: waypoints (n, 3) in (m, m, rad), translational speed (m/s)."""

    waypoints: np.ndarray
    speed: float = DEFAULT_SPEED
    angular_speed: float = Limits.angular_speed  # rad/s
    acceleration: float = DEFAULT_ACCELERATION  # m/s^2
    jerk: float = DEFAULT_JERK  # m/s^3


def pose_from_deg(v, where: str) -> np.ndarray:
    """``[x m, y m, x_r deg]`` as (m, m, rad); ValueError naming ``where`` otherwise."""
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{where}: expected [x m, y m, x_r deg], got {v!r}")
    return np.array([a[0], a[1], math.radians(a[2])])


def pose_to_deg(x) -> list[float]:
    """A pose (m, m, rad) as ``[x m, y m, x_r deg]``."""
    return [float(x[0]), float(x[1]), float(math.degrees(x[2]))]


def task_from_values(
    waypoints_deg,
    speed: float = DEFAULT_SPEED,
    angular_speed_deg: float = DEFAULT_ANGULAR_SPEED_DEG,
    acceleration: float = DEFAULT_ACCELERATION,
    jerk: float = DEFAULT_JERK,
    where: str = "task",
) -> Task:
    """A checked :class:`Task` from waypoints ``[[x, y, x_r deg], ...]`` (or flat, in
    threes) and limits in m/s, deg/s, m/s^2 and m/s^3; ValueError naming what is wrong."""
    flat = np.asarray(waypoints_deg, dtype=float).ravel()
    if flat.size % 3:
        raise ValueError(
            f"{where}.waypoints: {flat.size} numbers, expected [x m, y m, x_r deg] triples"
        )
    wps = [pose_from_deg(w, f"{where}.waypoints[{i}]") for i, w in enumerate(flat.reshape(-1, 3))]
    limits = {
        "angular_speed_deg": angular_speed_deg,
        "acceleration": acceleration,
        "jerk": jerk,
    }
    for key, v in {"speed": speed, **limits}.items():
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{where}.{key} must be a number, got {v!r}") from None
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{where}.{key} must be positive and finite, got {v}")
    if not float(speed) <= MAX_SPEED:
        raise ValueError(f"{where}.speed must be in (0, {MAX_SPEED:g}] m/s, got {speed}")
    return Task(
        waypoints=np.array(wps, dtype=float).reshape(-1, 3),
        speed=float(speed),
        angular_speed=math.radians(float(angular_speed_deg)),
        acceleration=float(acceleration),
        jerk=float(jerk),
    )


PATH_STEP = 0.001
"""Largest translation (m) between two checked points of the task path."""
PATH_TURN = math.radians(0.5)
"""Largest rotation (rad) between two checked points of the task path."""


def shown(x: np.ndarray) -> str:
    """A pose (m, m, rad) as ``(x, y, x_r deg)`` for messages."""
    return f"({x[0]:.3f}, {x[1]:.3f}, {math.degrees(x[2]):.1f} deg)"


def _violation(kin: Kinematics, x: np.ndarray, exc: WorkspaceError) -> str:
    """What pose ``x`` (m, m, rad) breaks, in the limit's own units, from ``exc``."""
    deg = math.degrees
    if exc.limit == "max_translation":
        return f"{exc.value:.3f} m from the workspace centre, limit {exc.bound:g} m"
    if exc.limit == "max_rotation":
        return f"turned {deg(exc.value):.1f} deg, limit +-{deg(exc.bound):.4g} deg"
    if exc.limit in ("active_min", "active_max"):
        qa = kin.inverse(x, check=False).qa
        chain = int(np.argmin(qa) if exc.limit == "active_min" else np.argmax(qa))
        return (
            f"active joint {chain + 1} reaches {deg(exc.value):.1f} deg, "
            f"limit {deg(exc.bound):.4g} deg"
        )
    if exc.limit == "type1_singularity":
        return (
            f"near a serial (type I) singularity: min |sin q_p| {exc.value:.3f}, "
            f"limit {exc.bound:g}"
        )
    if exc.limit == "type2_singularity":
        return (
            f"near a parallel (type II) singularity: |det N| {exc.value:.3f}, limit {exc.bound:g}"
        )
    if exc.limit == "self_collision":
        return f"links of two chains {exc.value:.3f} m apart, limit {exc.bound:g} m"
    return str(exc)


def pose_problem(kin: Kinematics, x: np.ndarray) -> str | None:
    """Why the plant cannot be at pose ``x`` (m, m, rad), or None when it can.

    The limits are those of :meth:`Kinematics.inverse` with ``check``: workspace radius and
    rotation, active joint limits, singularity margins and link distance.
    """
    try:
        kin.inverse(x, check=True)
    except WorkspaceError as exc:
        return _violation(kin, x, exc)
    return None


def path_problem(kin: Kinematics, start_pose: np.ndarray, task: Task) -> str | None:
    """The first pose of ``task`` from ``start_pose`` (m, m, rad) outside the workspace of
    ``kin``, described, or None.

    Checks every waypoint, then the path of each segment (start pose to waypoint 0, then
    waypoint i - 1 to waypoint i) as the task trajectory of ``prr_reaction.trajectory``
    follows it, sampled in time so that consecutive points are at most :data:`PATH_STEP`
    m and :data:`PATH_TURN` rad apart.
    """
    for i, w in enumerate(task.waypoints):
        problem = pose_problem(kin, w)
        if problem is not None:
            return f"task.waypoints[{i}] {shown(w)} is outside the workspace: {problem}"
    limits = task_limits(task)
    prev = np.asarray(start_pose, dtype=float)
    for i, w in enumerate(task.waypoints):
        try:
            seg = Segment(prev, w, limits)
        except ValueError as exc:
            return f"task: no trajectory to task.waypoints[{i}]: {exc}"
        for t, x in _path_points(seg, limits):
            problem = pose_problem(kin, x)
            if problem is not None:
                frm = "start_pose" if i == 0 else f"task.waypoints[{i - 1}]"
                along = float(np.linalg.norm(x[:2] - prev[:2]))
                return (
                    f"task: path from {frm} to task.waypoints[{i}], at {shown(x)} "
                    f"({along:.3f} m along it, t {t:.3f} s), is outside the workspace: {problem}"
                )
        prev = w
    return None


def _path_points(seg, limits) -> list[tuple[float, np.ndarray]]:
    """Poses (m, m, rad) of a trajectory segment, with their times (s), at most
    :data:`PATH_STEP` m and :data:`PATH_TURN` rad apart, both ends included.

    The segment is evaluated on a time grid on which no step can exceed a quarter of
    those bounds at the limits' speeds; of its points, those are kept that keep the
    kept ones within the bounds of each other.
    """
    dt = 0.25 * min(PATH_STEP / limits.speed, PATH_TURN / limits.angular_speed)
    times = np.linspace(0.0, seg.duration, max(2, math.ceil(seg.duration / dt) + 1))
    poses = [seg.at(float(t))[0] for t in times]
    kept = [(0.0, poses[0])]
    for k in range(1, len(poses)):
        last = kept[-1][1]
        x = poses[k] if k + 1 == len(poses) else poses[k + 1]
        if (
            k + 1 == len(poses)
            or np.linalg.norm(x[:2] - last[:2]) > PATH_STEP
            or abs(x[2] - last[2]) > PATH_TURN
        ):
            kept.append((float(times[k]), poses[k]))
    return kept


REACTION_DETECTION_PREFIX = "detection_"
"""Planner parameters of the ``reaction.detection`` block carry this prefix."""


def planner_parameters(start_pose, task: Task, reaction: dict | None = None) -> dict:
    """The reactive planner's parameters for a start pose (m, m, rad), a task and a
    reaction mapping (the ``reaction`` block of a scenario, as
    :func:`prr_reaction.planner.reaction_from_dict` reads it).

    Keys of the reaction block are the planner's parameter names; ``detection`` keys get
    :data:`REACTION_DETECTION_PREFIX`, and ``eps_g_factor`` becomes ``eps_g``.
    """
    params: dict = {
        "start_pose": pose_to_deg(start_pose),
        "waypoints": [v for w in task.waypoints for v in pose_to_deg(w)],
        "speed": float(task.speed),
        "angular_speed_deg": float(math.degrees(task.angular_speed)),
        "acceleration": float(task.acceleration),
        "jerk": float(task.jerk),
    }
    raw = dict(reaction or {})
    for k, v in (raw.pop("detection", None) or {}).items():
        params[REACTION_DETECTION_PREFIX + k] = _plain(v, k)
    factor = raw.pop("eps_g_factor", None)
    for k, v in raw.items():
        params[k] = _plain(v, k)
    if factor is not None:
        from prr_reaction.planner import ReactionConfig

        eps_r = params.get("eps_r", ReactionConfig.eps_r)
        params["eps_g"] = [float(factor) * float(e) for e in eps_r]
    return params


INTEGER_PARAMETERS = frozenset({"max_escalations"})
"""Reaction parameters of integer type; every other number is a double."""


def _plain(v, key: str = ""):
    """A parameter value of the declared type: numbers and lists of numbers are doubles
    (YAML writes 0 for 0.0), but for :data:`INTEGER_PARAMETERS`."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, list | tuple | np.ndarray):
        return [float(a) for a in v]
    if isinstance(v, bool) or not isinstance(v, int | float):
        return v
    return int(v) if key in INTEGER_PARAMETERS else float(v)
