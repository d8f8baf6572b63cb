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

Every value has its type and range: numbers are finite YAML numbers (a boolean is not a
number, an integer field takes no fraction), booleans are YAML booleans, vectors have their
length. Values the scenario hands to a node parameter (task limits, the reaction block, the
seed) take that parameter's range, so that a scenario the loader accepts starts everywhere;
no move of the task may take longer than :data:`MAX_MOVE_TIME`. The contact partner must be
clear, at the start pose, of every robot body it can touch (:func:`start_overlap`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import os
import re
from pathlib import Path
from typing import NamedTuple

import numpy as np
import yaml

from prr_fts.iso import ISO_BODY_REGIONS
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.planner_ranges import PLANNER_RANGES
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
from prr_sim.contact import (
    ROBOT_BODIES,
    ClampObject,
    Obstacle,
    RobotGeometry,
    clamp_contacts,
    obstacle_contacts,
)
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


class _Range(NamedTuple):
    """Accepted values of a number: [lo, hi] (``(lo, hi]`` with ``lo_open``) in ``unit``."""

    lo: float = -math.inf
    hi: float = math.inf
    unit: str = ""
    lo_open: bool = False

    def __contains__(self, v: float) -> bool:
        return (v > self.lo if self.lo_open else v >= self.lo) and v <= self.hi

    def wanted(self) -> str:
        """What a value must be, for messages: ``positive and finite, in (0, 0.5] m``."""
        if self.lo == -math.inf and self.hi == math.inf:
            return "a finite number"
        positive = self.lo > 0 or (self.lo == 0 and self.lo_open)
        return f"{'positive and finite' if positive else 'finite'}, in {self}"

    def __str__(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        return f"{'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}]{unit}"


_ANY = _Range()

# Values that become parameters of the planner node take the ranges it declares.
_TASK_UNITS = {
    "speed": "m/s",
    "angular_speed_deg": "deg/s",
    "acceleration": "m/s^2",
    "jerk": "m/s^3",
}
TASK_RANGES = {k: _Range(*PLANNER_RANGES[k], unit) for k, unit in _TASK_UNITS.items()}
MAX_MOVE_TIME = 600.0
"""Longest move (s) between two task poses. Ruckig plans no segment beyond about 7600 s, and
the path check samples every move at its speed."""
SEED_MAX = 2**31 - 1
"""Largest realism seed (the range of the plant node's ``seed`` parameter)."""
DURATION = _Range(0.0, 1e6, "s", lo_open=True)
"""Simulated time of a scenario (the plant node's ``duration`` parameter takes its top)."""

_N_M3 = "N, N, N m"
_REACTION_SHAPES = {  # key: (count of numbers, unit)
    "eps_r": (3, _N_M3),
    "eps_g": (3, _N_M3),
    "d_react": (1, "m"),
    "gamma_deg": (1, "deg"),
    "reaction_stiffness": (3, "N/m, N/m, N m/rad"),
    "release": (3, _N_M3),
    "dwell": (1, "s"),
    "escalation_time": (1, "s"),
    "min_opening_deg": (1, "deg"),
    "onset_lookback": (1, "s"),
    "max_lead": (1, "m"),
    "classify_delay": (1, "s"),
    "refine_delay": (1, "s"),
    "reaction_speed": (1, "m/s"),
    "reaction_acceleration": (1, "m/s^2"),
    "reaction_jerk": (1, "m/s^3"),
}
REACTION_RANGES: dict[str, tuple[int, _Range]] = {
    **{k: (n, _Range(*PLANNER_RANGES[k], unit)) for k, (n, unit) in _REACTION_SHAPES.items()},
    "eps_g_factor": (1, _Range(1.0, 1e4, lo_open=True)),
}
REACTION_INTEGERS = {"max_escalations": PLANNER_RANGES["max_escalations"]}
_DETECTION_SHAPES = {
    "wrench": (3, _N_M3),
    "joint": (3, "N m"),
    "speed_gain": (1, "1/(m/s)"),
    "accel_gain": (1, "1/(m/s^2)"),
    "accel_memory": (1, "s"),
    "friction_gain": (1, ""),
    "friction_width": (1, "rad/s"),
    "friction_memory": (1, "s"),
    "release_ratio": (1, ""),
}
DETECTION_RANGES: dict[str, tuple[int, _Range]] = {
    k: (n, _Range(*PLANNER_RANGES[f"detection_{k}"], unit))
    for k, (n, unit) in _DETECTION_SHAPES.items()
}
_REACTION_TEXT = {"strategy", "line_of_action"}
_DETECTION_TEXT = {"mode"}

# Stiffness and damping: the plant's 1 ms contact springs stay stable up to these.
PARTNER_RANGES = {
    "radius": _Range(0.0, 0.5, "m", lo_open=True),
    "stiffness": _Range(0.0, 1e6, "N/m", lo_open=True),
    "damping": _Range(0.0, 1e3, "N s/m"),
}
REALISM_RANGES = {
    "torque_noise": _Range(0.0, 10.0, "N m"),
    "friction_scale": _Range(0.0, 10.0),
    "cogging": _Range(0.0, 10.0, "N m"),
    "inertia_scale": _Range(0.1, 10.0),
}
COGGING_PERIODS = (1, 1000)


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


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)


def _number(v, where: str, limits: _Range = _ANY) -> float:
    """``v`` as a finite float within ``limits``; ScenarioError naming ``where``."""
    if not _is_number(v):
        raise ScenarioError(f"{where} must be a number, got {v!r}")
    try:
        f = float(v)
    except OverflowError:
        f = math.inf
    if not (math.isfinite(f) and f in limits):
        raise ScenarioError(f"{where} must be {limits.wanted()}, got {v!r}")
    return f


def _integer(v, where: str, lo: int, hi: int) -> int:
    """``v`` as an int in [lo, hi] (a YAML integer, not a bool or a float)."""
    if not isinstance(v, numbers.Integral) or isinstance(v, bool | np.bool_):
        raise ScenarioError(f"{where} must be an integer, got {v!r}")
    if not lo <= v <= hi:
        raise ScenarioError(f"{where} must be in [{lo}, {hi}], got {v!r}")
    return int(v)


def _boolean(v, where: str) -> bool:
    """``v`` as a bool (a YAML true or false)."""
    if not isinstance(v, bool | np.bool_):
        raise ScenarioError(f"{where} must be true or false, got {v!r}")
    return bool(v)


def _text(v, where: str) -> str:
    """``v`` as a str."""
    if not isinstance(v, str):
        hint = " (quote it in the YAML)" if isinstance(v, int | float) else ""
        raise ScenarioError(f"{where} must be a string{hint}, got {v!r}")
    return v


def _vector(v, n: int, where: str, limits: _Range = _ANY) -> tuple[float, ...]:
    """``v`` as ``n`` finite floats within ``limits``."""
    if not isinstance(v, list | tuple | np.ndarray) or getattr(v, "ndim", 1) != 1 or len(v) != n:
        unit = f" ({limits.unit})" if limits.unit else ""
        raise ScenarioError(f"{where} must be a list of {n} numbers{unit}, got {v!r}")
    return tuple(_number(a, f"{where}[{i}]", limits) for i, a in enumerate(v))


def _values(v, n: int, where: str, limits: _Range):
    """One number (``n`` 1) or a list of ``n``."""
    return _number(v, where, limits) if n == 1 else _vector(v, n, where, limits)


def _pose(v, where: str) -> np.ndarray:
    """``[x m, y m, x_r deg]`` as (m, m, rad)."""
    a = _vector(v, 3, where, _Range(unit="x m, y m, x_r deg"))
    return np.array([a[0], a[1], math.radians(a[2])])


def _waypoints(v, where: str) -> list[tuple[float, ...]]:
    """Task waypoints: a list of ``[x m, y m, x_r deg]`` (or of numbers, in threes)."""
    if v is None:
        return []
    if not isinstance(v, list | tuple):
        raise ScenarioError(f"{where} must be a list of [x m, y m, x_r deg], got {v!r}")
    if v and all(_is_number(a) for a in v):
        if len(v) % 3:
            raise ScenarioError(f"{where}: {len(v)} numbers, expected [x m, y m, x_r deg] triples")
        v = [v[i : i + 3] for i in range(0, len(v), 3)]
    unit = _Range(unit="x m, y m, x_r deg")
    return [_vector(w, 3, f"{where}[{i}]", unit) for i, w in enumerate(v)]


@functools.lru_cache(maxsize=1)
def _kinematics() -> Kinematics:
    """Kinematics of the installed robot parameter file, the one the plant is built from."""
    return Kinematics(load_params())


def _reachable(x: np.ndarray, where: str) -> None:
    """ScenarioError unless the plant can be reset to pose ``x`` (workspace, singularities)."""
    problem = pose_problem(_kinematics(), x)
    if problem is not None:
        raise ScenarioError(f"{where} {shown(x)} is outside the workspace: {problem}")


def _reaction_values(raw: dict, where: str) -> None:
    """ScenarioError unless every known value of a ``reaction`` mapping has the type and the
    range of its planner node parameter (unknown keys are ``reaction_from_dict``'s)."""
    for k, v in raw.items():
        key = f"{where}reaction.{k}"
        if k in REACTION_RANGES:
            n, limits = REACTION_RANGES[k]
            _values(v, n, key, limits)
        elif k in REACTION_INTEGERS:
            _integer(v, key, *REACTION_INTEGERS[k])
        elif k in _REACTION_TEXT:
            _text(v, key)
        elif k == "detection" and v is not None:
            if not isinstance(v, dict):
                raise ScenarioError(f"{key} must be a mapping, got {v!r}")
            for dk, dv in v.items():
                dkey = f"{key}.{dk}"
                if dk in DETECTION_RANGES:
                    n, limits = DETECTION_RANGES[dk]
                    _values(dv, n, dkey, limits)
                elif dk in _DETECTION_TEXT:
                    _text(dv, dkey)
    if "eps_g_factor" in raw and "eps_g" in raw:
        raise ScenarioError(f"{where}reaction: give eps_g or eps_g_factor, not both")
    if "eps_g_factor" in raw:
        from prr_reaction.planner import ReactionConfig

        eps_r = raw.get("eps_r", ReactionConfig.eps_r)
        eps_g = [float(raw["eps_g_factor"]) * float(e) for e in eps_r]
        _vector(eps_g, 3, f"{where}reaction.eps_g_factor x eps_r", REACTION_RANGES["eps_g"][1])


def reaction_problem(raw: dict) -> str | None:
    """Why the ``reaction`` mapping is refused by the planner node or by
    ``reaction_from_dict``, or None."""
    from prr_reaction.planner import reaction_from_dict

    if not isinstance(raw, dict):
        return f"reaction must be a mapping, got {raw!r}"
    try:
        _reaction_values(raw, "")
        reaction_from_dict(raw)
    except ScenarioError as exc:
        return str(exc)
    except (TypeError, ValueError) as exc:
        msg = str(exc)
        return msg if msg.startswith("reaction") else f"reaction: {msg}"
    return None


def _bodies(v, where: str) -> tuple[str, ...]:
    """An obstacle's robot bodies: a non-empty list of distinct names of ROBOT_BODIES."""
    if not isinstance(v, list | tuple) or not v:
        raise ScenarioError(f"{where} must be a non-empty list of {list(ROBOT_BODIES)}, got {v!r}")
    for b in v:
        if b not in ROBOT_BODIES:
            raise ScenarioError(
                f"{where}: unknown body {b!r}, expected one of {list(ROBOT_BODIES)}"
            )
    if len(set(v)) != len(v):
        raise ScenarioError(f"{where} names a body twice: {list(v)}")
    return tuple(v)


def _robot_reach() -> float:
    """Farthest distance (m) from the workspace centre of any robot body surface."""
    kin = _kinematics()
    return float(np.max(np.linalg.norm(kin.A, axis=1) + kin.l1)) + kin.params.link_radius


def _partner(c: dict, where: str) -> Obstacle | ClampObject | None:
    """The contact partner of a ``contact`` mapping, every value checked."""
    w = f"{where}: contact"
    kind = c.get("type", "none")
    if kind == "none":
        extra = sorted(set(c) - {"type"})
        if extra:
            raise ScenarioError(f"{w}: unknown keys {extra} for type none")
        return None
    if kind not in ("obstacle", "clamp"):
        raise ScenarioError(f"{w}.type must be none, obstacle or clamp, got {kind!r}")
    kw = _kwargs(Obstacle if kind == "obstacle" else ClampObject, c, w)
    for k, limits in PARTNER_RANGES.items():
        if k in kw:
            kw[k] = _number(kw[k], f"{w}.{k}", limits)
    region = kw.get("body_region", "hand")
    if not (isinstance(region, str) and region in ISO_BODY_REGIONS):
        raise ScenarioError(
            f"{w}.body_region must be one of {sorted(ISO_BODY_REGIONS)}, got {region!r}"
        )
    if kind == "obstacle":
        if "center" not in kw:
            raise ScenarioError(f"{w}.center is required for an obstacle ([x m, y m])")
        kw["center"] = _vector(kw["center"], 2, f"{w}.center", _Range(unit="x m, y m"))
        radius = kw.get("radius", Obstacle.radius)
        far, reach = math.hypot(*kw["center"]) - radius, _robot_reach()
        if far >= reach:
            raise ScenarioError(
                f"{w}.center {list(kw['center'])}: the obstacle's nearest point is {far:.3f} m "
                f"from the workspace centre, beyond the robot's reach ({reach:.3f} m)"
            )
        if "bodies" in kw:
            kw["bodies"] = _bodies(kw["bodies"], f"{w}.bodies")
        return Obstacle(**kw)
    chain = _integer(kw.get("chain", 1), f"{w}.chain", 1, 3)  # YAML counts chains from 1
    kw["chain"] = chain - 1
    if "distance_from_elbow" in kw:
        link = float(_kinematics().l1[chain - 1])
        kw["distance_from_elbow"] = _number(
            kw["distance_from_elbow"],
            f"{w}.distance_from_elbow",
            _Range(0.0, link, f"m (on link 1 of chain {chain})", lo_open=True),
        )
    return ClampObject(**kw)


def _realism(raw: dict, where: str) -> Realism:
    """The :class:`Realism` of a ``realism`` mapping, every value checked."""
    kw = _kwargs(Realism, raw, f"{where}: realism", drop=())
    for k, v in kw.items():
        key = f"{where}: realism.{k}"
        if k == "quantization":
            kw[k] = _boolean(v, key)
        elif k == "cogging_periods":
            kw[k] = _integer(v, key, *COGGING_PERIODS)
        elif k == "seed":
            kw[k] = _integer(v, key, 0, SEED_MAX)
        else:
            kw[k] = _number(v, key, REALISM_RANGES[k])
    return Realism(**kw)


def _contact_dict(partner: Obstacle | ClampObject | None) -> dict:
    """The ``contact`` mapping of a partner (chains counted from 1, as in YAML)."""
    if partner is None:
        return {"type": "none"}
    contact = {
        k: ([_plain(a) for a in v] if isinstance(v, tuple | list) else _plain(v))
        for k, v in dataclasses.asdict(partner).items()
    }
    if isinstance(partner, Obstacle):
        return {"type": "obstacle", **contact}
    return {"type": "clamp", **contact, "chain": partner.chain + 1}


def _body_name(body: str) -> str:
    """``chain1_link2`` as ``chain 1 link 2``, ``platform`` as ``the platform``."""
    if body == "platform":
        return "the platform"
    return body.replace("chain", "chain ").replace("_link", " link ")


def start_overlap(partner: Obstacle | ClampObject, x: np.ndarray) -> tuple[float, str]:
    """The deepest penetration (m) of ``partner`` into a robot body at pose ``x`` (m, m,
    rad), and that body; (0.0, "") when it touches none. The plant's own contact test
    (:func:`prr_sim.contact.obstacle_contacts`, :func:`~prr_sim.contact.clamp_contacts`)
    on the configuration at ``x``, at rest."""
    kin = _kinematics()
    p = kin.params
    cfg = kin.inverse(np.asarray(x, dtype=float), check=False)
    segments = {}
    for i in range(3):
        segments[f"chain{i + 1}_link1"] = (cfg.A[i], cfg.B[i])
        segments[f"chain{i + 1}_link2"] = (cfg.B[i], cfg.C[i])
    geom = RobotGeometry(p.link_radius, p.platform_contact_radius)
    at_rest = lambda body, point: np.zeros(2)  # noqa: E731
    if isinstance(partner, ClampObject):
        phis = kin.psi + cfg.qa
        found = clamp_contacts(partner, segments, phis, geom, at_rest, p.elbow_sign)
    else:
        found = obstacle_contacts(partner, segments, cfg.x[:2], geom, at_rest)
    if not found:
        return 0.0, ""
    deepest = max(found, key=lambda c: c.penetration)
    return deepest.penetration, deepest.body


def _check_task(start: np.ndarray, task: Task, prefix: str) -> None:
    """ScenarioError unless the task's limits are in the planner node's ranges and no move
    between two of its poses takes longer than :data:`MAX_MOVE_TIME`."""
    values = {
        "speed": task.speed,
        "angular_speed_deg": math.degrees(task.angular_speed),
        "acceleration": task.acceleration,
        "jerk": task.jerk,
    }
    for k, v in values.items():
        _number(v, f"{prefix}task.{k}", TASK_RANGES[k])
    prev = np.asarray(start, dtype=float)
    for i, w in enumerate(task.waypoints):
        _vector(w, 3, f"{prefix}task.waypoints[{i}]")
        t = max(math.dist(w[:2], prev[:2]) / task.speed, abs(w[2] - prev[2]) / task.angular_speed)
        if t > MAX_MOVE_TIME:
            raise ScenarioError(
                f"{prefix}task: the move to task.waypoints[{i}] takes at least {t:.3g} s at "
                f"task.speed {task.speed:g} m/s and task.angular_speed_deg "
                f"{values['angular_speed_deg']:g} deg/s, limit {MAX_MOVE_TIME:g} s"
            )
        prev = w


@functools.lru_cache(maxsize=32)
def _installed_path_problem(start: tuple, waypoints: tuple, limits: tuple) -> str | None:
    """:func:`path_problem` on the installed robot, memoised: the nodes of one container
    load the same scenario each."""
    wps = np.array(waypoints, dtype=float).reshape(-1, 3)
    task = Task(wps, *limits)
    return path_problem(_kinematics(), np.array(start, dtype=float), task)


def check_scenario(s: Scenario, where: str = "") -> None:
    """Raise :class:`ScenarioError` unless every value of ``s`` is in its range, the contact
    partner is clear of the robot at the start pose, the reaction block parses and the start
    pose, the waypoints and the path between them are inside the workspace. For scenarios
    built in code (experiments, data sets), the checks :func:`load_scenario` makes."""
    label = where or s.source or s.name
    prefix = f"{label}: "
    _vector(s.start_pose, 3, prefix + "start_pose")
    _reachable(s.start_pose, prefix + "start_pose")
    _number(s.duration, prefix + "duration", DURATION)
    _realism(dataclasses.asdict(s.realism), label)
    partner = _partner(_contact_dict(s.partner), label)
    if partner is not None:
        depth, body = start_overlap(partner, s.start_pose)
        if depth > 0.0:
            raise ScenarioError(
                f"{prefix}contact: the partner already touches the robot at the start pose "
                f"(penetration {depth * 1e3:.1f} mm into {_body_name(body)}); "
                "start it clear of the robot"
            )
    problem = reaction_problem(s.reaction)
    if problem is None:
        t = s.task
        _check_task(s.start_pose, t, prefix)
        problem = _installed_path_problem(
            tuple(map(float, s.start_pose)),
            tuple(tuple(map(float, w)) for w in t.waypoints),
            (t.speed, t.angular_speed, t.acceleration, t.jerk),
        )
    if problem is not None:
        raise ScenarioError(prefix + problem)


def _section(raw: dict, key: str, where: str, default: dict) -> dict:
    """The mapping ``raw[key]`` (``default`` if absent or empty); ScenarioError otherwise."""
    v = raw.get(key)
    if v is None or v == {}:
        v = default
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
        out[k] = v
    return out


class _Loader(yaml.SafeLoader):
    """YAML 1.1 with YAML 1.2's floats: ``1e4`` and ``2.0e1`` are numbers, as in ROS's own
    parameter files, not strings."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def load_scenario(name_or_path: str | os.PathLike) -> Scenario:
    """Load and validate a scenario; raises :class:`ScenarioError` naming what is wrong."""
    path = resolve(name_or_path)
    try:
        raw = yaml.load(path.read_text(encoding="utf-8"), Loader=_Loader) or {}
    except yaml.YAMLError as exc:
        what = " ".join(str(exc).split())
        raise ScenarioError(f"{path}: not valid YAML: {what}") from exc
    where = f"scenario {path}"
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}: expected a mapping of sections, got {raw!r}")
    unknown = set(raw) - _TOP_KEYS
    if unknown:
        raise ScenarioError(f"{where}: unknown keys {sorted(unknown)} (known: {sorted(_TOP_KEYS)})")
    name = _text(raw.get("name", path.stem), f"{where}: name")
    if raw.get("description") is not None:
        _text(raw["description"], f"{where}: description")
    start = _pose(raw.get("start_pose", [0, 0, 0]), f"{where}: start_pose")
    t = _section(raw, "task", where, {})
    for k in t:
        if k not in _TASK_KEYS:
            raise ScenarioError(f"{where}: task: unknown key '{k}' (known: {sorted(_TASK_KEYS)})")
    limits = {
        "speed": DEFAULT_SPEED,
        "angular_speed_deg": DEFAULT_ANGULAR_SPEED_DEG,
        "acceleration": DEFAULT_ACCELERATION,
        "jerk": DEFAULT_JERK,
    }
    for k in limits:
        if k in t:
            limits[k] = _number(t[k], f"{where}: task.{k}", TASK_RANGES[k])
    waypoints = _waypoints(t.get("waypoints"), f"{where}: task.waypoints")
    try:
        task = task_from_values(waypoints, **limits, where=f"{where}: task")
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
    try:
        partner = _partner(_section(raw, "contact", where, {"type": "none"}), where)
        realism = _realism(_section(raw, "realism", where, {}), where)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise ScenarioError(f"{where}: {exc}") from exc
    if "seed" in raw:
        realism = dataclasses.replace(
            realism, seed=_integer(raw["seed"], f"{where}: seed", 0, SEED_MAX)
        )
    scenario = Scenario(
        name=name,
        start_pose=start,
        task=task,
        partner=partner,
        realism=realism,
        reaction=dict(_section(raw, "reaction", where, {})),
        duration=_number(raw.get("duration", 2.0), f"{where}: duration", DURATION),
        source=str(path),
    )
    check_scenario(scenario, where)
    return scenario


def scenario_to_dict(s: Scenario) -> dict:
    """The YAML mapping of a scenario (inverse of :func:`load_scenario`)."""

    def pose(x):
        return [float(x[0]), float(x[1]), float(np.rad2deg(x[2]))]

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
        "contact": _contact_dict(s.partner),
        "realism": dataclasses.asdict(s.realism),
        "reaction": dict(s.reaction),
        "duration": float(s.duration),
    }


def _plain(v):
    """YAML-safe Python values from numpy ones, through mappings and sequences."""
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    return v


def save_scenario(s: Scenario, path: str | os.PathLike) -> Path:
    """Write a scenario as YAML that :func:`load_scenario` reads back."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(yaml.safe_dump(_plain(scenario_to_dict(s)), sort_keys=False), encoding="utf-8")
    return p
