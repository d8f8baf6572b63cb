"""Operational-space dynamics: Mdot = C + C^T, Jacobian derivatives, and MuJoCo's tree."""

import mujoco
import numpy as np
import pytest

from prr_model.dynamics import Dynamics
from prr_model.kinematics import Kinematics
from prr_sim.mjcf import PlantModelOptions, build_mjcf, tree_indices


@pytest.fixture(scope="module")
def kin(params):
    return Kinematics(params)


@pytest.fixture(scope="module")
def dyn(params, kin):
    return Dynamics(params, kin, friction=False)


@pytest.fixture(scope="module")
def states(kin):
    rng = np.random.default_rng(7)
    poses = kin.random_poses(20, rng)
    twists = rng.normal(0.0, 1.0, (20, 3)) * np.array([0.4, 0.4, 1.0])
    return list(zip(poses, twists, strict=True))


def _rel(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-12))


def test_mass_matrix_symmetric_positive_definite(dyn, states):
    for x, xd in states:
        M = dyn.at_pose(x, xd).M
        np.testing.assert_allclose(M, M.T, atol=1e-14)
        assert np.all(np.linalg.eigvalsh(M) > 0)


def test_mdot_equals_c_plus_ct(dyn, states):
    h = 1e-6
    errs = []
    for x, xd in states:
        t = dyn.at_pose(x, xd)
        Md = (dyn.at_pose(x + h * xd, xd).M - dyn.at_pose(x - h * xd, xd).M) / (2 * h)
        errs.append(_rel(t.C + t.C.T, Md))
    print(f"Mdot = C + C^T: worst {max(errs):.1e} relative")
    assert max(errs) < 1e-6


def test_jacobian_derivative_matches_finite_differences(dyn, states):
    h = 1e-6
    for x, xd in states:
        t = dyn.at_pose(x, xd)
        Jp = dyn.kin.chain_jacobians(dyn.kin.inverse(x + h * xd, check=False))
        Jm = dyn.kin.chain_jacobians(dyn.kin.inverse(x - h * xd, check=False))
        assert _rel(t.Jdot, (Jp - Jm) / (2 * h)) < 1e-6


def test_torque_mapping_is_virtual_work(dyn, states):
    rng = np.random.default_rng(3)
    for x, xd in states:
        t = dyn.at_pose(x, xd)
        F = rng.normal(0, 10, 3)
        tau = t.torques(F)
        np.testing.assert_allclose(t.J_xqa.T @ F, tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(t.wrench(tau), F, rtol=1e-12, atol=1e-12)
        # power: tau . qa_dot == F . xdot
        assert tau @ (t.J_qax @ xd) == pytest.approx(F @ xd, rel=1e-12, abs=1e-12)


def test_friction_projection(params, kin, states):
    d = Dynamics(params, kin, friction=True)
    x, xd = states[0]
    t = d.at_pose(x, xd)
    qd = t.qd
    fv = np.array([[c.active_viscous, c.elbow_viscous] for c in params.chains])
    fc = np.array([[c.active_coulomb, c.elbow_coulomb] for c in params.chains])
    tau = fv * qd + fc * np.tanh(qd / d.coulomb_eps)
    expected = sum(t.J[i].T @ tau[i] for i in range(3))
    np.testing.assert_allclose(t.friction, expected, rtol=1e-12)
    # dissipative: friction power is positive for a moving robot
    assert t.friction @ xd > 0


@pytest.fixture(scope="module")
def mj(params):
    model = mujoco.MjModel.from_xml_string(build_mjcf(params, PlantModelOptions(friction_scale=0)))
    return model, mujoco.MjData(model), tree_indices(model)


def _tree(t, idx, attr):
    out = np.zeros((9, 3))
    mat = getattr(t, attr)
    for i in range(3):
        out[idx[f"chain{i + 1}_active"]] = mat[i, 0]
        out[idx[f"chain{i + 1}_elbow"]] = mat[i, 1]
    if attr == "J":
        out[idx["platform_x"], 0] = out[idx["platform_y"], 1] = out[idx["platform_yaw"], 2] = 1
    return out


def _set_state(model, data, idx, t):
    Jt = _tree(t, idx, "J")
    qpos = np.zeros(model.nq)
    for i in range(3):
        qpos[idx[f"chain{i + 1}_active"]] = t.cfg.qa[i]
        qpos[idx[f"chain{i + 1}_elbow"]] = t.cfg.qp[i]
    qpos[[idx["platform_x"], idx["platform_y"], idx["platform_yaw"]]] = t.cfg.x
    data.qpos[:] = qpos
    data.qvel[:] = Jt @ t.xd
    data.ctrl[:] = 0.0
    mujoco.mj_forward(model, data)
    return Jt


def test_model_matches_mujoco_tree_dynamics(mj, dyn, states):
    model, data, idx = mj
    e_M = e_c = 0.0
    for x, xd in states:
        t = dyn.at_pose(x, xd)
        Jt = _set_state(model, data, idx, t)
        M_tree = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, M_tree)
        e_M = max(e_M, _rel(Jt.T @ M_tree @ Jt, t.M))
        c_mj = Jt.T @ (data.qfrc_bias + M_tree @ _tree(t, idx, "Jdot") @ xd)
        e_c = max(e_c, _rel(c_mj, t.c))
    print(f"M_x vs MuJoCo {e_M:.1e}, c_x vs MuJoCo {e_c:.1e} (relative)")
    assert e_M < 1e-6
    assert e_c < 1e-6


def test_constrained_forward_dynamics_matches_model(mj, dyn, states):
    model, data, idx = mj
    rng = np.random.default_rng(11)
    plat = [idx["platform_x"], idx["platform_y"], idx["platform_yaw"]]
    worst = 0.0
    for x, xd in states:
        t = dyn.at_pose(x, xd)
        F_m = rng.normal(0.0, 1.0, 3) * np.array([30.0, 30.0, 3.0])
        _set_state(model, data, idx, t)
        data.ctrl[:] = t.torques(F_m)
        mujoco.mj_forward(model, data)
        xdd_model = dyn.forward_dynamics(t, F_m)
        err = np.linalg.norm(data.qacc[plat] - xdd_model) / np.linalg.norm(xdd_model)
        worst = max(worst, err)
    print(f"constrained forward dynamics vs model: worst {worst:.2%}")
    assert worst < 0.02
