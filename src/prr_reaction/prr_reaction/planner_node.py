"""ROS node ``reactive_planner``: Alg. 1, the desired platform trajectory one sample ahead.

On the observer's estimate of sample k (``EST_ESTIMATE``: pose, twist, F^_ext and the
detection residuals, stamped k) it publishes the set-point of sample k + 1 on ``DESIRED_TRAJECTORY``: pose, twist,
acceleration and the controller's mode and stiffness in one message. The planner adds
one sample of delay (the same in lockstep and real time); on its first estimate it also
sends the set-point of that sample so the controller can start.

The classification it uses is the classifier's for sample k - 1. It waits for it only
when the estimate starts a reaction that needs it (structure opening). ``sync``:

- ``lockstep``: it waits for as long as the classifier is alive by DDS liveliness
  (:mod:`prr_runtime.liveness`), so a loaded host changes no result; a classifier gone for
  ``classifier_timeout`` wall s is declared lost, and the planner plans a retraction only
  and says so once, until the classifier is back. Its own set-point writer stays alive
  only while the observer is, so the controller waiting on it sees a dead observer too;
- ``latest`` (real time): it waits at most ``classifier_timeout``; a classifier silent
  for longer than that while estimates flow is declared lost at once. Decisions go out on ``PLANNER_EVENTS``; the service
``RESUME_SERVICE`` (std_srvs/Trigger) continues the task after a reaction.

The task is the node's own: ``start_pose`` and ``waypoints`` ([x m, y m, x_r deg], the
waypoints flat in threes; none: hold the start pose) and the trajectory limits ``speed``,
``angular_speed_deg``, ``acceleration`` and ``jerk``; the default start pose is the
robot's home pose. The reaction is its reaction parameters. Bring-up sets both from a
scenario (:func:`prr_reaction.task.planner_parameters`).
"""

from __future__ import annotations

import dataclasses
import math
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_srvs.srv import Trigger

from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_msgs_py import convert, topics, wire
from prr_msgs_py.commands import NOMINAL_STIFFNESS
from prr_reaction.classification import Classification
from prr_reaction.classifier_gate import ClassifierGate
from prr_reaction.detection import DETECTION_MODES
from prr_reaction.planner import (
    LIMIT_KEYS,
    LIMIT_RANGES,
    LINES_OF_ACTION,
    STRATEGIES,
    ReactionConfig,
    ReactivePlanner,
    Setpoint,
    reaction_from_dict,
)
from prr_reaction.planner_ranges import PLANNER_RANGES
from prr_reaction.task import (
    DEFAULT_ACCELERATION,
    DEFAULT_ANGULAR_SPEED_DEG,
    DEFAULT_JERK,
    DEFAULT_SPEED,
    path_problem,
    pose_from_deg,
    pose_problem,
    pose_to_deg,
    shown,
    task_from_values,
)
from prr_reaction.trajectory import task_limits
from prr_runtime.gate import Admit
from prr_runtime.liveness import Liveliness
from prr_runtime.node_tools import (
    FaultCounter,
    InputWatch,
    ParameterError,
    assert_while,
    declare,
    declare_flat,
    diagnostics,
    input_watch,
    log_sink,
    publisher,
    run_node,
    sample_gate,
    source_guard,
    subscription,
)

D = ReactionConfig()
LIMIT_UNITS = {"speed": "m/s", "acceleration": "m/s^2", "jerk": "m/s^3"}


def _floats(v) -> tuple[float, ...]:
    return tuple(float(a) for a in v)


