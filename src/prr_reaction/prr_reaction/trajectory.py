"""Jerk-limited platform trajectories with ruckig (task segments and reactions).

A segment moves the platform on a straight line in the plane (path parameter s, so the
translational speed limit is on |xdot_t|, not per axis) and turns x_r at the same time;
ruckig synchronises the two DOFs. Poses in (m, m, rad), time in s.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory

DEFAULT_ANGULAR_SPEED_DEG = 60.0
"""The default rotational speed limit (deg/s)."""


@dataclasses.dataclass(frozen=True)
class Limits:
    """Kinematic limits: translational (m/s, m/s^2, m/s^3) and rotational (rad/s...)."""

    speed: float = 0.25
    acceleration: float = 2.0
    jerk: float = 100.0
    angular_speed: float = np.deg2rad(DEFAULT_ANGULAR_SPEED_DEG)
    angular_acceleration: float = np.deg2rad(600.0)
    angular_jerk: float = np.deg2rad(30000.0)

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"trajectory limit {f.name} must be positive, got {v}")


def task_limits(t) -> Limits:
    """Trajectory limits of a task (:class:`prr_reaction.task.Task`: speed m/s,
    acceleration m/s^2, jerk m/s^3, angular_speed rad/s)."""
    return Limits(
        speed=t.speed, acceleration=t.acceleration, jerk=t.jerk, angular_speed=t.angular_speed
    )


class Segment:
    """One jerk-limited move from a start state to a target pose.

    The start may move (velocity/acceleration given), e.g. a reaction planned from the
    current desired state; its velocity is decomposed along the line of motion, and the
    perpendicular part is braked by a second ruckig DOF.
    """

    def __init__(self, x0, x1, limits: Limits, xd0=None, xdd0=None):
        self.x0 = np.asarray(x0, dtype=float)
        self.x1 = np.asarray(x1, dtype=float)
        xd0 = np.zeros(3) if xd0 is None else np.asarray(xd0, dtype=float)
        xdd0 = np.zeros(3) if xdd0 is None else np.asarray(xdd0, dtype=float)
        d = self.x1[:2] - self.x0[:2]
        L = float(np.linalg.norm(d))
        self.u = d / L if L > 1e-12 else _direction(xd0[:2])
        self.n = np.array([-self.u[1], self.u[0]])
        inp = InputParameter(3)
        inp.current_position = [0.0, 0.0, float(self.x0[2])]
        inp.current_velocity = [float(xd0[:2] @ self.u), float(xd0[:2] @ self.n), float(xd0[2])]
        inp.current_acceleration = [
            float(xdd0[:2] @ self.u),
            float(xdd0[:2] @ self.n),
            float(xdd0[2]),
        ]
        inp.target_position = [L, 0.0, float(self.x1[2])]
        inp.target_velocity = [0.0, 0.0, 0.0]
        inp.target_acceleration = [0.0, 0.0, 0.0]
        inp.max_velocity = [limits.speed, limits.speed, limits.angular_speed]
        inp.max_acceleration = [
            limits.acceleration,
            limits.acceleration,
            limits.angular_acceleration,
        ]
        inp.max_jerk = [limits.jerk, limits.jerk, limits.angular_jerk]
        self._traj = Trajectory(3)
        result = Ruckig(3).calculate(inp, self._traj)
        if result not in (Result.Working, Result.Finished):
            raise ValueError(f"ruckig could not plan the segment {self.x0} -> {self.x1}: {result}")
        self.duration = float(self._traj.duration)

    def at(self, t: float):
        """Pose, twist and acceleration (3,) each at time t after the segment start."""
        t = min(max(t, 0.0), self.duration)
        p, v, a = (np.asarray(z) for z in self._traj.at_time(t))
        B = np.column_stack([self.u, self.n])
        x = np.array([*(self.x0[:2] + B @ p[:2]), p[2]])
        xd = np.array([*(B @ v[:2]), v[2]])
        xdd = np.array([*(B @ a[:2]), a[2]])
        return x, xd, xdd


def _direction(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-12 else np.array([1.0, 0.0])


class TaskTrajectory:
    """Rest-to-rest jerk-limited segments through the task's waypoints."""

    def __init__(self, start, waypoints, limits: Limits):
        self.limits = limits
        self.segments: list[Segment] = []
        self.t_start: list[float] = []
        t = 0.0
        prev = np.asarray(start, dtype=float)
        for wp in np.asarray(waypoints, dtype=float).reshape(-1, 3):
            seg = Segment(prev, wp, limits)
            self.segments.append(seg)
            self.t_start.append(t)
            t += seg.duration
            prev = wp
        self.end = prev
        self.duration = t

    def at(self, t: float):
        """Desired pose, twist, acceleration at task time t (s); holds the end pose."""
        for seg, t0 in zip(reversed(self.segments), reversed(self.t_start), strict=True):
            if t >= t0:
                if t - t0 <= seg.duration:
                    return seg.at(t - t0)
                break
        if not self.segments or t > self.duration:
            return self.end.copy(), np.zeros(3), np.zeros(3)
        return self.segments[0].at(t)
