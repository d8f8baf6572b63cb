"""Scenarios as data: start pose, task, contact partner, realism and reaction settings.

A scenario YAML (see ``scenarios/*.yaml`` in this package) has the keys::

    name: platform_collision
    start_pose: [x, y, x_r_deg]          # m, m, deg
    task: {speed: 0.25, waypoints: [[x, y, x_r_deg], ...]}
    contact: {type: obstacle|clamp|none, ...}   # see Obstacle / ClampObject
    realism: {quantization: true, ...}          # overrides of prr_sim.realism.Realism
    reaction: {...}                             # read by the reactive planner
    duration: 2.0                               # s of simulated time

Unknown keys are an error in every section (the ``reaction`` block is parsed by
``prr_reaction.planner.reaction_from_dict``), so a typo never silently falls back to a
default. The start pose, every waypoint and the path the task trajectory follows between
them (``prr_reaction.trajectory``, sampled every :data:`PATH_STEP` m and
:data:`PATH_TURN` rad) must lie inside the experiment workspace of the robot: translation
and rotation, active joint limits, singularity margins and link distance
(:meth:`prr_model.kinematics.Kinematics.inverse`). A scenario that breaks any of them is
refused with the waypoint or the point of the path and the limit named.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from pathlib import Path

import numpy as np
import yaml

from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.task import (
    DEFAULT_ACCELERATION,
    DEFAULT_ANGULAR_SPEED_DEG,
    DEFAULT_JERK,
    DEFAULT_SPEED,
    Task,
    path_problem,
    pose_problem,
    shown,
    task_from_values,
)
from prr_sim.contact import ClampObject, Obstacle
from prr_sim.realism import Realism

_TOP_KEYS = {
    "name",
    "description",
    "start_pose",
    "task",
    "contact",
    "realism",
    "reaction",
    "duration",
    "seed",
}
_TASK_KEYS = {"speed", "waypoints", "angular_speed_deg", "acceleration", "jerk"}


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names the file and the key."""


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A loaded, validated scenario."""

    name: str
    start_pose: np.ndarray
    task: Task
    partner: Obstacle | ClampObject | None
    realism: Realism
    reaction: dict
    duration: float
    source: str = ""


def scenario_dir() -> Path:
    """Directory of the shipped scenarios (installed share dir or source tree)."""
    here = Path(__file__).resolve().parent
    candidates = [here.parent / "scenarios"]
    candidates += [p / "share" / "prr_sim" / "scenarios" for p in here.parents]
    for c in candidates:
        if c.is_dir():
            return c
    raise FileNotFoundError("prr_sim scenarios directory not found")


def resolve(name_or_path: str | os.PathLike) -> Path:
    """A scenario path from a file path or the name of a shipped scenario."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        return p
    shipped = scenario_dir() / f"{p.stem}.yaml"
    if shipped.is_file():
        return shipped
    raise ScenarioError(
        f"scenario '{name_or_path}' not found (no such file, no shipped scenario {p.stem})"
    )