LIVE = {  # node parameter: (ReactionConfig field, conversion)
    "eps_r": ("eps_r", _floats),
    "eps_g": ("eps_g", _floats),
    "d_react": ("d_react", float),
    "gamma_deg": ("gamma", lambda v: math.radians(float(v))),
    "reaction_stiffness": ("reaction_stiffness", _floats),
    "release": ("release", _floats),
    "dwell": ("dwell", float),
    "escalation_time": ("escalation_time", float),
    "max_escalations": ("max_escalations", int),
    "min_opening_deg": ("min_opening", lambda v: math.radians(float(v))),
    "onset_lookback": ("onset_lookback", float),
    "max_lead": ("max_lead", float),
    "classify_delay": ("classify_delay", float),
    "line_of_action": ("line_of_action", str),
    "refine_delay": ("refine_delay", float),
    "reaction_speed": ("limits.speed", float),
    "reaction_acceleration": ("limits.acceleration", float),
    "reaction_jerk": ("limits.jerk", float),
    "detection_mode": ("detection.mode", str),
    "detection_wrench": ("detection.wrench", _floats),
    "detection_joint": ("detection.joint", _floats),
    "detection_speed_gain": ("detection.speed_gain", float),
    "detection_accel_gain": ("detection.accel_gain", float),
    "detection_accel_memory": ("detection.accel_memory", float),
    "detection_friction_gain": ("detection.friction_gain", float),
    "detection_friction_width": ("detection.friction_width", float),
    "detection_friction_memory": ("detection.friction_memory", float),
    "detection_release_ratio": ("detection.release_ratio", float),
}


