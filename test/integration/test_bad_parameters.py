"""Out-of-range and inconsistent parameters: every executable refuses to start, quickly,
with one line on stderr that names the parameter, and a non-zero exit code.

The executables run as real processes (the ``ros2 run`` scripts of the colcon install),
a few at a time; the cases that are already covered in-process or by the plant's process
test (controller ``sync``/``setpoint_timeout``, observer ``gain < 0``/``coulomb_eps``,
plant ``scenario:=does_not_exist``/``lockstep_timeout``) are not repeated here. A case a
node does not handle yet is an ``xfail(strict=True)`` whose reason is the fix.
"""

from __future__ import annotations

import dataclasses
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from helpers import ros

from prr_reaction.planner import reaction_from_dict
from prr_sim.scenario import ScenarioError, load_scenario

EXIT_WITHIN = 40.0  # wall s: refusing takes 1-2 s alone, 12 s seen on a loaded CI
HANG = 45.0  # wall s after which a node that did not refuse is killed
WORKERS = 3

SCENARIOS = {
    "negative_contact_stiffness": """
start_pose: [0.0, 0.0, 0.0]
task: {speed: 0.25, waypoints: [[0.1, 0.0, 0.0]]}
contact: {type: obstacle, center: [0.2, 0.0], stiffness: -40000.0}
""",
    "start_outside_workspace": """
start_pose: [0.5, 0.0, 0.0]
task: {speed: 0.25, waypoints: [[0.1, 0.0, 0.0]]}
""",
    "negative_task_acceleration": """
start_pose: [0.0, 0.0, 0.0]
task: {speed: 0.25, acceleration: -2.0, waypoints: [[0.1, 0.0, 0.0]]}
""",
}


@dataclasses.dataclass(frozen=True)
class Case:
    """One executable started with one bad parameter (``{dir}`` is a temp directory)."""

    id: str
    package: str
    executable: str
    params: dict = dataclasses.field(default_factory=dict)
    args: tuple[str, ...] = ()  # command-line arguments before --ros-args
    needle: str = ""  # must appear in the one line; the parameter's name
    fix: str = ""  # non-empty: the node does not refuse yet (xfail), and how to fix it


def _robot_without_link(dir_: Path) -> Path:
    from prr_model.params import default_params_path

    text = default_params_path().read_text()
    bad = dir_ / "robot_negative_link.yaml"
    bad.write_text(text.replace("link1_length: 0.58152", "link1_length: -0.58152", 1))
    return bad


NOT_ONE_LINE_LOAD_PARAMS = (
    "{node}.__init__ calls load_params(path) outside any try: a missing or invalid file "
    "ends in a traceback. Wrap it: try: params = load_params(path or None) except "
    "(OSError, ValueError, KeyError, yaml.YAMLError) as exc: raise ParameterError("
    "f\"parameter 'robot_params': {{exc}}\") from exc"
)

