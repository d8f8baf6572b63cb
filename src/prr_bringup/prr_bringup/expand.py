"""A scenario as node parameters: what bring-up gives each node of the graph.

The plant and the visualizer read the scenario itself (the partner, realism, duration:
simulation data). The robot-side nodes take their own parameters: the planner its task
and reaction (:func:`prr_reaction.task.planner_parameters`), the FTS evaluator the ISO/TS
15066 body region of the partner.
"""

from __future__ import annotations

from prr_reaction.task import planner_parameters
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
