"""prr_container: several nodes in one process, each with its own parameters."""

import os
import subprocess
import sys

import pytest

from prr_bringup import container
from prr_bringup.graph import executable_path, share_dir

OBSERVER = "prr_estimation.observer_node:ObserverNode"
CONTROLLER = "prr_control.controller_node:ControllerNode"


def test_usage_and_bad_node_names():
    assert container.main(["prr_container"]) == 2
    with pytest.raises(SystemExit, match="expected module:Class"):
        container.main(["prr_container", "ObserverNode"])
    with pytest.raises(SystemExit, match="cannot load node"):
        container.main(["prr_container", "prr_estimation.observer_node:Nope"])


def test_priority_options_are_checked_before_anything_starts():
    for bad, msg in (
        (["--nice", "x"], "needs an integer"),
        (["--nice", "20"], "outside \\[0, 19\\]"),
        (["--fifo", "0"], "outside \\[1, 99\\]"),
        (["--fifo"], "needs an integer"),
    ):
        with pytest.raises(SystemExit, match=msg):
            container.main(["prr_container", *bad, OBSERVER])


def test_priority_options_reach_the_process():
    # in a child, so this process keeps its own priority
    code = (
        "import os, sys; from prr_bringup import container; "
        "container.set_priority('--nice', 3); container.set_priority('--fifo', 7); "
        "print(os.nice(0), os.sched_getscheduler(0) == os.SCHED_FIFO, "
        "os.sched_getparam(0).sched_priority)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    nice, fifo, prio = r.stdout.split()
    assert int(nice) == os.nice(0) + 3
    if "not applied" in r.stderr:  # no CAP_SYS_NICE: one warning, ordinary scheduler
        assert (fifo, prio) == ("False", "0")
    else:
        assert (fifo, prio) == ("True", "7")


def _run(*args, timeout=60.0):
    cmd = [sys.executable, str(executable_path("prr_bringup", "prr_container")), *args]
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
