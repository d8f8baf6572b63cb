"""Reactive motion planner (paper Alg. 1), pure core.

The planner runs once per sample k on the observer's estimate of sample k (pose x,
twist, F^_ext) and plans the set-point of sample k + 1: a fixed delay of one sample, the
same in lockstep and in real time. The classification it uses is the classifier's output
for sample k - 1 (one more sample of fixed delay), so the classifier never sits on the
planner's path.

Alg. 1 with the strategies of the paper's experiments:

- ``|F^_j| >= eps_g,j`` on any axis: zero-g (F_m = g_x, x_d = x, xdot_d = 0), lines 1-3.
- else ``|F^_j| >= eps_r,j``: the reaction of the strategy, lines 4-21:
  ``retraction`` (RM, x~_t = x_t + d_react n_f, eq. 15), ``structure_opening`` (SO,
  x~_r = x_r - sgn(dq_p,i/dx_r) |gamma|, eq. 20, for a classified clamping at chain i),
  ``retraction_opening`` (RM+SO), ``zero_g`` (ZG), ``none``, and
  ``retraction_measured``: RM planned from the measured pose and twist instead of the
  desired one (the paper's named future work). The reaction trajectory is jerk-limited
  (ruckig) and runs with the reaction stiffness K~.
- else: follow the task (line 23).

After a reaction the robot holds the reaction pose until the force has stayed below the
release threshold for the dwell time, then waits for :meth:`ReactivePlanner.resume`
before it continues the task from where it is. A classified collision, an unknown chain
or a missing classifier all fall back to retraction; a misclassification can at worst
lead to zero-g through eps_g.
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from prr_control.impedance import NOMINAL_STIFFNESS, Impedance, Mode
from prr_model.kinematics import Kinematics

from . import features
from .features import direction
from .trajectory import Limits, Segment, TaskTrajectory

STRATEGIES = (
    "none",
    "zero_g",
    "retraction",
    "structure_opening",
    "retraction_opening",
    "retraction_measured",
)


class Phase(enum.Enum):
    """Where the planner is in Alg. 1 and the hold/resume protocol."""

    TASK = "task"
    REACTING = "reacting"
    ZERO_G = "zero_g"
    HOLDING = "holding"
    WAIT_RESUME = "wait_resume"


REACTION_LIMITS = Limits(
    speed=0.5,
    acceleration=10.0,
    jerk=2000.0,
    angular_speed=math.radians(90.0),
    angular_acceleration=math.radians(3000.0),
    angular_jerk=math.radians(300000.0),
)


@dataclasses.dataclass(frozen=True)
class ReactionConfig:
    """Thresholds (N, N, N m), distances (m), angles (rad), times (s) of the reaction."""

    strategy: str = "retraction"
    eps_r: tuple[float, float, float] = (10.0, 10.0, 1.0)
    eps_g: tuple[float, float, float] = (40.0, 40.0, 4.0)
    d_react: float = 0.05
    gamma: float = math.radians(5.0)
    reaction_stiffness: tuple[float, float, float] = NOMINAL_STIFFNESS
    release: tuple[float, float, float] = (3.0, 3.0, 0.3)
    dwell: float = 0.3
    limits: Limits = REACTION_LIMITS

    def __post_init__(self):
        if self.strategy not in STRATEGIES:
            raise ValueError(f"reaction strategy {self.strategy!r} unknown; one of {STRATEGIES}")
        r, g, rel = (np.asarray(v, dtype=float) for v in (self.eps_r, self.eps_g, self.release))
        for name, v in (("eps_r", r), ("eps_g", g), ("release", rel)):
            if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise ValueError(f"reaction {name} must be 3 positive numbers, got {v.tolist()}")
        if np.any(g <= r):
            raise ValueError(
                f"eps_g {g.tolist()} must be above eps_r {r.tolist()} on every axis "
                f"({_axes(g <= r, g, '<=', r)})"
            )
        if np.any(rel >= r):
            raise ValueError(
                f"release threshold {rel.tolist()} must be below eps_r {r.tolist()} on every "
                f"axis ({_axes(rel >= r, rel, '>=', r)})"
            )
        if not 0 < self.d_react <= 0.3:
            raise ValueError(f"d_react must be in (0, 0.3] m, got {self.d_react}")
        if not 0 <= self.gamma <= math.radians(30):
            raise ValueError(f"gamma must be in [0, 30] deg, got {math.degrees(self.gamma)}")
        if not self.dwell >= 0:
            raise ValueError(f"dwell must be >= 0 s, got {self.dwell}")
        Impedance(Mode.REDUCED, tuple(self.reaction_stiffness)).validated()


_AXES = ("f_x", "f_y", "m_z")


def _axes(bad: np.ndarray, a: np.ndarray, op: str, b: np.ndarray) -> str:
    """The offending axes of an element-wise threshold check, e.g. ``m_z: 0.5 <= 1.0``."""
    return ", ".join(f"{_AXES[i]}: {a[i]:g} {op} {b[i]:g}" for i in np.flatnonzero(bad))


def reaction_from_dict(raw: dict | None) -> ReactionConfig:
    """A :class:`ReactionConfig` from a scenario's ``reaction`` mapping (degrees as _deg)."""
    raw = dict(raw or {})
    kw = {}
    names = {f.name for f in dataclasses.fields(ReactionConfig)} - {"gamma", "limits"}
    if "gamma_deg" in raw:
        kw["gamma"] = math.radians(float(raw.pop("gamma_deg")))
    if "eps_g_factor" in raw:
        f = float(raw.pop("eps_g_factor"))
        kw["eps_g"] = tuple(f * v for v in raw.get("eps_r", ReactionConfig.eps_r))
    for k, v in raw.items():
        if k not in names:
            raise ValueError(
                f"reaction: unknown key '{k}' (known: {sorted(names | {'gamma_deg', 'eps_g_factor'})})"
            )
        kw[k] = tuple(float(a) for a in v) if isinstance(v, list | tuple) else v
    return ReactionConfig(**kw)


