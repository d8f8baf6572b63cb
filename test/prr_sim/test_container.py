"""prr_container: several nodes in one process, each with its own parameters."""

import subprocess
import sys

import pytest

from prr_sim import container
from prr_sim.graph import executable_path, share_dir

OBSERVER = "prr_estimation.observer_node:ObserverNode"
CONTROLLER = "prr_control.controller_node:ControllerNode"


def test_usage_and_bad_node_names():
    assert container.main(["prr_container"]) == 2
    with pytest.raises(SystemExit, match="expected module:Class"):
        container.main(["prr_container", "ObserverNode"])
    with pytest.raises(SystemExit, match="cannot load node"):
        container.main(["prr_container", "prr_estimation.observer_node:Nope"])


def _run(*args, timeout=60.0):
    cmd = [sys.executable, str(executable_path("prr_sim", "prr_container")), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def test_a_node_refusing_its_parameter_stops_the_container_with_one_line():
    obs = share_dir("prr_estimation") / "config" / "momentum_observer.yaml"
    r = _run(
        OBSERVER,
        CONTROLLER,
        "--ros-args",
        "--params-file",
        str(obs),
        "-p",
        "momentum_observer:gain:=[-1.0,20.0,20.0]",
    )
    assert r.returncode == 1
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "parameter 'gain'" in lines[0], r.stderr


def test_node_specific_overrides_reach_only_their_node():
    # the controller refuses a bad value given to it; the same key for the observer is fine
    r = _run(
        OBSERVER,
        CONTROLLER,
        "--ros-args",
        "-p",
        "impedance_controller:setpoint_timeout:=-1.0",
        "-p",
        "momentum_observer:coulomb_eps:=0.01",
    )
    assert r.returncode == 1 and "setpoint_timeout" in r.stderr and "coulomb_eps" not in r.stderr