def _pose(v, where: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ScenarioError(f"{where}: expected [x m, y m, x_r deg], got {v!r}")
    return np.array([a[0], a[1], np.deg2rad(a[2])])


def _positive(raw: dict, key: str, default: float, where: str, prefix: str = "") -> float:
    """``raw[key]`` (or the default) as a finite positive float; ScenarioError naming it."""
    try:
        v = float(raw.get(key, default))
    except (TypeError, ValueError):
        raise ScenarioError(
            f"{where}: {prefix}{key} must be a number, got {raw.get(key)!r}"
        ) from None
    if not (math.isfinite(v) and v > 0):
        raise ScenarioError(f"{where}: {prefix}{key} must be positive and finite, got {v}")
    return v


@functools.lru_cache(maxsize=1)
def _kinematics() -> Kinematics:
    """Kinematics of the installed robot parameter file, the one the plant is built from."""
    return Kinematics(load_params())


def _reachable(x: np.ndarray, where: str) -> None:
    """ScenarioError unless the plant can be reset to pose ``x`` (workspace, singularities)."""
    problem = pose_problem(_kinematics(), x)
    if problem is not None:
        raise ScenarioError(f"{where} {shown(x)} is outside the workspace: {problem}")


def reaction_problem(raw: dict) -> str | None:
    """Why the ``reaction`` mapping is refused by ``reaction_from_dict``, or None."""
    from prr_reaction.planner import reaction_from_dict

    try:
        reaction_from_dict(raw)
    except (TypeError, ValueError) as exc:
        msg = str(exc)
        return msg if msg.startswith("reaction") else f"reaction: {msg}"
    return None


@functools.lru_cache(maxsize=32)
def _installed_path_problem(start: tuple, waypoints: tuple, limits: tuple) -> str | None:
    """:func:`path_problem` on the installed robot, memoised: the nodes of one container
    load the same scenario each."""
    wps = np.array(waypoints, dtype=float).reshape(-1, 3)
    task = Task(wps, *limits)
    return path_problem(_kinematics(), np.array(start, dtype=float), task)


def check_scenario(s: Scenario, where: str = "") -> None:
    """Raise :class:`ScenarioError` unless the reaction block parses and the start pose,
    the waypoints and the path between them are inside the workspace. For scenarios built
    in code (experiments, data sets), the checks :func:`load_scenario` makes."""
    prefix = f"{where or s.source or s.name}: "
    _reachable(s.start_pose, prefix + "start_pose")
    problem = reaction_problem(s.reaction)
    if problem is None:
        t = s.task
        problem = _installed_path_problem(
            tuple(map(float, s.start_pose)),
            tuple(tuple(map(float, w)) for w in t.waypoints),
            (t.speed, t.angular_speed, t.acceleration, t.jerk),
        )
    if problem is not None:
        raise ScenarioError(prefix + problem)


def _section(raw: dict, key: str, where: str, default: dict) -> dict:
    """The mapping ``raw[key]`` (``default`` if absent or empty); ScenarioError otherwise."""
    v = raw.get(key) or default
    if not isinstance(v, dict):
        raise ScenarioError(f"{where}: {key} must be a mapping, got {v!r}")
    return v


def _kwargs(cls, raw: dict, where: str, drop=("type",)) -> dict:
    fields = {f.name for f in dataclasses.fields(cls)}
    out = {}
    for k, v in raw.items():
        if k in drop:
            continue
        if k not in fields:
            raise ScenarioError(f"{where}: unknown key '{k}' (known: {sorted(fields)})")
        out[k] = tuple(v) if isinstance(v, list) else v
    return out


def load_scenario(name_or_path: str | os.PathLike) -> Scenario:
    """Load and validate a scenario; raises :class:`ScenarioError` naming what is wrong."""
    path = resolve(name_or_path)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path}: not valid YAML: {exc}") from exc
    where = f"scenario {path}"
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}: expected a mapping of sections, got {raw!r}")
    unknown = set(raw) - _TOP_KEYS
    if unknown:
        raise ScenarioError(f"{where}: unknown keys {sorted(unknown)} (known: {sorted(_TOP_KEYS)})")
    start = _pose(raw.get("start_pose", [0, 0, 0]), f"{where}: start_pose")
    t = _section(raw, "task", where, {})
    for k in t:
        if k not in _TASK_KEYS:
            raise ScenarioError(f"{where}: task: unknown key '{k}' (known: {sorted(_TASK_KEYS)})")
    try:
        task = task_from_values(
            t.get("waypoints", []),
            speed=t.get("speed", DEFAULT_SPEED),
            angular_speed_deg=t.get("angular_speed_deg", DEFAULT_ANGULAR_SPEED_DEG),
            acceleration=t.get("acceleration", DEFAULT_ACCELERATION),
            jerk=t.get("jerk", DEFAULT_JERK),
            where=f"{where}: task",
        )
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
    c = _section(raw, "contact", where, {"type": "none"})
    kind = c.get("type", "none")
    try:
        if kind == "none":
            extra = sorted(set(c) - {"type"})
            if extra:
                raise ScenarioError(f"{where}: contact: unknown keys {extra} for type none")
            partner = None
        elif kind == "obstacle":
            partner = Obstacle(**_kwargs(Obstacle, c, f"{where}: contact"))
        elif kind == "clamp":
            kw = _kwargs(ClampObject, c, f"{where}: contact")
            kw["chain"] = int(kw.get("chain", 1)) - 1  # YAML counts chains from 1
            partner = ClampObject(**kw)
        else:
            raise ScenarioError(
                f"{where}: contact.type must be none, obstacle or clamp, got {kind!r}"
            )
        realism = Realism(
            **_kwargs(Realism, _section(raw, "realism", where, {}), f"{where}: realism")
        )
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise ScenarioError(f"{where}: {exc}") from exc
    if "seed" in raw:
        realism = dataclasses.replace(realism, seed=int(raw["seed"]))
    duration = _positive(raw, "duration", 2.0, where)
    scenario = Scenario(
        name=str(raw.get("name", path.stem)),
        start_pose=start,
        task=task,
        partner=partner,
        realism=realism,
        reaction=dict(_section(raw, "reaction", where, {})),
        duration=duration,
        source=str(path),
    )
    check_scenario(scenario, where)
    return scenario


def scenario_to_dict(s: Scenario) -> dict:
    """The YAML mapping of a scenario (inverse of :func:`load_scenario`)."""

    def pose(x):
        return [float(x[0]), float(x[1]), float(np.rad2deg(x[2]))]

    if s.partner is None:
        contact: dict = {"type": "none"}
    else:
        contact = {
            k: ([_plain(a) for a in v] if isinstance(v, tuple | list) else _plain(v))
            for k, v in dataclasses.asdict(s.partner).items()
        }
        if isinstance(s.partner, Obstacle):
            contact = {"type": "obstacle", **contact}
        else:
            contact = {"type": "clamp", **contact, "chain": s.partner.chain + 1}
    return {
        "name": s.name,
        "start_pose": pose(s.start_pose),
        "task": {
            "speed": float(s.task.speed),
            "waypoints": [pose(w) for w in s.task.waypoints],
            "angular_speed_deg": float(np.rad2deg(s.task.angular_speed)),
            "acceleration": float(s.task.acceleration),
            "jerk": float(s.task.jerk),
        },
        "contact": contact,
        "realism": dataclasses.asdict(s.realism),
        "reaction": dict(s.reaction),
        "duration": float(s.duration),
    }


def _plain(v):
    """A YAML-safe Python scalar from a numpy one."""
    return v.item() if isinstance(v, np.generic) else v


def save_scenario(s: Scenario, path: str | os.PathLike) -> Path:
    """Write a scenario as YAML that :func:`load_scenario` reads back."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(yaml.safe_dump(scenario_to_dict(s), sort_keys=False), encoding="utf-8")
    return p
