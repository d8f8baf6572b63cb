"""The fast in-process loop: plant, observer, planner and controller cores, no ROS.

It runs the same discrete-time block diagram as the ROS graph in lockstep, sample by
sample: the plant measures sample k; the observer estimates from it; the planner plans
the set-point of sample k + 1 from that estimate (one sample of delay); the controller
commands sample k from the measurement of k and the set-point planned for k; the plant
steps. The ROS graph reproduces this loop's numbers exactly.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from prr_control.impedance import ImpedanceController
from prr_control.setpoint_sync import LOCKSTEP, SetpointSync
from prr_estimation.observer import MomentumObserver
from prr_model.params import RobotParams, load_params
from prr_msgs_py.commands import Mode
from prr_reaction.classification import Classification
from prr_reaction.classifier_gate import ClassifierGate
from prr_reaction.planner import ReactivePlanner, Setpoint, reaction_from_dict
from prr_reaction.trajectory import task_limits
from prr_sim.plant import Plant, Realism
from prr_sim.scenario import Scenario


@dataclasses.dataclass
class LoopLog:
    """Per-sample records of a run (row k = sample k), SI units."""

    t: np.ndarray
    x_true: np.ndarray  # (n, 3) plant pose
    x_est: np.ndarray  # (n, 3) observer pose
    F_est: np.ndarray  # (n, 3) observer F^_ext
    f_contact: np.ndarray  # (n,) contact force magnitude at the partner's sensor
    x_d: np.ndarray  # (n, 3) set-point used by the controller
    tau: np.ndarray  # (n, 3) commanded torques
    mode: np.ndarray  # (n,) controller mode used
    loop_error: np.ndarray  # (n,)


class InProcessLoop:
    """Plant + observer + planner + controller of a scenario in one process."""

    def __init__(
        self,
        scenario: Scenario,
        params: RobotParams | None = None,
        model_params: RobotParams | None = None,
        realism: Realism | None = None,
        observer: MomentumObserver | None = None,
        controller: ImpedanceController | None = None,
        planner: ReactivePlanner | None = None,
        classifier=None,
    ):
        self.scenario = scenario
        self.params = params or load_params()
        model = model_params or self.params
        self.plant = Plant(
            self.params, realism if realism is not None else scenario.realism, scenario.partner
        )
        self.plant.reset(scenario.start_pose)
        self.observer = observer or MomentumObserver(model)
        self.controller = controller or ImpedanceController(model)
        self.planner = planner or ReactivePlanner(
            scenario.start_pose,
            scenario.task.waypoints,
            task_limits(scenario.task),
            self.plant.dt,
            reaction=reaction_from_dict(scenario.reaction),
            kinematics=self.observer.kin,
        )
        self.classifier = classifier
        if classifier is not None:
            classifier.reset()  # a new run: no raw inputs of another run's samples
        self.classification: Classification | None = None  # of the previous sample
        self.k = 0
        self.setpoint: Setpoint = self.planner.initial(0)
        # the controller node's pairing of joint states and set-points (sample numbers)
        self.pairing = SetpointSync(LOCKSTEP, timeout=0.0, startup_timeout=0.0)
        # and the planner node's wait for a needed classification
        self.cls_gate = ClassifierGate(lockstep=True, timeout=0.0)

    def step(self):
        """One sample; returns (measurement, observer output, control output)."""
        meas = self.plant.measure()
        obs = self.observer.update(meas.q, meas.qd, meas.tau)
        qd = obs.qd
        k, est = self.k, (obs.F_ext, obs.x, obs.xd, obs.F_fast, obs.tau_fast, qd)
        self.cls_gate.up = self.classifier is not None  # no classifier: nothing to wait for

        def needs() -> bool:
            return self.planner.needs_classification(
                obs.F_ext, obs.xd, obs.F_fast, obs.tau_fast, k, qd
            )

        # the class of k - 1 is in hand here, so the gate plans sample k now, as in the graph
        ((_, _, cls),) = self.cls_gate.sample(k, est, needs, started=k > 0, now=0.0)
        nxt = self.planner.step(k, obs.F_ext, obs.x, obs.xd, cls, obs.F_fast, obs.tau_fast, qd)
        if self.classifier is not None:
            self.classification = self.classifier.classify(k, obs.F_ext, obs.x, obs.xd, obs.F_fast)
            self.cls_gate.classification(self.classification)
        self.pairing.store(self.k, self.setpoint, 0.0)
        sp = self.pairing.joint_state(self.k, meas.q, meas.qd, 0.0).setpoint
        out = self.controller.command(meas.q, meas.qd, sp.x, sp.xd, sp.xdd, sp.impedance)
        self.plant.step(out.tau)
        self.setpoint = nxt
        self.k += 1
        return meas, obs, out

    def run(self, duration: float | None = None) -> LoopLog:
        """Run for ``duration`` s of simulated time (default: the scenario's)."""
        n = round((self.scenario.duration if duration is None else duration) / self.plant.dt)
        rec = {k: [] for k in ("t", "x_true", "x_est", "F_est", "f", "x_d", "tau", "mode", "loop")}
        for _ in range(n):
            gt = self.plant.ground_truth()
            rec["t"].append(self.plant.time)
            rec["x_true"].append(gt.pose)
            rec["f"].append(gt.sensor.magnitude if gt.sensor is not None else 0.0)
            rec["loop"].append(gt.loop_error)
            rec["x_d"].append(self.setpoint.x)
            _, obs, out = self.step()
            rec["x_est"].append(obs.x)
            rec["F_est"].append(obs.F_ext)
            rec["tau"].append(out.tau)
            rec["mode"].append(int(out.mode))
        a = {k: np.array(v) for k, v in rec.items()}
        return LoopLog(
            t=a["t"],
            x_true=a["x_true"],
            x_est=a["x_est"],
            F_est=a["F_est"],
            f_contact=a["f"],
            x_d=a["x_d"],
            tau=a["tau"],
            mode=a["mode"],
            loop_error=a["loop"],
        )


def compile_cores(samples: int = 3) -> float:
    """Compile (or load from numba's cache) every compiled core by running the loop.

    The first call of a compiled core in a fresh install takes seconds; ``make build``
    runs this once so that nodes start in well under a second. Returns the wall s taken.
    """
    import time

    from prr_reaction.classifier import ContactClassifier
    from prr_sim.scenario import load_scenario

    t0 = time.monotonic()
    loop = InProcessLoop(load_scenario("platform_collision"))
    loop.classifier = ContactClassifier.load(loop.observer.kin)
    for _ in range(samples):
        loop.step()
    m, sp = loop.plant.measure(), loop.setpoint
    zero_g = dataclasses.replace(sp.impedance, mode=Mode.ZERO_G)
    loop.controller.command(m.q, m.qd, sp.x, sp.xd, sp.xdd, zero_g)
    return time.monotonic() - t0


if __name__ == "__main__":
    print(f"compiled cores in {compile_cores():.1f} s")
