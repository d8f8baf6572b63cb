"""The accepted range (lo, hi) of every numeric parameter of the planner, by its ROS
parameter name, in the unit its descriptor gives: the planner node declares them, and a
scenario's task and reaction block take them (:mod:`prr_sim.scenario`), so that a
scenario the loader accepts also starts the node."""

from __future__ import annotations

from prr_reaction.task import MAX_SPEED

LIMIT_KEYS = {  # scenario / node keys of the reaction's translational limits
    "reaction_speed": "speed",
    "reaction_acceleration": "acceleration",
    "reaction_jerk": "jerk",
}
LIMIT_RANGES = {"speed": (1e-3, 5.0), "acceleration": (1e-3, 1e3), "jerk": (1e-3, 1e6)}
"""The accepted range of each translational reaction limit (m/s, m/s^2, m/s^3)."""

PLANNER_RANGES: dict[str, tuple[float, float]] = {
    "speed": (1e-4, MAX_SPEED),
    "angular_speed_deg": (1e-3, 1e4),
    "acceleration": (1e-3, 1e3),
    "jerk": (1e-3, 1e6),
    "eps_r": (1e-3, 1e4),
    "eps_g": (1e-3, 1e4),
    "d_react": (1e-3, 0.3),
    "gamma_deg": (0.0, 30.0),
    "reaction_stiffness": (0.0, 1e5),
    "release": (1e-3, 1e4),
    "dwell": (0.0, 60.0),
    "escalation_time": (1e-3, 10.0),
    "max_escalations": (0, 100),
    "min_opening_deg": (0.0, 30.0),
    "onset_lookback": (0.0, 0.5),
    "max_lead": (1e-4, 1.0),
    "classify_delay": (0.0, 0.05),
    "refine_delay": (0.0, 0.05),
    **{name: LIMIT_RANGES[field] for name, field in LIMIT_KEYS.items()},
    "detection_wrench": (1e-3, 1e4),
    "detection_joint": (1e-3, 1e4),
    "detection_speed_gain": (0.0, 100.0),
    "detection_accel_gain": (0.0, 100.0),
    "detection_accel_memory": (0.0, 1.0),
    "detection_friction_gain": (0.0, 100.0),
    "detection_friction_width": (1e-4, 10.0),
    "detection_friction_memory": (0.0, 1.0),
    "detection_release_ratio": (1e-3, 0.999),
}
