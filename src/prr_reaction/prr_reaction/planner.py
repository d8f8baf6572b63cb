"""Reactive motion planner (paper Alg. 1), pure core.

The planner runs once per sample k on the observer's estimate of sample k (pose x,
twist, F^_ext and the detection residuals) and plans the set-point of sample k + 1: a
fixed delay of one sample, the same in lockstep and in real time. The classification it
uses is the classifier's output for sample k - 1 (one more sample of fixed delay), so the
classifier never sits on the planner's path.

Alg. 1 runs on every sample, in every phase. "Contact" is the eps_r test of
:mod:`prr_reaction.detection` (the paper's per-axis test on F^_ext, or ours on the
detection residuals):

- ``|F^_j| >= eps_g,j`` on any axis: zero-g (F_m = g_x, x_d = x, xdot_d = 0), lines 1-3,
  once per contact.
- else a new contact: the reaction of the strategy, lines 4-21: ``retraction`` (RM,
  x~_t = x_t + d_react n_f, eq. 15, planned from the desired state as the paper does),
  ``structure_opening`` (SO, x~_r = x_r - sgn(dq_p,i/dx_r) |gamma|, eq. 20, for a
  classified clamping at chain i), ``retraction_opening`` (RM+SO), ``zero_g`` (ZG),
  ``none``, and ``retraction_measured``: RM planned from the measured pose and twist (the
  paper's named future work). Reaction trajectories are jerk-limited (ruckig, within
  :data:`REACTION_LIMITS` or the ``reaction_*`` limits) and run with the reaction
  stiffness K~.
- the line of action n_f: the translation of the detection residual F^_fast
  (``line_of_action`` = residual, ours) or of the 20 1/s F^_ext (estimate, the paper's);
  ``auto`` (the default) takes the signal that detects: F^_fast with residual detection,
  F^_ext with per-axis detection, whose thresholds do not grow with the robot's own
  acceleration and so would follow F^_fast's inertia error after a contact.
  At detection either is small; ``refine_delay`` s later (5 ms), a first retraction that
  still runs unchanged is planned again from the current set-point to x_t + d_react n_f
  with that sample's n_f, if the line's translation has grown since detection and turns
  by less than 90 deg (event ``line_refined``).
- a contact that is still there ``escalation_time`` s after the last reaction step, in
  any phase, gets the next step of the ladder: a retraction from the measured pose along
  the current line of action, then more opening (a retraction where opening cannot act),
  then zero-g, then again from the start, ``max_escalations`` steps at most.
- else: follow the task (line 23), or hold.

Structure opening acts only where it opens: the elbow of the clamped chain turns by
|dq_p,i/dx_r| |gamma|; below ``min_opening`` the retraction is added, with an event. The
translation target of SO alone (with ``classify_delay`` = 0) is the measured pose at the
contact's onset, taken ``onset_lookback`` s before detection, where the contact force was
still zero: a hold at the pose of detection would squeeze again.

A hold is released once the detector has been quiet for ``dwell`` s and the hold pose
lies outside where the contact began: not deeper than the onset pose along the line of
action n of the latest reaction step, n_t . (x_hold,t - x_onset,t) >= 0, to first order
of the partner's penetration.
A quiet hold that fails this test moves back to the onset translation first. Then the
planner waits for :meth:`ReactivePlanner.resume` (and a quiet detector) and continues
the task from where it is; a contact while it waits is a new contact. Before a detection, the task set-point may lead the measured pose by at most
``max_lead`` (m): the part of a collision's force that the impedance adds while the task
runs on into the obstacle is bounded by K max_lead (not with strategy ``none``, the
baseline without any safety). A classified collision, an unknown
chain or a missing classifier fall back to retraction.

Which sample's class decides the opening: with ``classify_delay`` = 0, the class of the
sample before detection (the paper's order), and a later sample that says clamping
still adds the opening. With ``classify_delay`` > 0 (the default, 5 ms), the opening
strategies start with the retraction at detection, when the estimate is still small and
noisy, and the class of the sample ``classify_delay`` s after detection (the classifier's
output for the sample before it) decides, once, whether the opening of the classified
chain is added; :meth:`ReactivePlanner.decision_sample` names that sample.
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from prr_model.kinematics import Kinematics
from prr_msgs_py.commands import NOMINAL_STIFFNESS, Impedance, Mode
from prr_reaction import features
from prr_reaction.classification import Classification
from prr_reaction.detection import ContactDetector, Detection, DetectionConfig
from prr_reaction.features import direction
from prr_reaction.planner_ranges import LIMIT_KEYS, LIMIT_RANGES, PLANNER_RANGES
from prr_reaction.trajectory import Limits, Segment, TaskTrajectory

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


DEFAULT_DETECTION = DetectionConfig()
LINES_OF_ACTION = ("auto", "residual", "estimate")

REACTION_LIMITS = Limits(
    speed=0.5,
    acceleration=20.0,
    jerk=10000.0,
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
    detection: DetectionConfig = DEFAULT_DETECTION
    escalation_time: float = 0.03
    max_escalations: int = 6
    min_opening: float = math.radians(0.5)
    onset_lookback: float = 0.05
    max_lead: float = 0.005
    classify_delay: float = 0.005
    line_of_action: str = "auto"
    refine_delay: float = 0.005

    def __post_init__(self):
        if self.strategy not in STRATEGIES:
            raise ValueError(f"reaction strategy {self.strategy!r} unknown; one of {STRATEGIES}")
        if self.line_of_action not in LINES_OF_ACTION:
            raise ValueError(
                f"line_of_action {self.line_of_action!r} unknown; one of {LINES_OF_ACTION}"
            )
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
        lo, hi = (math.radians(v) for v in PLANNER_RANGES["min_opening_deg"])
        if not lo <= self.min_opening <= hi:
            raise ValueError(
                f"min_opening must be in [{math.degrees(lo):g}, {math.degrees(hi):g}] deg, "
                f"got {math.degrees(self.min_opening)}"
            )
        for name in ("escalation_time", "onset_lookback", "max_lead", "classify_delay",
                     "refine_delay"):  # fmt: skip
            lo, hi = PLANNER_RANGES[name]
            v = getattr(self, name)
            if not lo <= v <= hi:
                raise ValueError(f"{name} must be in [{lo:g}, {hi:g}], got {v}")
        for name, (lo, hi) in LIMIT_RANGES.items():
            v = getattr(self.limits, name)
            if not lo <= v <= hi:
                raise ValueError(f"reaction_{name} must be in [{lo:g}, {hi:g}], got {v}")
        lo, hi = PLANNER_RANGES["max_escalations"]
        if not lo <= self.max_escalations <= hi:
            raise ValueError(f"max_escalations must be in [{lo}, {hi}], got {self.max_escalations}")
        try:
            Impedance(Mode.REDUCED, tuple(self.reaction_stiffness)).validated()
        except ValueError as exc:
            raise ValueError(f"reaction_stiffness: {exc}") from None


_AXES = ("f_x", "f_y", "m_z")


def _axes(bad: np.ndarray, a: np.ndarray, op: str, b: np.ndarray) -> str:
    """The offending axes of an element-wise threshold check, e.g. ``m_z: 0.5 <= 1.0``."""
    return ", ".join(f"{_AXES[i]}: {a[i]:g} {op} {b[i]:g}" for i in np.flatnonzero(bad))


def reaction_from_dict(raw: dict | None) -> ReactionConfig:
    """A :class:`ReactionConfig` from a scenario's ``reaction`` mapping (degrees as _deg;
    ``reaction_speed``, ``reaction_acceleration`` and ``reaction_jerk`` (m/s, m/s^2, m/s^3)
    replace those of :data:`REACTION_LIMITS`)."""
    raw = dict(raw or {})
    kw = {}
    names = {f.name for f in dataclasses.fields(ReactionConfig)} - {
        "gamma",
        "limits",
        "min_opening",
        "detection",
    }
    limits = {}
    for k in [k for k in raw if k in LIMIT_KEYS]:
        v = raw.pop(k)
        try:
            limits[LIMIT_KEYS[k]] = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"reaction: {k} must be a number, got {v!r}") from None
    if limits:
        kw["limits"] = dataclasses.replace(REACTION_LIMITS, **limits)
    if "gamma_deg" in raw:
        kw["gamma"] = math.radians(float(raw.pop("gamma_deg")))
    if "min_opening_deg" in raw:
        kw["min_opening"] = math.radians(float(raw.pop("min_opening_deg")))
    if "detection" in raw:
        kw["detection"] = detection_from_dict(raw.pop("detection"))
    if "eps_g_factor" in raw:
        f = float(raw.pop("eps_g_factor"))
        kw["eps_g"] = tuple(f * v for v in raw.get("eps_r", ReactionConfig.eps_r))
    known = names | {"gamma_deg", "eps_g_factor", "min_opening_deg", "detection", *LIMIT_KEYS}
    for k, v in raw.items():
        if k not in names:
            raise ValueError(f"reaction: unknown key '{k}' (known: {sorted(known)})")
        kw[k] = tuple(float(a) for a in v) if isinstance(v, list | tuple) else v
    if "max_escalations" in kw:
        kw["max_escalations"] = int(kw["max_escalations"])
    return ReactionConfig(**kw)


def detection_from_dict(raw: dict | None) -> DetectionConfig:
    """A :class:`DetectionConfig` from a ``reaction.detection`` mapping."""
    raw = dict(raw or {})
    names = {f.name for f in dataclasses.fields(DetectionConfig)}
    for k in raw:
        if k not in names:
            raise ValueError(f"reaction.detection: unknown key '{k}' (known: {sorted(names)})")
    kw = {
        k: tuple(float(a) for a in v) if isinstance(v, list | tuple) else v for k, v in raw.items()
    }
    return DetectionConfig(**kw)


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
    kind: str  # detection, reaction_start, opening_added, opening_ineffective, escalation,
    # zero_g, released, resumed, degraded, hold_moved, line_refined
    detail: str = ""
    target: tuple[float, float, float] | None = None
    """The planned target pose (m, m, rad) in world: reaction_start, opening_added,
    escalation, hold_moved, line_refined."""
    wrench: tuple[float, float, float] | None = None
    """detection: F^_ext (N, N, N m) in platform_aligned."""
    ratio: float = 0.0
    """detection: the detection residual over its threshold (-)."""
    chain: int | None = None
    """The chain (0-2) of a structure opening."""
    opening: float = 0.0
    """opening_ineffective: the elbow opening (rad) the rotation would give."""
    step: int = 0
    """escalation: its step (1, 2, ...)."""
    waypoints: int = 0
    """resumed: the task's waypoints left."""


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
        self.detector = ContactDetector(
            self.reaction.detection, self.reaction.eps_r, self.reaction.release
        )
        self.detector.reset_time(self.dt)
        self.reduced = Impedance(
            Mode.REDUCED, tuple(self.reaction.reaction_stiffness), tuple(damping_ratio)
        )
        self.phase = Phase.TASK
        self.events: list[Event] = []
        self.last: Setpoint | None = None
        self.last_detection: Detection | None = None
        self._segment: Segment | None = None
        self._seg_k0 = 0
        self._hold: Setpoint | None = None
        self._quiet = 0
        self._resume_requested = False
        self._react_k = 0
        self._contact_k = 0  # detection sample of the current contact
        self._opened: int | None = None
        self._history: list[np.ndarray] = []  # measured poses of the task phase, newest last
        self._onset: np.ndarray | None = None  # measured pose at the contact's onset
        self._wrench: np.ndarray | None = None  # F^ of the latest reaction step
        self._step_k = 0  # sample of the latest reaction step
        self._steps = 0  # escalation steps taken in this contact
        self._zero_g_tried = False
        self._ineffective_chain: int | None = None
        # the first retraction of the contact: its segment, x_t and n_f of eq. 15, and the
        # size of the line's translation then (N)
        self._retraction: tuple[Segment, np.ndarray, np.ndarray, float] | None = None

    def configure(self, reaction: ReactionConfig) -> None:
        """Take new reaction parameters while running (the thresholds, the ladder's steps
        and times, K~); the detector's two envelopes (acceleration, joints near rest)
        carry over."""
        envelope, friction = self.detector.envelope, self.detector.friction
        self.reaction = reaction
        self.detector = ContactDetector(reaction.detection, reaction.eps_r, reaction.release)
        self.detector.reset_time(self.dt)
        self.detector.envelope, self.detector.friction = envelope, friction
        self.reduced = Impedance(
            Mode.REDUCED, tuple(reaction.reaction_stiffness), self.reduced.damping_ratio
        )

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

    def release(self) -> None:
        """Drop the trajectories (ruckig's extension objects) at shutdown; the planner
        plans nothing after this."""
        self.task = None
        self._segment = None

    def resume(self) -> bool:
        """Ask to continue the task after a reaction; True if the planner was waiting."""
        if self.phase != Phase.WAIT_RESUME:
            return False
        self._resume_requested = True
        return True

    # ------------------------------------------------------------------ Alg. 1
    def detect(self, F_ext, xd=None, F_fast=None, tau_fast=None, qd=None) -> Detection:
        """The eps_r test of one sample, with the desired acceleration of that sample."""
        xdd_d = self.last.xdd if self.last is not None else np.zeros(3)
        return self.detector(F_ext, F_fast, tau_fast, xd, xdd_d, qd)

    def needs_classification(
        self, F_ext, xd=None, F_fast=None, tau_fast=None, k=None, qd=None
    ) -> bool:
        """True when :meth:`step` of sample k with this estimate uses the class."""
        if self.reaction.strategy not in ("structure_opening", "retraction_opening"):
            return False
        if self._delay_samples() == 0 or k is None:
            return self.detect(F_ext, xd, F_fast, tau_fast, qd).contact
        return self._deciding(k)

    def _deciding(self, k: int) -> bool:
        """Sample k is the decision sample of a reaction that has not opened yet."""
        return (
            self._delay_samples() > 0
            and self.reaction.strategy in ("structure_opening", "retraction_opening")
            and self.phase == Phase.REACTING
            and k == self._contact_k + self._delay_samples()
            and self._opened is None
            and self._steps == 0
        )

    def _delay_samples(self) -> int:
        return round(self.reaction.classify_delay / self.dt)

    def decision_sample(self) -> int | None:
        """The sample whose step reads the class that decides the opening of the current
        contact (it reads the class of the sample before); None before a contact."""
        if not self.events or self.phase in (Phase.TASK, Phase.WAIT_RESUME):
            return None
        return self._contact_k + self._delay_samples()

    def step(
        self,
        k: int,
        F_ext,
        x,
        xd=None,
        classification: Classification | None = None,
        F_fast=None,
        tau_fast=None,
        qd=None,
    ) -> Setpoint:
        """Plan the set-point of sample k + 1 from the estimate of sample k.

        F_ext (3,) is the 20 1/s estimate (N, N, N m), x (3,) and xd (3,) the estimated
        pose and twist, F_fast and tau_fast the detection residuals (N, N, N m; N m), qd
        (6,) the joint rates of that twist (rad/s, active then elbows; None: at rest).
        """
        F = np.asarray(F_ext, dtype=float)
        x = np.asarray(x, dtype=float)
        xd = np.zeros(3) if xd is None else np.asarray(xd, dtype=float)
        if not all(
            map(math.isfinite, [*F.ravel().tolist(), *x.ravel().tolist(), *xd.ravel().tolist()])
        ):
            raise ValueError("planner input is not finite")
        det = self.detect(F, xd, F_fast, tau_fast, qd)
        line = self.line_of_action(F, F_fast)
        self.detector.advance(self.last.xdd if self.last is not None else np.zeros(3), qd)
        self.last_detection = det
        nxt = k + self.DELAY_SAMPLES
        cfg = self.reaction
        react = cfg.strategy != "none"
        over_g = bool((np.abs(F) >= np.asarray(cfg.eps_g)).any())
        if self.phase == Phase.TASK:
            self._history.append(x.copy())
            keep = round(cfg.onset_lookback / self.dt) + 1
            del self._history[:-keep]
        free = self.phase in (Phase.TASK, Phase.WAIT_RESUME)  # a contact here is a new one
        refining, deciding = self._refining(k), self._deciding(k)
        if not react:
            pass
        elif over_g and (free or (not self._zero_g_tried and self.phase != Phase.ZERO_G)):
            if free:
                self._new_contact(k, F, det)
            self._enter_zero_g(k, line, x, "|F^| over eps_g")
        elif free and det.contact:
            self._new_contact(k, F, det)
            if cfg.strategy == "zero_g":
                self._enter_zero_g(k, line, x, "zero-g strategy")
            else:
                self._start_reaction(k, F, x, xd, classification, line)
        elif refining or deciding:
            if refining:
                self._refine(k, line)
            if deciding:
                self._decide_opening(k, x, classification)
        elif det.contact:
            self._escalate(k, F, x, xd, classification, line)
        elif (
            self.phase in (Phase.HOLDING, Phase.ZERO_G)
            and self._quiet >= self._dwell_samples()
            and not self._outside(self._hold.x)
        ):
            target = self._hold.x.copy()
            target[:2] = self._onset[:2]
            self._plan(k, self._hold.x, target, np.zeros(3), np.zeros(3))
            self.events.append(
                Event(
                    k,
                    "hold_moved",
                    f"quiet, but held inside the onset: to {_fmt(target)}",
                    target=_tuple(target),
                )
            )
        sp = self._setpoint(nxt, F, x, det)
        self.last = sp
        return sp

    def _new_contact(self, k: int, F: np.ndarray, det: Detection) -> None:
        self.events.append(
            Event(
                k,
                "detection",
                f"{_fmt(F)} ratio {det.ratio:.3g}",
                wrench=_tuple(F),
                ratio=float(det.ratio),
            )
        )
        self._contact_k = k
        if self.phase == Phase.WAIT_RESUME:  # held outside the last contact: the onset
            self._onset = self._hold.x.copy()
        else:
            self._onset = self._history[0].copy()
            self._react_k = k
        self._steps = 0
        self._zero_g_tried = False
        self._ineffective_chain = None
        self._resume_requested = False
        self._retraction = None

    def _enter_zero_g(self, k: int, line: np.ndarray, x: np.ndarray, why: str) -> None:
        self.phase = Phase.ZERO_G
        self._hold = Setpoint(k + 1, x.copy(), np.zeros(3), np.zeros(3), Impedance(Mode.ZERO_G))
        self._quiet = 0
        self._mark_step(k, line)
        self._zero_g_tried = True
        self.events.append(Event(k, "zero_g", why))

    def _mark_step(self, k: int, F: np.ndarray) -> None:
        self._step_k = k
        if np.hypot(F[0], F[1]) > features.MIN_FORCE:
            self._wrench = F.copy()

    def _opening(self, x: np.ndarray, chain: int, k: int) -> float | None:
        """x~_r of eq. 20 for chain, or None (with an event) where it opens too little."""
        cfg = self.reaction
        grad = self.elbow_gradient(x)[chain]
        opening = abs(grad) * cfg.gamma
        if opening < cfg.min_opening:
            if self._ineffective_chain is None:
                self._ineffective_chain = chain
                self.events.append(
                    Event(
                        k,
                        "opening_ineffective",
                        f"chain {chain + 1}: dq_p/dx_r = {grad:.3g}, opening "
                        f"{math.degrees(opening):.3g} deg < {math.degrees(cfg.min_opening):.3g} "
                        "deg: retraction instead",
                        chain=chain,
                        opening=float(opening),
                    )
                )
            return None
        return x[2] - math.copysign(cfg.gamma, grad)

    def line_of_action(self, F_ext, F_fast=None) -> np.ndarray:
        """The wrench (3,) whose translation gives the retraction's direction: F^_fast with
        ``line_of_action`` = residual, or auto with residual detection (when given), F^_ext
        (the paper's eq. 15) otherwise."""
        cfg = self.reaction
        use_fast = cfg.line_of_action == "residual" or (
            cfg.line_of_action == "auto" and cfg.detection.mode == "residual"
        )
        if use_fast and F_fast is not None:
            return np.asarray(F_fast, dtype=float)
        return np.asarray(F_ext, dtype=float)

    def _refining(self, k: int) -> bool:
        """Sample k is ``refine_delay`` after the detection of a contact whose first
        reaction, a retraction, still runs unchanged."""
        n = round(self.reaction.refine_delay / self.dt)
        return (
            n > 0
            and self.phase == Phase.REACTING
            and self._retraction is not None
            and self._segment is self._retraction[0]
            and k == self._contact_k + n
        )

    def _refine(self, k: int, line: np.ndarray) -> None:
        """Plan the running retraction again, from the current set-point, to eq. 15's
        target along the line of action of this sample, if the line's translation has
        grown since detection (its direction is then better known; a contact that has
        ended leaves a shrinking residual) and turns the retraction by less than 90 deg."""
        _, x_t, n0, at_detection = self._retraction
        if np.hypot(line[0], line[1]) < at_detection or float(direction(line) @ n0) <= 0.0:
            return
        target = self._segment.x1.copy()
        target[:2] = x_t + self.reaction.d_react * direction(line)
        sp = self.last
        self._plan(k, sp.x, target, sp.xd, sp.xdd)
        self._wrench = line.copy()
        self.events.append(
            Event(
                k,
                "line_refined",
                f"retraction along the line of action now, to {_fmt(self._segment.x1)}",
                target=_tuple(self._segment.x1),
            )
        )

    def _start_reaction(self, k, F, x, xd, cls: Classification | None, line) -> None:
        cfg = self.reaction
        strategy = cfg.strategy
        opening = strategy in ("structure_opening", "retraction_opening")
        retract = strategy in ("retraction", "retraction_opening", "retraction_measured")
        chain = None
        rotation = None
        if opening and self._delay_samples() > 0:
            retract = True  # the class of a later sample decides the opening
        elif opening:
            if cls is None:
                self.events.append(Event(k, "degraded", "no classification: retraction only"))
                retract = True
            elif not cls.clamping:
                retract = True  # a collision: only the retraction (the paper's III-C)
            else:
                rotation = self._opening(x, cls.chain, k)
                if rotation is None:
                    retract = True
                else:
                    chain = cls.chain
        start = self.last if self.last is not None else self._task_setpoint(k)
        target = start.x.copy()
        target[:2] = self._onset[:2]
        if retract:
            target[:2] = x[:2] + cfg.d_react * direction(line)
        if rotation is not None:
            target[2] = rotation
        if strategy == "retraction_measured":
            x0, xd0, xdd0 = x, xd, np.zeros(3)
        else:
            x0, xd0, xdd0 = start.x, start.xd, start.xdd
        self._plan(k, x0, target, xd0, xdd0)
        if retract:
            n0 = direction(line)
            self._retraction = (self._segment, x[:2].copy(), n0, float(np.hypot(*line[:2])))
        self._opened = chain
        self._mark_step(k, line)
        what = ("retraction" if retract else "") + (
            f"+opening of chain {chain + 1}" if chain is not None else ""
        )
        self.events.append(
            Event(
                k,
                "reaction_start",
                f"{what} to {_fmt(self._segment.x1)}",
                target=_tuple(self._segment.x1),
                chain=chain,
            )
        )

    def _inside(self, x: np.ndarray, target: np.ndarray) -> np.ndarray:
        """The target, or the farthest pose towards it from x that is in the workspace."""
        if self.kin is None or self.kin.in_workspace(target):
            return target
        lo, hi = 0.0, 1.0
        for _ in range(12):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.kin.in_workspace(x + mid * (target - x)) else (lo, mid)
        return x + lo * (target - x)

    def _plan(self, k: int, x0, target, xd0, xdd0) -> None:
        x0 = np.asarray(x0, dtype=float)
        wanted = np.asarray(target, dtype=float)
        target = self._inside(x0, wanted)
        short = np.linalg.norm(target[:2] - x0[:2]) < 0.2 * np.linalg.norm(wanted[:2] - x0[:2])
        if short and self._onset is not None:  # the workspace ends behind: back to the onset
            back = target.copy()
            back[:2] = self._onset[:2]
            target = self._inside(x0, back)
        self._segment = Segment(x0, target, self.reaction.limits, xd0, xdd0)
        self._seg_k0 = k  # x0 is the state of sample k: the set-point of k + 1 is dt on
        self.phase = Phase.REACTING

    def _escalate(self, k, F, x, xd, cls: Classification | None, line) -> None:
        """A contact after a reaction step: add the opening Alg. 1 now can, or the next
        step of the ladder once the last step has had its time."""
        cfg = self.reaction
        if (
            self.phase == Phase.REACTING
            and self._opened is None
            and self._steps == 0
            and self._delay_samples() == 0
            and cfg.strategy in ("structure_opening", "retraction_opening")
            and cls is not None
            and cls.clamping
            and cls.chain != self._ineffective_chain
        ):
            rotation = self._opening(x, cls.chain, k)
            if rotation is not None:
                target = self._segment.x1.copy()
                target[2] = rotation
                sp = self.last
                self._plan(k, sp.x, target, sp.xd, sp.xdd)
                self._opened = cls.chain
                self.events.append(
                    Event(
                        k,
                        "opening_added",
                        f"opening of chain {cls.chain + 1} to {_fmt(self._segment.x1)}",
                        target=_tuple(self._segment.x1),
                        chain=cls.chain,
                    )
                )
                return
        if (k - self._step_k) * self.dt < cfg.escalation_time:
            return
        if self._steps >= cfg.max_escalations:
            return
        self._steps += 1
        rung = (self._steps - 1) % 3
        if rung == 2 or (self.phase == Phase.ZERO_G and rung != 0):
            if self.phase != Phase.ZERO_G:
                self._enter_zero_g(k, line, x, f"escalation {self._steps}: contact persists")
                return
            rung = 0
        n = direction(line) if np.hypot(line[0], line[1]) > features.MIN_FORCE else np.zeros(2)
        target = x.copy()
        target[:2] = x[:2] + cfg.d_react * n
        what = "retraction"
        opened = None
        chain = (
            self._opened
            if self._opened is not None
            else (cls.chain if cls is not None and cls.clamping else None)
        )
        if rung == 1 and chain is not None:
            rotation = self._opening(x, chain, k)
            if rotation is not None:
                target[2] = rotation
                what = f"retraction+opening of chain {chain + 1}"
                opened = chain
        self._plan(k, x, target, np.zeros(3), np.zeros(3))
        self._mark_step(k, line)
        self.events.append(
            Event(
                k,
                "escalation",
                f"{self._steps}: contact persists, {what} to {_fmt(self._segment.x1)}",
                target=_tuple(self._segment.x1),
                chain=opened,
                step=self._steps,
            )
        )

    def _decide_opening(self, k: int, x: np.ndarray, cls: Classification | None) -> None:
        """The decision sample (classify_delay after detection): the class read now adds
        the opening of the classified chain to the running retraction, or nothing."""
        if cls is None:
            self.events.append(Event(k, "degraded", "no classification: retraction only"))
            return
        if not cls.clamping:
            return
        rotation = self._opening(x, cls.chain, k)
        if rotation is None:
            return
        target = self._segment.x1.copy()
        target[2] = rotation
        sp = self.last
        self._plan(k, sp.x, target, sp.xd, sp.xdd)
        self._opened = cls.chain
        self.events.append(
            Event(
                k,
                "opening_added",
                f"opening of chain {cls.chain + 1} to {_fmt(self._segment.x1)}",
                target=_tuple(self._segment.x1),
                chain=cls.chain,
            )
        )

    def elbow_gradient(self, x) -> np.ndarray:
        """dq_p,i/dx_r (3,) at pose x: the x_r column of the elbow rows of J_q,x."""
        if self.kin is None:
            raise RuntimeError("structure opening needs the planner's kinematics")
        return features.elbow_gradient(
            kin=self.kin, cfg=self.kin.inverse(np.asarray(x), check=False)
        )

    def _outside(self, x_hold: np.ndarray) -> bool:
        """The hold is not deeper in the contact than its onset: to first order, it has not
        moved against the line of action n of the latest reaction step (or refinement),
        n_t . (x_hold,t - x_onset,t) >= 0."""
        if self._onset is None or self._wrench is None:
            return True
        return float(self._wrench[:2] @ (x_hold[:2] - self._onset[:2])) >= -1e-9

    def _dwell_samples(self) -> int:
        return max(1, math.ceil(self.reaction.dwell / self.dt - 1e-9))

    def _setpoint(self, nxt: int, F: np.ndarray, x: np.ndarray, det: Detection) -> Setpoint:
        cfg = self.reaction
        if self.phase == Phase.TASK:
            sp = self._task_setpoint(nxt)
            return sp if cfg.strategy == "none" else self._lead_limited(sp, x)
        if self.phase == Phase.REACTING:
            t = (nxt - self._seg_k0) * self.dt
            xs, xds, xdds = self._segment.at(t)
            if t >= self._segment.duration:
                self.phase = Phase.HOLDING
                self._hold = Setpoint(nxt, xs, np.zeros(3), np.zeros(3), self.reduced)
                self._quiet = 0
            return Setpoint(nxt, xs, xds, xdds, self.reduced)
        # ZERO_G, HOLDING or WAIT_RESUME: hold, count quiet samples, release, resume
        if self.phase == Phase.ZERO_G:
            self._hold = Setpoint(nxt, x.copy(), np.zeros(3), np.zeros(3), Impedance(Mode.ZERO_G))
        if self.phase in (Phase.ZERO_G, Phase.HOLDING):
            self._quiet = self._quiet + 1 if det.quiet else 0
            if self._quiet >= self._dwell_samples() and self._outside(self._hold.x):
                if self.phase == Phase.ZERO_G:  # hold where zero-g left the robot
                    self._hold = Setpoint(nxt, x.copy(), np.zeros(3), np.zeros(3), self.nominal)
                self.phase = Phase.WAIT_RESUME
                self.events.append(
                    Event(nxt - 1, "released", f"quiet for {cfg.dwell} s, hold outside the onset")
                )
        elif self.phase == Phase.WAIT_RESUME and self._resume_requested and det.quiet:
            self._resume_requested = False
            self._zero_g_tried = False
            remaining = self._remaining_waypoints(self._react_k)
            self.task = TaskTrajectory(self._hold.x, remaining, self.limits)
            self.task_k0 = nxt
            self.phase = Phase.TASK
            self._segment = None
            self._history = [self._hold.x.copy()]
            self.events.append(
                Event(
                    nxt - 1,
                    "resumed",
                    f"{len(remaining)} waypoints left",
                    waypoints=len(remaining),
                )
            )
            return self._task_setpoint(nxt)
        h = self._hold
        return Setpoint(nxt, h.x.copy(), np.zeros(3), np.zeros(3), h.impedance)

    def _lead_limited(self, sp: Setpoint, x: np.ndarray) -> Setpoint:
        """The task set-point, its translation at most max_lead from the measured pose."""
        lead = sp.x[:2] - x[:2]
        n = float(np.hypot(lead[0], lead[1]))
        limit = self.reaction.max_lead
        if n <= limit:
            return sp
        xs = sp.x.copy()
        xs[:2] = x[:2] + lead * (limit / n)
        return Setpoint(sp.stamp_sample, xs, sp.xd, sp.xdd, sp.impedance)


def _tuple(v) -> tuple[float, ...]:
    return tuple(float(a) for a in v)


def _fmt(v) -> str:
    return "[" + ", ".join(f"{float(a):.4g}" for a in v) + "]"
