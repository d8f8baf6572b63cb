"""Cartesian impedance controller: eq. 6-7, tracking, zero-g, command validation."""

import numpy as np
import pytest
from helpers.scenarios import variant

from prr_control.impedance import Compensation, ImpedanceController
from prr_experiments.loop import InProcessLoop, task_limits
from prr_model.dynamics import Dynamics
from prr_model.kinematics import Kinematics
from prr_msgs_py.commands import CommandError, Impedance, Mode
from prr_reaction.planner import ReactivePlanner, Setpoint
from prr_sim.plant import BodyForce, Realism


def joints(params, x, xd):
    kin = Kinematics(params)
    cfg = kin.inverse(x)
    qd = kin.chain_jacobians(cfg) @ xd
    return np.concatenate([cfg.qa, cfg.qp]), np.concatenate([qd[:, 0], qd[:, 1]])


def test_eq6_with_all_terms(params):
    ctl = ImpedanceController(params)
    x, xd = np.array([0.05, -0.02, 0.1]), np.array([0.1, -0.2, 0.3])
    q, qd = joints(params, x, xd)
    x_d, xd_d, xdd_d = (
        x + [0.002, -0.001, 0.01],
        np.array([0.12, -0.18, 0.25]),
        np.array([1.0, 0.5, -2.0]),
    )
    imp = Impedance()
    out = ctl.command(q, qd, x_d, xd_d, xdd_d, imp)
    t = Dynamics(params).at_pose(x, xd)
    K = np.diag(imp.stiffness)
    w, V = np.linalg.eigh(t.M)
    Mt = V @ np.diag(np.sqrt(w)) @ V.T
    np.testing.assert_allclose(Mt @ Mt, t.M, rtol=1e-12)
    D = Mt @ np.sqrt(K) + np.sqrt(K) @ Mt
    F = t.c + t.g + t.M @ xdd_d + t.friction + K @ (x_d - x) + D @ (xd_d - xd)
    np.testing.assert_allclose(out.F_m, F, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(out.tau, t.torques(F), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(out.x, x, atol=1e-12)


def test_factorisation_damping_is_critical_for_diagonal_mass():
    M = np.diag([4.0, 9.0, 0.25])
    K = np.array([2000.0, 2000.0, 85.0])
    D = ImpedanceController.damping(M, K, (1.0, 1.0, 1.0))
    np.testing.assert_allclose(D, np.diag(2 * np.sqrt(np.diag(M) * K)), rtol=1e-12)


def test_compensation_terms_switch_off(params):
    ctl = ImpedanceController(
        params, Compensation(coriolis=False, gravity=False, inertia=False, friction=False)
    )
    x, xd = np.array([0.0, 0.0, 0.0]), np.array([0.2, 0.0, 0.0])
    q, qd = joints(params, x, xd)
    out = ctl.command(q, qd, x, xd, np.array([5.0, 0, 0]), Impedance())
    np.testing.assert_allclose(out.F_m, 0.0, atol=1e-9)  # no error, nothing compensated


def test_zero_g_commands_gravity_and_friction_only(params):
    x, xd = np.array([0.1, 0.05, -0.1]), np.array([0.1, 0.1, 0.5])
    q, qd = joints(params, x, xd)
    t = Dynamics(params).at_pose(x, xd)
    zg = Impedance(Mode.ZERO_G)
    out = ImpedanceController(params).command(q, qd, x + 0.1, xd, np.ones(3), zg)
    np.testing.assert_allclose(out.F_m, t.g, atol=1e-12)
    out = ImpedanceController(params, zero_g_friction=True).command(
        q, qd, x + 0.1, xd, np.ones(3), zg
    )
    np.testing.assert_allclose(out.F_m, t.g + t.friction, atol=1e-12)


class ZeroG(ReactivePlanner):
    def step(self, k, F_ext, x, xd=None, classification=None, F_fast=None, tau_fast=None, qd=None):
        return Setpoint(k + 1, np.asarray(x), np.zeros(3), np.zeros(3), Impedance(Mode.ZERO_G))


@pytest.mark.parametrize("friction_comp", [False, True])
def test_zero_g_push_moves_the_platform(params, friction_comp):
    s = variant(waypoints=[], start=[0.0, 0.0, 0.0], reaction={"strategy": "none"})
    planner = ZeroG(s.start_pose, s.task.waypoints, task_limits(s.task), 1e-3)
    loop = InProcessLoop(
        s,
        params,
        realism=Realism(),
        planner=planner,
        controller=ImpedanceController(params, zero_g_friction=friction_comp),
    )
    loop.step()
    loop.plant.body_forces = [BodyForce("platform", (0.0, 0.0), (10.0, 0.0))]
    for _ in range(500):
        _, _, out = loop.step()
        assert out.mode == Mode.ZERO_G
    moved = loop.plant.ground_truth().pose[0]
    print(
        f"zero-g, friction compensation {friction_comp}: 10 N moved the platform {moved * 1e3:.1f} mm in 0.5 s"
    )
    assert moved > 0.02


def test_tracking_straight_line_at_04_m_per_s(params):
    s = variant(waypoints=[[0.25, 0.0, np.deg2rad(5.0)]], speed=0.4, start=[-0.25, 0.0, 0.0])
    loop = InProcessLoop(s, params, realism=Realism())
    log = loop.run(1.6)
    speed = np.linalg.norm(np.diff(log.x_true[:, :2], axis=0), axis=1) / 1e-3
    task = loop.planner.task.segments[0]
    # after the acceleration phase: from the first sample at full speed on
    i0 = int(np.argmax(speed > 0.399))
    e_t = np.linalg.norm(log.x_true[i0:, :2] - log.x_d[i0:, :2], axis=1)
    e_r = np.abs(np.rad2deg(log.x_true[i0:, 2] - log.x_d[i0:, 2]))
    print(
        f"tracking from t={i0 * 1e-3:.3f} s (segment {task.duration:.3f} s): {e_t.max() * 1e3:.3f} mm, {e_r.max():.4f} deg"
    )
    assert speed.max() < 0.41
    assert e_t.max() < 2e-3
    assert e_r.max() < 0.2


def test_nan_input_raises_and_safe_command_is_zero_g(params):
    ctl = ImpedanceController(params)
    q, qd = joints(params, np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        ctl.command(q, qd, [np.nan, 0, 0], np.zeros(3), np.zeros(3), Impedance())
    np.testing.assert_array_equal(ctl.safe_command(), np.zeros(3))  # horizontal: g_x = 0


def test_torque_is_clipped(params):
    ctl = ImpedanceController(params, torque_limit=5.0)
    q, qd = joints(params, np.zeros(3), np.zeros(3))
    out = ctl.command(q, qd, [0.1, 0.0, 0.0], np.zeros(3), np.zeros(3), Impedance())
    assert out.saturated and np.max(np.abs(out.tau)) == pytest.approx(5.0)


@pytest.mark.parametrize(
    "imp, reason",
    [
        (Impedance(mode=7), "unknown controller mode"),
        (Impedance(stiffness=(-1.0, 2000.0, 85.0)), ">= 0"),
        (Impedance(stiffness=(np.nan, 2000.0, 85.0)), "finite"),
        (Impedance(stiffness=(1e9, 2000.0, 85.0)), "above the limit"),
        (Impedance(damping_ratio=(0.0, 1.0, 1.0)), "damping ratio"),
    ],
)
def test_invalid_commands_rejected_with_reason(imp, reason):
    with pytest.raises(CommandError, match=reason):
        imp.validated()