CASES = [
    # ------------------------------------------------------------ mujoco_plant
    Case(
        "plant-scenario-negative-contact-stiffness",
        "prr_sim",
        "mujoco_plant",
        {"scenario": "{dir}/negative_contact_stiffness.yaml"},
        needle="stiffness",
    ),
    Case(
        "plant-scenario-start-outside-workspace",
        "prr_sim",
        "mujoco_plant",
        {"scenario": "{dir}/start_outside_workspace.yaml"},
        needle="start_pose",
    ),
    Case(
        "plant-scenario-negative-task-acceleration",
        "prr_sim",
        "mujoco_plant",
        {"scenario": "{dir}/negative_task_acceleration.yaml"},
        needle="task.acceleration",
    ),
    Case(
        "plant-scenario-file-missing",
        "prr_sim",
        "mujoco_plant",
        {"scenario": "{dir}/no_such_scenario.yaml"},
        needle="scenario",
    ),
    Case(
        "plant-duration-below-range",
        "prr_sim",
        "mujoco_plant",
        {"duration": -5.0},
        needle="duration",
    ),
    Case("plant-mode-unknown", "prr_sim", "mujoco_plant", {"mode": "fast"}, needle="mode"),
    Case(
        "plant-min_subscribers-negative",
        "prr_sim",
        "mujoco_plant",
        {"min_subscribers": -1},
        needle="min_subscribers",
    ),
    # ------------------------------------------------------------ momentum_observer
    Case(
        "observer-gain-above-range",
        "prr_estimation",
        "momentum_observer",
        {"gain": "[20.0,20.0,5000.0]"},
        needle="gain",
    ),
    Case(
        "observer-gain-type",
        "prr_estimation",
        "momentum_observer",
        {"gain": "fast"},
        needle="gain",
    ),
    Case(
        "observer-gain-two-axes",
        "prr_estimation",
        "momentum_observer",
        {"gain": "[20.0,20.0]"},
        needle="gain",
    ),
    Case(
        "observer-robot_params-missing",
        "prr_estimation",
        "momentum_observer",
        {"robot_params": "{dir}/no_such_robot.yaml"},
        needle="robot_params",
    ),
    Case(
        "observer-robot_params-negative-link-length",
        "prr_estimation",
        "momentum_observer",
        {"robot_params": "{dir}/robot_negative_link.yaml"},
        needle="robot_params",
    ),
    Case(
        "observer-use_sim_time-type",
        "prr_estimation",
        "momentum_observer",
        {"use_sim_time": "maybe"},
        needle="use_sim_time",
    ),
    # ------------------------------------------------------------ impedance_controller
    Case(
        "controller-max_stiffness-negative",
        "prr_control",
        "impedance_controller",
        {"max_stiffness": "[-1.0,2000.0,85.0]"},
        needle="max_stiffness",
    ),
    Case(
        "controller-max_stiffness-two-axes",
        "prr_control",
        "impedance_controller",
        {"max_stiffness": "[20000.0,1000.0]"},
        needle="max_stiffness",
    ),
    Case(
        "controller-torque_limit-negative",
        "prr_control",
        "impedance_controller",
        {"torque_limit": -5.0},
        needle="torque_limit",
    ),
    Case(
        "controller-robot_params-missing",
        "prr_control",
        "impedance_controller",
        {"robot_params": "{dir}/no_such_robot.yaml"},
        needle="robot_params",
    ),
    # ------------------------------------------------------------ clamping_classifier
    Case(
        "classifier-model_dir-missing",
        "prr_reaction",
        "clamping_classifier",
        {"model_dir": "{dir}/no_such_models"},
        needle="model_dir",
    ),
    Case(
        "classifier-model_dir-corrupt-networks",
        "prr_reaction",
        "clamping_classifier",
        {"model_dir": "{dir}/corrupt_models"},
        needle="model_dir",
    ),
    # ------------------------------------------------------------ reactive_planner
    Case(
        "planner-eps_g-below-eps_r-one-axis",
        "prr_reaction",
        "reactive_planner",
        {"eps_g": "[40.0,40.0,0.5]"},
        needle="eps_g",
    ),
    Case(
        "planner-eps_g-below-a-raised-eps_r",
        "prr_reaction",
        "reactive_planner",
        {"eps_r": "[50.0,10.0,1.0]"},
        needle="eps_g",
    ),
    Case(
        "planner-release-above-eps_r",
        "prr_reaction",
        "reactive_planner",
        {"release": "[20.0,3.0,0.3]"},
        needle="release",
    ),
    Case(
        "planner-stiffness-negative",
        "prr_reaction",
        "reactive_planner",
        {"stiffness": "[-2000.0,2000.0,85.0]"},
        needle="stiffness",
    ),
    Case(
        "planner-reaction_stiffness-negative",
        "prr_reaction",
        "reactive_planner",
        {"reaction_stiffness": "[-1.0,2000.0,85.0]"},
        needle="reaction_stiffness",
    ),
    Case(
        "planner-stiffness-two-axes",
        "prr_reaction",
        "reactive_planner",
        {"stiffness": "[2000.0,85.0]"},
        needle="stiffness",
    ),
    Case(
        "planner-damping_ratio-two-axes",
        "prr_reaction",
        "reactive_planner",
        {"damping_ratio": "[1.0,1.0]"},
        needle="damping_ratio",
    ),
    Case(
        "planner-d_react-above-range",
        "prr_reaction",
        "reactive_planner",
        {"d_react": 0.5},
        needle="d_react",
    ),
    Case(
        "planner-waypoints-not-in-threes",
        "prr_reaction",
        "reactive_planner",
        {"waypoints": "[0.1,0.0]"},
        needle="waypoints",
    ),
    Case(
        "planner-start-outside-workspace",
        "prr_reaction",
        "reactive_planner",
        {"start_pose": "[0.4,0.3,0.0]"},
        needle="start_pose",
    ),
    Case(
        "planner-path-outside-workspace",
        "prr_reaction",
        "reactive_planner",
        {"waypoints": "[0.3,-0.3,0.0,0.0,0.0,0.0]"},
        needle="waypoints",
    ),
    Case(
        "planner-speed-above-range",
        "prr_reaction",
        "reactive_planner",
        {"speed": 5.0},
        needle="speed",
    ),
    Case(
        "planner-strategy-unknown",
        "prr_reaction",
        "reactive_planner",
        {"strategy": "dance"},
        needle="strategy",
    ),
    # ------------------------------------------------------------ fts_evaluator
    Case(
        "fts-body_region-unknown",
        "prr_fts",
        "fts_evaluator",
        {"body_region": "foot"},
        needle="body_region",
    ),
    Case(
        "fts-force_threshold-negative",
        "prr_fts",
        "fts_evaluator",
        {"force_threshold": -1.0},
        needle="force_threshold",
    ),
    Case(
        "fts-sample_time-zero",
        "prr_fts",
        "fts_evaluator",
        {"sample_time": 0.0},
        needle="sample_time",
    ),
    Case(
        "fts-output_json-unwritable",
        "prr_fts",
        "fts_evaluator",
        {"output_json": "{dir}/a_file/contacts.json"},
        needle="output_json",
    ),
    # ------------------------------------------------------------ prr_bag
    Case(
        "bag-record-output-exists",
        "prr_bag",
        "prr_bag",
        args=("record", "-o", "{dir}"),
        needle="exists already",
    ),
    Case(
        "bag-record-topic-unknown",
        "prr_bag",
        "prr_bag",
        args=("record", "-o", "{dir}/bag_unknown_topic", "/no/such/topic"),
        needle="unknown topics",
    ),
    Case(
        "bag-record-flush-interval-negative",
        "prr_bag",
        "prr_bag",
        args=("record", "-o", "{dir}/bag_flush", "--flush-interval", "-1"),
        needle="--flush-interval",
    ),
    Case(
        "bag-record-use_sim_time-type",
        "prr_bag",
        "prr_bag",
        {"use_sim_time": "maybe"},
        args=("record", "-o", "{dir}/bag_sim_time"),
        needle="use_sim_time",
    ),
    Case(
        "bag-recover-missing-bag",
        "prr_bag",
        "prr_bag",
        args=("recover", "{dir}/no_such_bag"),
        needle="no .mcap",
    ),
]


