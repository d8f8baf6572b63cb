"""bringup exits non-zero when any of its processes fails, and names it (issue 17).

The first tests run ``run_graph`` on stand-in processes (plain Python, no ROS); the last
ones start ``bringup`` itself as a process, as a script that checks its exit code would.
"""

import os
import re
import signal
import subprocess
import sys
import time

import pytest

from prr_bringup import bringup
from prr_bringup.graph import NodeSpec, executable_path

# Stand-ins: what each "node" does, as Python source. A node that is stopped by bringup
# (SIGINT) exits with KeyboardInterrupt's code, as a real node's does not matter here.
RUNS = "import time\nwhile True: time.sleep(0.01)\n"
PLANT_ENDS = "import time\ntime.sleep(1.5)\n"


def _fake_graph(monkeypatch, behaviour: dict[str, str]) -> list[NodeSpec]:
    """Specs named after ``behaviour``'s keys; starting one runs its Python source."""

    def start(spec, quiet=False, args=None):
        return subprocess.Popen([sys.executable, "-c", behaviour[spec.label]])

    monkeypatch.setattr(bringup, "start", start)
    return [NodeSpec("prr_sim", name, None, {}) for name in behaviour]


def test_normal_end_exits_zero(monkeypatch, capsys):
    specs = _fake_graph(monkeypatch, {"mujoco_plant": PLANT_ENDS, "observer": RUNS})
    assert bringup.run_graph(specs) == 0
    assert "failed" not in capsys.readouterr().out


def test_a_process_exiting_non_zero_fails_the_run_at_once(monkeypatch, capsys):
    specs = _fake_graph(
        monkeypatch,
        {
            "mujoco_plant": "import time\ntime.sleep(60)\n",
            "prr_estimation": "import time, sys\ntime.sleep(0.3)\nsys.exit(3)\n",
        },
    )
    t0 = time.monotonic()
    assert bringup.run_graph(specs) == 1
    assert time.monotonic() - t0 < 30.0  # the graph was stopped, not run to its end
    out = capsys.readouterr().out
    assert "[bringup] prr_estimation exited with code 3" in out
    assert "[bringup] failed: prr_estimation" in out


def test_a_process_killed_by_a_signal_fails_the_run(monkeypatch, capsys):
    specs = _fake_graph(
        monkeypatch,
        {
            "mujoco_plant": "import time\ntime.sleep(60)\n",
            "impedance_controller": "import os, time\ntime.sleep(0.3)\nos.kill(os.getpid(), 9)\n",
        },
    )
    assert bringup.run_graph(specs) == 1
    assert "impedance_controller was killed by SIGKILL" in capsys.readouterr().out


def test_a_failure_as_the_plant_ends_still_counts(monkeypatch, capsys, tmp_path):
    # The plant ends as soon as the planner has exited (a zombie not yet reaped by
    # bringup): whichever bringup sees first, the planner's failure counts.
    pid_file = tmp_path / "planner.pid"
    planner = f"import os, sys\nopen({str(pid_file)!r}, 'w').write(str(os.getpid()))\nsys.exit(1)\n"
    plant = (
        "import os, time\n"
        f"while not os.path.exists({str(pid_file)!r}) or not open({str(pid_file)!r}).read():\n"
        "    time.sleep(0.01)\n"
        f"pid = open({str(pid_file)!r}).read()\n"
        "while open(f'/proc/{pid}/stat').read().split(')')[-1].split()[0] != 'Z':\n"
        "    time.sleep(0.01)\n"
    )
    specs = _fake_graph(monkeypatch, {"mujoco_plant": plant, "planner": planner})
    assert bringup.run_graph(specs) == 1
    assert "[bringup] failed: planner" in capsys.readouterr().out


def test_the_plants_own_failure_is_its_code(monkeypatch):
    specs = _fake_graph(
        monkeypatch,
        {"mujoco_plant": "import os\nos.kill(os.getpid(), 11)\n", "observer": RUNS},
    )
    assert bringup.run_graph(specs) == 128 + signal.SIGSEGV
    specs = _fake_graph(monkeypatch, {"mujoco_plant": "import sys\nsys.exit(4)\n", "o": RUNS})
    assert bringup.run_graph(specs) == 4


def test_a_node_that_ends_cleanly_early_is_not_a_failure(monkeypatch, capsys):
    specs = _fake_graph(monkeypatch, {"mujoco_plant": PLANT_ENDS, "once": "pass\n"})
    assert bringup.run_graph(specs) == 0
    assert "[bringup] once exited with code 0" in capsys.readouterr().out


def test_overrides_of_another_kind_than_the_parameter_file_are_named():
    from prr_bringup.graph import load_graph

    def why(over, compose=True):
        return bringup.check_overrides(load_graph("free_motion", over, compose=compose))

    assert why({"mujoco_plant": {"duration": 0}}) is None  # an integer for a double
    assert why({"momentum_observer": {"gain": [30, 30, 30]}}) is None
    said = why({"mujoco_plant": {"duration": "soon"}}, compose=False)
    assert "parameter 'duration' is a number" in said and "not a string" in said
    said = why({"momentum_observer": {"gain": 30.0}})
    assert "parameter 'gain' is an array" in said and "not a number" in said