@dataclasses.dataclass
class Classification:
    """The classifier's verdict on one sample: clamping or not, and which chain (0-2)."""

    stamp_sample: int
    clamping: bool
    p_clamping: float
    chain: int
    p_chain: tuple[float, float, float]


@dataclasses.dataclass
class Setpoint:
    """Desired platform state for one sample and the controller's impedance."""

    stamp_sample: int
    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray
    impedance: Impedance


@dataclasses.dataclass
class Event:
    """Something the planner decided, at the sample whose estimate triggered it."""

    sample: int
    kind: str  # detection, reaction_start, opening_added, zero_g, released, resumed, degraded
    detail: str = ""


class ReactivePlanner:
    """Alg. 1 on top of a task trajectory; :meth:`step` once per sample."""

    DELAY_SAMPLES = 1

    def __init__(
        self,
        start,
        waypoints,
        limits: Limits,
        dt: float,
        stiffness=NOMINAL_STIFFNESS,
        damping_ratio=(1.0, 1.0, 1.0),
        reaction: ReactionConfig | None = None,
        kinematics: Kinematics | None = None,
    ):
        self.dt = float(dt)
        self.kin = kinematics
        self.limits = limits
        self.waypoints = np.asarray(waypoints, dtype=float).reshape(-1, 3)
        self.task = TaskTrajectory(start, self.waypoints, limits)
        self.task_k0 = 0  # sample at which the current task trajectory started
        self.nominal = Impedance(Mode.NORMAL, tuple(stiffness), tuple(damping_ratio)).validated()
        self.reaction = reaction or ReactionConfig(strategy="none")
        self.reduced = Impedance(
            Mode.REDUCED, tuple(self.reaction.reaction_stiffness), tuple(damping_ratio)
        )
        self.phase = Phase.TASK
        self.events: list[Event] = []
        self.last: Setpoint | None = None
        self._segment: Segment | None = None
        self._seg_k0 = 0
        self._hold: Setpoint | None = None
        self._quiet = 0
        self._resume_requested = False
        self._react_k = 0
        self._opened: int | None = None

    # ------------------------------------------------------------------ task
    def initial(self, k: int = 0) -> Setpoint:
        """The set-point of the first sample (before any estimate exists)."""
        self.task_k0 = k
        self.last = self._task_setpoint(k)
        return self.last

    def _task_setpoint(self, k: int) -> Setpoint:
        x, xd, xdd = self.task.at((k - self.task_k0) * self.dt)
        return Setpoint(k, x, xd, xdd, self.nominal)

    def _remaining_waypoints(self, k: int) -> np.ndarray:
        t = (k - self.task_k0) * self.dt
        done = 0
        for t0, seg in zip(self.task.t_start, self.task.segments, strict=True):
            if t >= t0 + seg.duration:
                done += 1
        return self.task_waypoints[done:]

    @property
    def task_waypoints(self) -> np.ndarray:
        """Waypoints of the current task trajectory."""
        return np.array([s.x1 for s in self.task.segments]).reshape(-1, 3)

    def resume(self) -> bool:
        """Ask to continue the task after a reaction; True if the planner was waiting."""
        if self.phase != Phase.WAIT_RESUME:
            return False
        self._resume_requested = True
        return True

    # ------------------------------------------------------------------ Alg. 1
    def needs_classification(self, F_ext) -> bool:
        """True when :meth:`step` with this estimate starts a reaction that uses the class."""
        cfg = self.reaction
        if self.phase != Phase.TASK or cfg.strategy not in (
            "structure_opening",
            "retraction_opening",
        ):
            return False
        a = np.abs(np.asarray(F_ext, dtype=float))
        return bool(np.any(a >= np.asarray(cfg.eps_r)) and not np.any(a >= np.asarray(cfg.eps_g)))

    def step(
        self, k: int, F_ext, x, xd=None, classification: Classification | None = None
    ) -> Setpoint:
        """Plan the set-point of sample k + 1 from the estimate of sample k."""
        F = np.asarray(F_ext, dtype=float)
        x = np.asarray(x, dtype=float)
        xd = np.zeros(3) if xd is None else np.asarray(xd, dtype=float)
        if not (np.all(np.isfinite(F)) and np.all(np.isfinite(x)) and np.all(np.isfinite(xd))):
            raise ValueError("planner input is not finite")
        nxt = k + self.DELAY_SAMPLES
        cfg = self.reaction
        absF = np.abs(F)
        react = cfg.strategy != "none"
        if react and self.phase != Phase.ZERO_G and np.any(absF >= np.asarray(cfg.eps_g)):
            self._enter_zero_g(k, x, "|F^| over eps_g")
        elif react and self.phase == Phase.TASK and np.any(absF >= np.asarray(cfg.eps_r)):
            self.events.append(Event(k, "detection", _fmt(F)))
            if cfg.strategy == "zero_g":
                self._enter_zero_g(k, x, "zero-g strategy")
            else:
                self._start_reaction(k, F, x, xd, classification)
        elif (
            self.phase == Phase.REACTING
            and self._opened is None
            and cfg.strategy in ("structure_opening", "retraction_opening")
            and np.any(absF >= np.asarray(cfg.eps_r))
            and classification is not None
            and classification.clamping
        ):
            # Alg. 1 runs its reaction branch on every sample over eps_r: a clamping
            # classified after detection adds the opening to the running reaction.
            self._add_opening(k, x, classification.chain)
        sp = self._setpoint(nxt, F, x)
        self.last = sp
        return sp

    def _enter_zero_g(self, k: int, x: np.ndarray, why: str) -> None:
        if self.phase == Phase.TASK:
            self._react_k = k
        self.phase = Phase.ZERO_G
        self._hold = Setpoint(k + 1, x.copy(), np.zeros(3), np.zeros(3), Impedance(Mode.ZERO_G))
        self._quiet = 0
        self.events.append(Event(k, "zero_g", why))

    def _start_reaction(self, k, F, x, xd, cls: Classification | None) -> None:
        cfg = self.reaction
        strategy = cfg.strategy
        opening = strategy in ("structure_opening", "retraction_opening")
        retract = strategy in ("retraction", "retraction_opening", "retraction_measured")
        chain = None
        if opening:
            if cls is None:
                self.events.append(Event(k, "degraded", "no classification: retraction only"))
                retract = True
            elif not cls.clamping:
                retract = True  # a collision: only the retraction (the paper's III-C)
            else:
                chain = cls.chain
        start = self.last if self.last is not None else self._task_setpoint(k)
        target = start.x.copy()
        target[:2] = x[:2]
        if retract:
            target[:2] = x[:2] + cfg.d_react * direction(F)
        if chain is not None:
            target[2] = x[2] - math.copysign(cfg.gamma, self.elbow_gradient(x)[chain])
        if strategy == "retraction_measured":
            x0, xd0, xdd0 = x, xd, np.zeros(3)
        else:
            x0, xd0, xdd0 = start.x, start.xd, start.xdd
        self._segment = Segment(x0, target, cfg.limits, xd0, xdd0)
        self._seg_k0 = k + 1
        self._react_k = k
        self._opened = chain
        self.phase = Phase.REACTING
        what = ("retraction" if retract else "") + (
            f"+opening of chain {chain + 1}" if chain is not None else ""
        )
        self.events.append(Event(k, "reaction_start", f"{what} to {_fmt(target)}"))

    def _add_opening(self, k: int, x: np.ndarray, chain: int) -> None:
        target = self._segment.x1.copy()
        target[2] = x[2] - math.copysign(self.reaction.gamma, self.elbow_gradient(x)[chain])
        sp = self.last
        self._segment = Segment(sp.x, target, self.reaction.limits, sp.xd, sp.xdd)
        self._seg_k0 = k + 1
        self._opened = chain
        self.events.append(
            Event(k, "opening_added", f"opening of chain {chain + 1} to {_fmt(target)}")
        )

    def elbow_gradient(self, x) -> np.ndarray:
        """dq_p,i/dx_r (3,) at pose x: the x_r column of the elbow rows of J_q,x."""
        if self.kin is None:
            raise RuntimeError("structure opening needs the planner's kinematics")
        return features.elbow_gradient(
            kin=self.kin, cfg=self.kin.inverse(np.asarray(x), check=False)
        )

    def _setpoint(self, nxt: int, F: np.ndarray, x: np.ndarray) -> Setpoint:
        cfg = self.reaction
        if self.phase == Phase.TASK:
            return self._task_setpoint(nxt)
        if self.phase == Phase.REACTING:
            t = (nxt - self._seg_k0) * self.dt
            x, xd, xdd = self._segment.at(t)
            if t >= self._segment.duration:
                self.phase = Phase.HOLDING
                self._hold = Setpoint(nxt, x, np.zeros(3), np.zeros(3), self.reduced)
                self._quiet = 0
            return Setpoint(nxt, x, xd, xdd, self.reduced)
        # ZERO_G, HOLDING or WAIT_RESUME: hold, count quiet samples, release, resume
        if self.phase == Phase.ZERO_G:
            self._hold = Setpoint(nxt, x.copy(), np.zeros(3), np.zeros(3), Impedance(Mode.ZERO_G))
        if self.phase in (Phase.ZERO_G, Phase.HOLDING):
            quiet = np.all(np.abs(F) < np.asarray(cfg.release))
            self._quiet = self._quiet + 1 if quiet else 0
            if self._quiet * self.dt >= cfg.dwell:
                if self.phase == Phase.ZERO_G:  # hold where zero-g left the robot
                    self._hold = Setpoint(nxt, x.copy(), np.zeros(3), np.zeros(3), self.nominal)
                self.phase = Phase.WAIT_RESUME
                self.events.append(
                    Event(nxt - 1, "released", f"force below release for {cfg.dwell} s")
                )
        elif self._resume_requested:
            self._resume_requested = False
            remaining = self._remaining_waypoints(self._react_k)
            self.task = TaskTrajectory(self._hold.x, remaining, self.limits)
            self.task_k0 = nxt
            self.phase = Phase.TASK
            self._segment = None
            self.events.append(Event(nxt - 1, "resumed", f"{len(remaining)} waypoints left"))
            return self._task_setpoint(nxt)
        h = self._hold
        return Setpoint(nxt, h.x.copy(), np.zeros(3), np.zeros(3), h.impedance)


def _fmt(v) -> str:
    return "[" + ", ".join(f"{float(a):.4g}" for a in v) + "]"