@dataclasses.dataclass
class Outcome:
    """How a started executable ended."""

    code: int | None  # None: still running after HANG s (killed)
    stderr: str
    seconds: float

    @property
    def lines(self) -> list[str]:
        """The non-empty lines on stderr."""
        return [line for line in self.stderr.splitlines() if line.strip()]


def command(case: Case, dir_: Path) -> list[str]:
    """The command line of a case, ``ros2 run``-equivalent."""
    cmd = [*ros.executable(case.package, case.executable)]
    cmd += [a.format(dir=dir_) for a in case.args]
    if case.params:
        cmd.append("--ros-args")
        for k, v in case.params.items():
            cmd += ["-p", f"{k}:={str(v).format(dir=dir_)}"]
    return cmd


def run_case(case: Case, dir_: Path) -> Outcome:
    """Start one case and wait for its exit (kill it after HANG s)."""
    t0 = time.monotonic()
    try:
        r = subprocess.run(command(case, dir_), capture_output=True, text=True, timeout=HANG)
        return Outcome(r.returncode, r.stderr, time.monotonic() - t0)
    except subprocess.TimeoutExpired as exc:
        err = exc.stderr.decode() if isinstance(exc.stderr, bytes) else exc.stderr or ""
        return Outcome(None, err, time.monotonic() - t0)


