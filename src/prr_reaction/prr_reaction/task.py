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

from prr_reaction.trajectory import DEFAULT_ANGULAR_SPEED_DEG, Limits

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