class PlannerNode(Node):
    """Thin adapter around :class:`ReactivePlanner`."""

    def __init__(self, **kwargs):
        super().__init__("reactive_planner", **kwargs)
        self._staged: dict = {}  # live parameters of the set being applied
        params = load_params()
        start_deg = declare(
            self,
            "start_pose",
            pose_to_deg(params.home_pose),
            "start pose [x m, y m, x_r deg] (default: the robot's home pose)",
            -180.0,
            180.0,
        )
        waypoints = declare_flat(
            self, "waypoints", 3, "task waypoints [x m, y m, x_r deg, ...] (none: hold)"
        )
        speed = declare(self, "speed", DEFAULT_SPEED, "task speed (m/s)", *PLANNER_RANGES["speed"])
        angular_speed = declare(
            self,
            "angular_speed_deg",
            DEFAULT_ANGULAR_SPEED_DEG,
            "task rotation speed (deg/s)",
            *PLANNER_RANGES["angular_speed_deg"],
        )
        acceleration = declare(
            self,
            "acceleration",
            DEFAULT_ACCELERATION,
            "task acceleration limit (m/s^2)",
            *PLANNER_RANGES["acceleration"],
        )
        jerk = declare(
            self, "jerk", DEFAULT_JERK, "task jerk limit (m/s^3)", *PLANNER_RANGES["jerk"]
        )
        strategy = declare(
            self,
            "strategy",
            D.strategy,
            "reaction strategy",
            choices=STRATEGIES,
        )
        stiffness = declare(
            self, "stiffness", list(NOMINAL_STIFFNESS), "nominal K_d (N/m, N/m, N m/rad)", 0.0, 1e5
        )
        damping = declare(self, "damping_ratio", [1.0, 1.0, 1.0], "D_xi per axis", 0.01, 10.0)
        self.dt_ns = declare(
            self, "sample_time_ns", 1_000_000, "sample time (ns)", 1, 1_000_000_000
        )
        base = {
            "eps_r": declare(
                self,
                "eps_r",
                list(D.eps_r),
                "reaction thresholds (N, N, N m)",
                *PLANNER_RANGES["eps_r"],
                apply=self._live("eps_r"),
            ),
            "eps_g": declare(
                self,
                "eps_g",
                list(D.eps_g),
                "zero-g thresholds (N, N, N m), > eps_r",
                *PLANNER_RANGES["eps_g"],
                apply=self._live("eps_g"),
            ),
            "d_react": declare(
                self,
                "d_react",
                D.d_react,
                "retraction distance (m)",
                *PLANNER_RANGES["d_react"],
                apply=self._live("d_react"),
            ),
            "gamma_deg": declare(
                self,
                "gamma_deg",
                math.degrees(D.gamma),
                "structure opening |gamma| (deg)",
                *PLANNER_RANGES["gamma_deg"],
                apply=self._live("gamma_deg"),
            ),
            "reaction_stiffness": declare(
                self,
                "reaction_stiffness",
                list(D.reaction_stiffness),
                "K~ during a reaction",
                *PLANNER_RANGES["reaction_stiffness"],
                apply=self._live("reaction_stiffness"),
            ),
            "release": declare(
                self,
                "release",
                list(D.release),
                "release thresholds (N, N, N m)",
                *PLANNER_RANGES["release"],
                apply=self._live("release"),
            ),
            "dwell": declare(
                self,
                "dwell",
                D.dwell,
                "s quiet before waiting for resume",
                *PLANNER_RANGES["dwell"],
                apply=self._live("dwell"),
            ),
            "escalation_time": declare(
                self,
                "escalation_time",
                D.escalation_time,
                "s a contact may last after a reaction step before the next",
                *PLANNER_RANGES["escalation_time"],
                apply=self._live("escalation_time"),
            ),
            "max_escalations": declare(
                self,
                "max_escalations",
                D.max_escalations,
                "escalation steps per contact",
                *PLANNER_RANGES["max_escalations"],
                apply=self._live("max_escalations"),
            ),
            "min_opening_deg": declare(
                self,
                "min_opening_deg",
                math.degrees(D.min_opening),
                "least elbow opening of structure opening, else retraction is added (deg)",
                *PLANNER_RANGES["min_opening_deg"],
                apply=self._live("min_opening_deg"),
            ),
            "onset_lookback": declare(
                self,
                "onset_lookback",
                D.onset_lookback,
                "s before detection of the onset pose",
                *PLANNER_RANGES["onset_lookback"],
                apply=self._live("onset_lookback"),
            ),
            "max_lead": declare(
                self,
                "max_lead",
                D.max_lead,
                "task set-point lead limit (m)",
                *PLANNER_RANGES["max_lead"],
                apply=self._live("max_lead"),
            ),
            "classify_delay": declare(
                self,
                "classify_delay",
                D.classify_delay,
                "s after detection of the sample whose class decides the opening (0: before)",
                *PLANNER_RANGES["classify_delay"],
                apply=self._live("classify_delay"),
            ),
            "line_of_action": declare(
                self,
                "line_of_action",
                D.line_of_action,
                "retraction direction: auto (the detecting signal: F^_fast with residual detection,"
                " F^_ext with per_axis) | residual (F^_fast, ours) | estimate (F^_ext, the"
                " paper's)",
                choices=LINES_OF_ACTION,
                apply=self._live("line_of_action"),
            ),
            "refine_delay": declare(
                self,
                "refine_delay",
                D.refine_delay,
                "s after detection when the first retraction follows the line of action again"
                " (0: never)",
                *PLANNER_RANGES["refine_delay"],
                apply=self._live("refine_delay"),
            ),
        }
        for name, field in LIMIT_KEYS.items():
            base[name] = declare(
                self,
                name,
                getattr(D.limits, field),
                f"reaction trajectory {field} limit ({LIMIT_UNITS[field]})",
                *LIMIT_RANGES[field],
                apply=self._live(name),
            )
        DD = D.detection
        detection = {
            "mode": declare(
                self,
                "detection_mode",
                DD.mode,
                "contact test",
                choices=DETECTION_MODES,
                apply=self._live("detection_mode"),
            ),
            "wrench": declare(
                self,
                "detection_wrench",
                list(DD.wrench),
                "residual thresholds of F^_fast (N, N, N m)",
                *PLANNER_RANGES["detection_wrench"],
                apply=self._live("detection_wrench"),
            ),
            "joint": declare(
                self,
                "detection_joint",
                list(DD.joint),
                "residual thresholds of tau^_fast at the active joints (N m)",
                *PLANNER_RANGES["detection_joint"],
                apply=self._live("detection_joint"),
            ),
            "speed_gain": declare(
                self,
                "detection_speed_gain",
                DD.speed_gain,
                "threshold growth per m/s of platform speed",
                *PLANNER_RANGES["detection_speed_gain"],
                apply=self._live("detection_speed_gain"),
            ),
            "accel_gain": declare(
                self,
                "detection_accel_gain",
                DD.accel_gain,
                "threshold growth per m/s^2 of desired acceleration",
                *PLANNER_RANGES["detection_accel_gain"],
                apply=self._live("detection_accel_gain"),
            ),
            "accel_memory": declare(
                self,
                "detection_accel_memory",
                DD.accel_memory,
                "s the acceleration envelope of the thresholds decays with",
                *PLANNER_RANGES["detection_accel_memory"],
                apply=self._live("detection_accel_memory"),
            ),
            "friction_gain": declare(
                self,
                "detection_friction_gain",
                DD.friction_gain,
                "threshold growth at a joint at rest",
                *PLANNER_RANGES["detection_friction_gain"],
                apply=self._live("detection_friction_gain"),
            ),
            "friction_width": declare(
                self,
                "detection_friction_width",
                DD.friction_width,
                "rad/s joint speed above which the growth at rest is 0",
                *PLANNER_RANGES["detection_friction_width"],
                apply=self._live("detection_friction_width"),
            ),
            "friction_memory": declare(
                self,
                "detection_friction_memory",
                DD.friction_memory,
                "s the at-rest envelope of the thresholds decays with",
                *PLANNER_RANGES["detection_friction_memory"],
                apply=self._live("detection_friction_memory"),
            ),
            "release_ratio": declare(
                self,
                "detection_release_ratio",
                DD.release_ratio,
                "quiet below this fraction of the thresholds",
                *PLANNER_RANGES["detection_release_ratio"],
                apply=self._live("detection_release_ratio"),
            ),
        }
        self.cls_timeout = declare(
            self,
            "classifier_timeout",
            0.2,
            "wall s to wait for a needed classification (lockstep: with the classifier gone)",
            1e-3,
            10.0,
        )
        self.lockstep = (
            declare(
                self,
                "sync",
                "lockstep",
                "waiting for the classifier",
                choices=("lockstep", "latest"),
            )
            == "lockstep"
        )
        try:
            start = pose_from_deg(start_deg, "start_pose")
            task = task_from_values(
                waypoints or start_deg, speed, angular_speed, acceleration, jerk, where="task"
            )
        except ValueError as exc:
            raise ParameterError(f"parameter {exc}") from exc
        kin = Kinematics(params)
        problem = pose_problem(kin, start)
        if problem is not None:
            raise ParameterError(
                f"parameter 'start_pose' {shown(start)} is outside the workspace: {problem}"
            )
        problem = path_problem(kin, start, task)
        if problem is not None:
            raise ParameterError(f"parameter 'waypoints': {problem}")
        try:
            reaction = reaction_from_dict({**base, "detection": detection, "strategy": strategy})
        except ValueError as exc:
            raise ParameterError(f"reaction parameters: {exc}") from exc
        self.planner = ReactivePlanner(
            start,
            task.waypoints,
            task_limits(task),
            self.dt_ns * 1e-9,
            stiffness,
            damping,
            reaction=reaction,
            kinematics=kin,
        )
        self.faults = FaultCounter(self.get_logger())
        diagnostics(
            self,
            "prr_reaction/reactive_planner",
            self.faults,
            lambda: {
                "phase": self.planner.phase.value,
                "events": len(self.planner.events),
                "last_stamp_ns": self.last,
                "detector_ratio": (
                    f"{self.planner.last_detection.ratio:.3f}"
                    if self.planner.last_detection is not None
                    else ""
                ),
                "classifier_up": self.cls.up,
            },
        )
        self.gate = sample_gate(self, self.faults)
        self.cls_gate = sample_gate(self, self.faults)
        self.cls = ClassifierGate(
            self.lockstep,
            self.cls_timeout,
            log=log_sink(self),
        )
        self.last = -1
        self.started = False
        self.sent: list[Setpoint] = []
        self.n_events = 0
        now = time.monotonic()
        self.observer_live = Liveliness([topics.EST_ESTIMATE], now)
        self.classifier_live = Liveliness([topics.CLASSIFICATION], now)
        self.pub = publisher(self, topics.DESIRED_TRAJECTORY, asserted=True)
        assert_while(self, [self.pub], lambda: not self.lockstep or self.observer_live.alive())
        self.pub_events = publisher(self, topics.PLANNER_EVENTS)
        subscription(
            self,
            topics.EST_ESTIMATE,
            self.on_estimate,
            raw=True,
            liveliness=self.observer_live,
            guard=source_guard(
                self, topics.EST_ESTIMATE, "expected_estimate_publisher", "momentum_observer"
            ),
        )
        subscription(
            self,
            topics.CLASSIFICATION,
            self.on_classification,
            raw=True,
            liveliness=self.classifier_live,
            guard=source_guard(
                self,
                topics.CLASSIFICATION,
                "expected_classification_publisher",
                "clamping_classifier",
            ),
        )
        self.create_service(Trigger, topics.RESUME_SERVICE, self.on_resume)
        self.create_timer(
            0.005, self.check_classifier, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self.cls_watch = InputWatch(
            self.get_logger(),
            "the classifier's classifications",
            self.cls_timeout,
            "structure opening unavailable: retraction only until they are back",
        )
        self.watch = input_watch(
            self, "the observer's estimates", "no set-points: the controller goes to its safe state"
        )
        self.get_logger().info(
            f"task of {len(task.waypoints)} waypoints, strategy {reaction.strategy}, eps_r {list(reaction.eps_r)}, "
            f"eps_g {list(reaction.eps_g)}: {self.planner.task.duration:.3f} s; delay 1 sample, "
            "classification 1 sample older"
        )

    # ------------------------------------------------------------------ inputs
    def on_estimate(self, data) -> None:
        """Plan on the estimate of one sample (serialized ``prr_msgs/Estimate``)."""
        try:
            est = wire.read_estimate(data)
        except convert.MessageError as exc:
            self.faults("rejected estimate", str(exc))
            return
        if self.gate.admit(est.stamp_ns, "estimate", count_stale=False) is Admit.FUTURE:
            return
        self.watch.seen(est.stamp_ns)
        self.on_sample(est.stamp_ns, (est.F, est.x, est.xd, est.F_fast, est.tau_fast, est.qd))

    def on_classification(self, msg) -> None:
        """Store a classification; plan a sample that was waiting for it."""
        fast = wire.read_classification(msg)  # the classifier's bytes: from their slots
        try:
            stamp, clamping, p, chain, p_chain = fast or convert.classification_from_msg(
                wire.CLASSIFICATION.message(msg)
            )
        except convert.MessageError as exc:
            self.faults("rejected classification", str(exc))
            return
        if self.cls_gate.admit(stamp, "classification", count_stale=False) is Admit.FUTURE:
            return
        k = stamp // self.dt_ns
        self.cls_watch.seen(stamp)
        self.plan_all(self.cls.classification(Classification(k, clamping, p, chain, p_chain)))

    def check_classifier(self) -> None:
        """A needed classification that does not come in time: plan without it (and say
        when the estimates stop)."""
        self.watch.check()
        now = time.monotonic()
        if self.lockstep:
            plans = self.cls.check(now, self.started, gone_for=self.classifier_live.gone_for(now))
        else:
            last_estimate = self.watch.last_wall
            flow = last_estimate is not None and now - last_estimate < self.cls_timeout
            silent = flow and self.cls.waiting is None and self.cls_watch.check()
            plans = self.cls.check(now, self.started, estimates_flow=flow, silent=silent)
        self.plan_all(plans)

    def _live(self, name: str):
        """The setter of a reaction parameter while the node runs: it stages the value;
        :meth:`_prr_commit` takes all values of one set together."""

        def apply(value) -> None:
            self._staged[name] = value

        return apply

    def _prr_commit(self) -> None:
        """The planner's reaction with the staged fields replaced, checked as at start-up
        (ValueError refuses the whole set; a hold keeps its impedance until the next
        reaction step)."""
        staged, self._staged = self._staged, {}
        cfg = self.planner.reaction
        top, det, lim = {}, {}, {}
        for name, value in staged.items():
            field, conv = LIVE[name]
            if field.startswith("detection."):
                det[field[len("detection.") :]] = conv(value)
            elif field.startswith("limits."):
                lim[field[len("limits.") :]] = conv(value)
            else:
                top[field] = conv(value)
        new = dataclasses.replace(
            cfg,
            detection=dataclasses.replace(cfg.detection, **det),
            limits=dataclasses.replace(cfg.limits, **lim),
            **top,
        )
        self.planner.configure(new)
        self.get_logger().info(f"applied {', '.join(f'{k} = {v}' for k, v in staged.items())}")

    def close(self) -> None:
        """At shutdown (before the node is destroyed): free the planner's trajectories, so
        that none is alive when the interpreter exits."""
        self.planner.release()

    def on_resume(self, request, response):
        """std_srvs/Trigger: continue the task after a reaction."""
        response.success = self.planner.resume()
        response.message = (
            "resuming the task" if response.success else f"not waiting ({self.planner.phase.value})"
        )
        return response

    # ------------------------------------------------------------------ planning
    def on_sample(self, stamp: int, est: tuple) -> None:
        """A complete estimate of one sample: F^_ext, x, xd, F^_fast, tau^_fast, qd."""
        if stamp == self.last:  # a re-sent sample (start-up handshake): answer again
            for sp in self.sent:
                self.publish(sp)
            return
        k = stamp // self.dt_ns
        if stamp < self.last or self.cls.is_stale(k):
            self.faults("stale estimate ignored", f"stamp {stamp} ns after {self.last} ns")
            return

        def needs() -> bool:
            return self.planner.needs_classification(est[0], est[2], est[3], est[4], k, est[5])

        self.plan_all(self.cls.sample(k, est, needs, self.started, time.monotonic()))

    def plan_all(self, plans) -> None:
        """Plan the samples the classifier gate releases, in order."""
        for k, est, cls in plans:
            self.plan(k, est, cls)

    def plan(self, k: int, est: tuple, cls) -> None:
        """Run Alg. 1 on sample k and publish the set-point of k + 1."""
        self.last = k * self.dt_ns
        self.sent = [] if self.started else [self.planner.initial(k)]
        self.started = True
        try:
            F, x, xd, F_fast, tau_fast, qd = est
            self.sent.append(self.planner.step(k, F, x, xd, cls, F_fast, tau_fast, qd))
        except ValueError as exc:
            self.faults("planner cannot plan", str(exc))
            self.sent = []
            return
        for sp in self.sent:
            self.publish(sp)
        for ev in self.planner.events[self.n_events :]:
            self.pub_events.publish(
                convert.event_to_msg(
                    ev.sample * self.dt_ns,
                    ev.kind,
                    ev.detail,
                    target=ev.target,
                    wrench=ev.wrench,
                    ratio=ev.ratio,
                    chain=ev.chain,
                    opening=ev.opening,
                    step=ev.step,
                    waypoints=ev.waypoints,
                )
            )
            self.get_logger().info(f"sample {ev.sample}: {ev.kind} {ev.detail}")
        self.n_events = len(self.planner.events)

    def publish(self, sp: Setpoint) -> None:
        """Send one set-point stamped with the sample it is for."""
        imp = sp.impedance
        self.pub.publish(
            wire.setpoint_to_raw(
                sp.stamp_sample * self.dt_ns,
                sp.x,
                sp.xd,
                sp.xdd,
                (int(imp.mode), imp.stiffness, imp.damping_ratio),
            )
        )


def main(args=None) -> int:
    """Entry point of ``ros2 run prr_reaction reactive_planner``."""
    return run_node(PlannerNode, args=args)


if __name__ == "__main__":
    raise SystemExit(main())