# ------------------------------------------------------------ bringup as a process
def _bringup_cmd() -> list[str]:
    try:
        return [sys.executable, str(executable_path("prr_bringup", "bringup"))]
    except FileNotFoundError:
        return [sys.executable, "-m", "prr_bringup.bringup"]


def _run_bringup(args: list[str], timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*_bringup_cmd(), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=os.environ.copy(),
    )


def test_a_reaction_typo_is_refused_before_anything_starts(tmp_path):
    bad = tmp_path / "clamp_x.yaml"
    bad.write_text(
        "start_pose: [0.04, 0.0, 0.0]\n"
        "task: {speed: 0.05, waypoints: [[0.14, 0.0, 0.0]]}\n"
        "reaction: {stratgy: structure_opening}\n"
        "duration: 0.5\n"
    )
    t0 = time.monotonic()
    out = _run_bringup(["--scenario", str(bad)], timeout=120)
    assert out.returncode == 2, out.stdout + out.stderr
    assert time.monotonic() - t0 < 60.0
    assert "refused, nothing started" in out.stderr
    assert "clamp_x.yaml: reaction: unknown key 'stratgy'" in out.stderr
    assert "[mujoco_plant" not in out.stdout and "[prr_" not in out.stdout  # no node output


def test_a_waypoint_outside_the_workspace_is_refused_by_bringup(tmp_path):
    bad = tmp_path / "far.yaml"
    bad.write_text("task: {waypoints: [[0.40, 0.30, 10.0]]}\n")
    out = _run_bringup(["--scenario", str(bad), "--quiet"], timeout=120)
    assert out.returncode == 2, out.stdout + out.stderr
    assert "0.500 m from the workspace centre, limit 0.35 m" in out.stderr


@pytest.mark.parametrize("separate", [False, True], ids=["composed", "separate"])
def test_a_node_failing_at_start_up_makes_bringup_fail(separate):
    # Observer gain range is [0.1, 1000] 1/s: the observer refuses to start, exit code 1.
    args = ["--scenario", "free_motion", "--set", "mujoco_plant.duration=1.0"]
    args += ["--set", "momentum_observer.gain=[5000.0,30.0,30.0]"]
    out = _run_bringup([*args, *(["--separate"] if separate else [])], timeout=240)
    failed = "momentum_observer" if separate else "prr_estimation"
    assert out.returncode == 1, out.stdout[-3000:] + out.stderr[-3000:]
    assert f"[bringup] {failed} exited with code 1" in out.stdout
    assert f"[bringup] failed: {failed}" in out.stdout
    assert "gain" in out.stdout  # the node's own one line names the parameter


def test_a_normal_graph_run_exits_zero():
    out = _run_bringup(
        ["--scenario", "free_motion", "--set", "mujoco_plant.duration=0.5"], timeout=240
    )
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "[bringup] failed" not in out.stdout
    assert "exited with code 1" not in out.stdout


def _quiet(out: subprocess.CompletedProcess) -> None:
    """No warning, no error, no leak report: the output of a normal end."""
    text = out.stdout + out.stderr
    noisy = [ln for ln in text.splitlines() if "WARN" in ln or "ERROR" in ln or "leaked" in ln]
    assert not noisy, "\n".join(noisy[:20])


def _summary(out: subprocess.CompletedProcess) -> tuple[int, int]:
    """(steps, lockstep misses) of the plant's last summary line."""
    m = re.findall(r"in (\d+) steps, .* lockstep misses (\d+)", out.stdout)
    assert m, out.stdout[-3000:]
    return int(m[-1][0]), int(m[-1][1])


def test_a_normal_end_is_quiet_and_an_integer_duration_is_seconds():
    # duration=1 is an integer on the command line; the parameter is a double
    out = _run_bringup(
        ["--scenario", "free_motion", "--set", "mujoco_plant.duration=1"], timeout=240
    )
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "simulated 1.000 s in 1000 steps" in out.stdout
    _quiet(out)


def test_a_timeout_is_a_normal_end_without_a_miss():
    out = _run_bringup(
        ["--scenario", "free_motion", "--set", "mujoco_plant.duration=0.0", "--timeout", "45"],
        timeout=240,
    )
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert "[bringup] timeout: stopping the graph" in out.stdout
    steps, misses = _summary(out)
    assert steps > 0, "the graph did not step within the timeout"
    assert misses == 0
    _quiet(out)


def test_a_wrong_parameter_type_names_the_parameter_and_nothing_starts():
    # rcl drops a string given for a double of the parameter file without a word
    out = _run_bringup(
        ["--scenario", "free_motion", "--set", "mujoco_plant.duration=soon"], timeout=240
    )
    assert out.returncode == 2, out.stdout[-3000:] + out.stderr[-3000:]
    assert "[prr_loop" not in out.stdout  # no node output
    assert (
        "--set mujoco_plant.duration='soon': parameter 'duration' is a number "
        "(mujoco_plant.yaml: -1.0), not a string"
    ) in out.stderr
