"""Scenario variants for tests, built from the shipped scenarios."""

from __future__ import annotations

import dataclasses

import numpy as np

from prr_sim.scenario import Scenario, load_scenario


def variant(
    name: str = "free_motion", waypoints=None, speed=None, start=None, **changes
) -> Scenario:
    """A shipped scenario with a different task or start pose (poses in m, m, rad)."""
    s = load_scenario(name)
    task = s.task
    if waypoints is not None:
        task = dataclasses.replace(
            task, waypoints=np.asarray(waypoints, dtype=float).reshape(-1, 3)
        )
    if speed is not None:
        task = dataclasses.replace(task, speed=float(speed))
    kw = {"task": task, **changes}
    if start is not None:
        kw["start_pose"] = np.asarray(start, dtype=float)
    return dataclasses.replace(s, **kw)


def planner_params(name: str, **overrides) -> dict:
    """The reactive planner's parameters for a shipped scenario, as bring-up sets them."""
    from prr_bringup.expand import node_parameters

    return {**node_parameters(name, "reactive_planner"), **overrides}
