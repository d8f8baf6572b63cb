"""The nodes that run on the real robot load no simulator, training or plotting library."""

import subprocess
import sys

import pytest

ROBOT_SIDE = (
    "prr_estimation.observer_node",
    "prr_control.controller_node",
    "prr_hardware.bridge_node",
    "prr_reaction.planner_node",
    "prr_reaction.classifier_node",
    "prr_fts.fts_node",
)
HEAVY = ("mujoco", "torch", "matplotlib")


@pytest.mark.parametrize("module", ROBOT_SIDE)
def test_robot_side_node_imports_no_heavy_library(module):
    code = f"import sys, {module}; print(*[m for m in {HEAVY!r} if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [], f"{module} loads {out.stdout.split()}"
