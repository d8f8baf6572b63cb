"""Reactive motion planner (paper Alg. 1), pure core.

The planner runs once per sample k on the observer's estimate of sample k and plans the
desired state of sample k + 1 (a fixed delay of one sample, the same in lockstep and in
real time). For now it follows the task (Alg. 1 line 23); the reaction branches slot in
through :meth:`ReactivePlanner.react`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from prr_control.impedance import NOMINAL_STIFFNESS, Impedance, Mode

from .trajectory import Limits, TaskTrajectory


@dataclasses.dataclass
class Setpoint:
    """Desired platform state for one sample and the controller's impedance."""

    stamp_sample: int
    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray
    impedance: Impedance


class ReactivePlanner:
    """Plays the task; reaction strategies extend :meth:`react`."""

    DELAY_SAMPLES = 1

    def __init__(
        self,
        start,
        waypoints,
        limits: Limits,
        dt: float,
        stiffness=NOMINAL_STIFFNESS,
        damping_ratio=(1.0, 1.0, 1.0),
    ):
        self.task = TaskTrajectory(start, waypoints, limits)
        self.dt = float(dt)
        self.nominal = Impedance(Mode.NORMAL, tuple(stiffness), tuple(damping_ratio)).validated()
        self.task_time = 0.0

    def initial(self, k: int = 0) -> Setpoint:
        """The set-point of the first sample (before any estimate exists)."""
        return self._task_setpoint(k)

    def _task_setpoint(self, k: int) -> Setpoint:
        x, xd, xdd = self.task.at(k * self.dt)
        return Setpoint(k, x, xd, xdd, self.nominal)

    def react(self, k: int, F_ext: np.ndarray, x: np.ndarray) -> Setpoint | None:
        """Reaction branches of Alg. 1 (lines 1-21); None means follow the task."""
        return None

    def step(self, k: int, F_ext, x) -> Setpoint:
        """Plan the set-point of sample k + 1 from the estimate of sample k."""
        sp = self.react(k, np.asarray(F_ext, dtype=float), np.asarray(x, dtype=float))
        return sp if sp is not None else self._task_setpoint(k + self.DELAY_SAMPLES)