def prepare(dir_: Path) -> None:
    """The files the cases refer to."""
    for name, text in SCENARIOS.items():
        (dir_ / f"{name}.yaml").write_text(f"name: {name}\n{text}")
    _robot_without_link(dir_)
    (dir_ / "corrupt_models").mkdir()
    for f in ("clamp_fnn.npz", "chain_fnn.npz"):
        (dir_ / "corrupt_models" / f).write_bytes(b"not a numpy archive")
    (dir_ / "a_file").write_text("a file, not a directory\n")


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory) -> dict[str, Outcome]:
    """Every case started, ``WORKERS`` at a time."""
    dir_ = tmp_path_factory.mktemp("bad_parameters")
    prepare(dir_)
    with ThreadPoolExecutor(WORKERS) as pool:
        futures = {c.id: pool.submit(run_case, c, dir_) for c in CASES}
        return {k: f.result() for k, f in futures.items()}


@pytest.mark.parametrize(
    "case",
    [
        pytest.param(c, id=c.id, marks=pytest.mark.xfail(strict=True, reason=c.fix))
        if c.fix
        else pytest.param(c, id=c.id)
        for c in CASES
    ],
)
def test_refuses_to_start_with_one_line(case: Case, outcomes):
    out = outcomes[case.id]
    seen = f"exit {out.code} after {out.seconds:.1f} s, stderr:\n{out.stderr}"
    assert out.code is not None, f"still running after {HANG} s: it did not refuse; {seen}"
    assert out.code != 0, seen
    assert len(out.lines) == 1 and case.needle in out.lines[0], seen
    assert out.seconds < EXIT_WITHIN, seen


# ---------------------------------------------------------------- the cores' checks
@pytest.mark.parametrize(
    "raw, needle",
    [
        ({"eps_g": [40.0, 40.0, 0.5]}, r"eps_g .* \(m_z: 0.5 <= 1\)"),
        ({"eps_r": [10, 10, 1], "eps_g": [40, 10, 4]}, r"\(f_y: 10 <= 10\)"),
        ({"eps_g_factor": 0.5}, r"f_x: 5 <= 10, f_y: 5 <= 10, m_z: 0.5 <= 1"),
        ({"release": [3.0, 12.0, 0.3]}, r"release .* \(f_y: 12 >= 10\)"),
        ({"eps_r": [10.0, 10.0]}, "eps_r must be 3 positive numbers"),
        ({"reaction_stiffness": [-1.0, 2000.0, 85.0]}, ">= 0"),
    ],
)
def test_reaction_config_names_the_offending_axis(raw, needle):
    with pytest.raises(ValueError, match=needle):
        reaction_from_dict(raw)


@pytest.mark.parametrize(
    "text, needle",
    [
        ("start_pose: [0.5, 0, 0]\n", "start_pose .* outside the workspace"),
        ("start_pose: [0, 0, 40]\n", "start_pose .* outside the workspace"),
        ("task: {acceleration: -2}\n", "task.acceleration must be positive"),
        ("task: {jerk: 0}\n", "task.jerk must be positive"),
        ("task: {angular_speed_deg: .nan}\n", "task.angular_speed_deg must be positive"),
        ("task: {acceleration: fast}\n", "task.acceleration must be a number"),
        ("duration: .inf\n", "duration must be positive and finite"),
    ],
)
def test_scenario_refuses_what_the_nodes_cannot_run(tmp_path, text, needle):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(ScenarioError, match=needle):
        load_scenario(p)
