"""A run that ``--timeout`` stops before the plant has simulated its duration exits with
``bringup.TIMEOUT_EXIT`` (3), so a script tells it from a complete run; a graph that has no
end of its own (a plant with duration 0, no plant) still exits 0 at its timeout.

The first tests run ``run_graph`` on stand-in processes (plain Python, no ROS), the last
ones ``bringup`` itself as a process.
"""

import os
import subprocess
import sys
import time

from prr_bringup import bringup
from prr_bringup.graph import NodeSpec, executable_path

RUNS = "import time\nwhile True: time.sleep(0.01)\n"
PLANT_RUNS = "import time\ntry:\n    time.sleep(60)\nexcept KeyboardInterrupt:\n    pass\n"
"""A plant stopped by SIGINT ends with code 0, as the real one does."""


def _fake_graph(monkeypatch, behaviour: dict[str, str], plant_duration: float) -> list[NodeSpec]:
    """Specs named after ``behaviour``'s keys, the plant's ``duration`` (simulated s)
    ``plant_duration``; starting one runs its Python source."""

    def start(spec, quiet=False, args=None):
        return subprocess.Popen([sys.executable, "-c", behaviour[spec.label]])

    monkeypatch.setattr(bringup, "start", start)
    return [
        NodeSpec("prr_sim", n, None, {"duration": plant_duration} if n == "mujoco_plant" else {})
        for n in behaviour
    ]


def test_a_timeout_before_the_plants_end_is_a_cut_run(monkeypatch, capsys):
    specs = _fake_graph(monkeypatch, {"mujoco_plant": PLANT_RUNS, "observer": RUNS}, 150.0)
    t0 = time.monotonic()
    assert bringup.run_graph(specs, timeout=1.0) == bringup.TIMEOUT_EXIT
    assert time.monotonic() - t0 < 30.0
    out = capsys.readouterr().out
    assert "[bringup] timeout after 1 s: the plant had not finished; stopping the graph" in out
    assert "failed" not in out


def test_a_timeout_of_a_plant_that_runs_forever_is_its_normal_end(monkeypatch, capsys):
    specs = _fake_graph(monkeypatch, {"mujoco_plant": PLANT_RUNS, "observer": RUNS}, 0.0)
    assert bringup.run_graph(specs, timeout=1.0) == 0
    assert "[bringup] timeout: stopping the graph" in capsys.readouterr().out


def test_a_failure_still_counts_before_the_cut(monkeypatch):
    stops_badly = (
        "import sys, time\ntry:\n    time.sleep(60)\nexcept KeyboardInterrupt:\n    sys.exit(5)\n"
    )
    specs = _fake_graph(monkeypatch, {"mujoco_plant": stops_badly, "observer": RUNS}, 150.0)
    assert bringup.run_graph(specs, timeout=1.0) == 5  # the plant's own code


def test_without_the_plant_a_timeout_exits_zero(monkeypatch):
    specs = _fake_graph(monkeypatch, {"prr_estimation": RUNS}, 0.0)
    assert bringup.run_graph(specs, timeout=1.0) == 0


# ------------------------------------------------------------ bringup as a process
def _run_bringup(args: list[str], timeout: float) -> subprocess.CompletedProcess:
    try:
        cmd = [sys.executable, str(executable_path("prr_bringup", "bringup"))]
    except FileNotFoundError:
        cmd = [sys.executable, "-m", "prr_bringup.bringup"]
    return subprocess.run(
        [*cmd, *args], capture_output=True, text=True, timeout=timeout, env=os.environ.copy()
    )


def test_a_lockstep_run_cut_by_the_timeout_exits_3():
    args = ["--scenario", "free_motion", "--set", "mujoco_plant.duration=60", "--timeout", "5"]
    out = _run_bringup(args, timeout=240)
    assert out.returncode == bringup.TIMEOUT_EXIT, out.stdout[-3000:] + out.stderr[-3000:]
    assert "[bringup] timeout after 5 s: the plant had not finished" in out.stdout
    assert "[bringup] failed" not in out.stdout


def test_a_run_that_ends_before_its_timeout_exits_0():
    args = ["--scenario", "free_motion", "--set", "mujoco_plant.duration=0.5", "--timeout", "200"]
    out = _run_bringup(args, timeout=240)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "[bringup] timeout" not in out.stdout


def _interrupted(monkeypatch, plant_duration: float) -> int:
    """run_graph on stand-ins, with a Ctrl-C (SIGINT to this process) 0.5 s after every
    stand-in has started, inside run_graph's own handling."""
    import signal
    import threading

    specs = _fake_graph(monkeypatch, {"mujoco_plant": PLANT_RUNS, "observer": RUNS}, plant_duration)
    started, real_start = [], bringup.start

    def start(spec, quiet=False, args=None):
        proc = real_start(spec, quiet, args)
        started.append(proc)
        if len(started) == len(specs):
            threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)).start()
        return proc

    monkeypatch.setattr(bringup, "start", start)
    return bringup.run_graph(specs, timeout=30.0)


def test_ctrl_c_of_a_run_with_a_duration_to_go_exits_130(monkeypatch):
    assert _interrupted(monkeypatch, 150.0) == bringup.INTERRUPTED_EXIT


def test_ctrl_c_of_a_plant_that_runs_forever_is_its_normal_end(monkeypatch):
    assert _interrupted(monkeypatch, 0.0) == 0
