"""A loaded host does not change a lockstep run.

Two busy loops hold both cores while the whole graph (every node its own process) runs a
clamp with structure opening, which makes the planner wait for the classifier. The wall
timeouts of every lockstep wait are set to 1 ms, far below what the host's scheduling
costs a sample: a wait that counted wall time would send the controller to zero-g, the
plant to zero torque or the planner to retraction only. Every torque command must still
equal the in-process loop's (to round-off). The kill tests (``test/test_kill_nodes.py``)
show that a node that really dies is still caught.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
from helpers import ros
from helpers.graph import SeparateGraph

from prr_experiments.loop import InProcessLoop
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.classifier import MODEL_DIR, ContactClassifier
from prr_sim.scenario import load_scenario

SCENARIO = "clamp_chain2_open"
DURATION = 1.5  # s simulated: the contact (detected at 1.26 s) and the reaction
TIMEOUT = 1e-3  # wall s


def _busy_loops(n: int = 2) -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def test_two_busy_loops_change_no_command_of_a_lockstep_run(tmp_path):
    params = load_params()
    classifier = ContactClassifier.load(Kinematics(params), MODEL_DIR)
    loop = InProcessLoop(load_scenario(SCENARIO), params, classifier=classifier)
    log = loop.run(DURATION)
    n = len(log.tau)
    kinds = [e.kind for e in loop.planner.events]
    assert "reaction_start" in kinds, "the reference run must contain a reaction"
    over = {
        "mujoco_plant": {"duration": DURATION, "lockstep_timeout": TIMEOUT},
        "impedance_controller": {"setpoint_timeout": TIMEOUT},
        "reactive_planner": {"classifier_timeout": TIMEOUT},
    }
    load = _busy_loops()
    try:
        with SeparateGraph(tmp_path, SCENARIO, over) as g:
            ros.wait_for(
                lambda: g.procs["mujoco_plant"].poll() is not None,
                600.0,
                g.spin,
                "the plant to finish",
            )
            g.drain()
            plant_log, logs = g.log("mujoco_plant"), g.logs()
    finally:
        for p in load:
            p.kill()
            p.wait()
    heard = {}
    for _, stamp, tau in g.cmds:
        heard.setdefault(stamp, tau)
    sample_ns = round(params.sample_time * 1e9)
    missing = [k for k in range(n) if k * sample_ns not in heard]
    assert not missing, f"{len(missing)} samples without a command\n{logs}"
    tau = np.array([heard[k * sample_ns] for k in range(n)])
    assert "lockstep misses 0" in plant_log, logs
    for gave_up in ("lost the planner", "no set-point in time", "degrad", "lost the classifier"):
        assert gave_up not in logs, logs
    # the graph matches the loop to 3e-13 N m after a structure opening even on a free host
    # (float round-off in the reaction); a lost wait would differ by newtons
    assert np.max(np.abs(tau - log.tau)) < 1e-9, logs
