"""A scenario as node parameters: what bring-up gives each node of the graph.

The plant and the visualizer read the scenario itself (the partner, realism, duration:
simulation data). The robot-side nodes take their own parameters: the planner its task
and reaction (:func:`prr_reaction.task.planner_parameters`), the FTS evaluator the ISO/TS
15066 body region of the partner.
"""

from __future__ import annotations

import numpy as np

from prr_reaction.task import Task, planner_parameters
from prr_sim.scenario import Scenario, load_scenario

READS_SCENARIO = frozenset({"mujoco_plant", "visualizer"})
"""Nodes that take the scenario by name (``scenario`` parameter)."""


def node_parameters(scenario: str | Scenario, executable: str) -> dict:
    """The parameters that set up ``executable`` for ``scenario`` (a name, a YAML path or
    a loaded scenario; a loaded one is passed on by its ``source`` path)."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if executable in READS_SCENARIO:
        return {"scenario": str(scenario) if not isinstance(scenario, Scenario) else sc.source}
    if executable == "reactive_planner":
        return planner_parameters(sc.start_pose, sc.task, sc.reaction)
    if executable == "fts_evaluator":
        return {} if sc.partner is None else {"body_region": sc.partner.body_region}
    return {}


def parameter_names(executable: str) -> frozenset[str]:
    """Every parameter :func:`node_parameters` may give ``executable``, whatever the
    scenario: its task's for the planner (``start_pose`` and ``waypoints``, which its
    parameter file only names in a comment, among them). A scenario's reaction keys are the
    planner's parameter names of its file (:func:`prr_reaction.task.planner_parameters`)."""
    if executable in READS_SCENARIO:
        return frozenset({"scenario"})
    if executable == "reactive_planner":
        return frozenset(planner_parameters((0.0, 0.0, 0.0), Task(np.zeros((0, 3)))))
    if executable == "fts_evaluator":
        return frozenset({"body_region"})
    return frozenset()
