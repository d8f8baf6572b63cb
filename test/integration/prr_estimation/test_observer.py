"""Momentum observer: accuracy, time constant, no false contact, link forces."""

import numpy as np
import pytest
from helpers.scenarios import variant

from prr_control.impedance import ImpedanceController
from prr_estimation.observer import MomentumObserver
from prr_experiments.loop import InProcessLoop
from prr_model.kinematics import BodyPoint, Kinematics
from prr_sim.plant import BodyForce, Realism

F0 = 20.0 * np.array([np.cos(0.5), np.sin(0.5)])  # a 20 N push


def slow_motion(params, realism, model=None):
    """The platform moving at 0.1 m/s on a line (friction is sliding, not sticking)."""
    model = model or params
    s = variant(
        waypoints=[[0.1, 0.1, 0.0]],
        speed=0.1,
        start=[-0.1, -0.1, 0.0],
        reaction={"strategy": "none"},
    )
    return InProcessLoop(
        s,
        params,
        realism=realism,
        observer=MomentumObserver(model),
        controller=ImpedanceController(model),
    )


def push_response(loop, body="platform", offset=(0.0, 0.0), force=F0, before=300, after=700):
    for _ in range(before):
        loop.step()
    loop.plant.body_forces = [BodyForce(body, offset, tuple(force))]
    est, true = [], []
    for _ in range(after):
        true.append(loop.plant.contact_wrench_on_platform_coordinates())
        est.append(loop.step()[1].F_ext)
    return np.array(est), np.array(true)


def test_constant_force_realism_off_within_1_percent(params):
    ideal = params.scaled(friction=0.0)
    est, true = push_response(slow_motion(ideal, Realism.off(), ideal))
    err = np.linalg.norm(est[300:] - true[300:], axis=1) / 20.0
    print(f"realism off: worst relative error after 0.3 s {err.max():.4%}")
    assert err.max() < 0.01


def test_constant_force_realism_on_within_5_percent(params):
    est, true = push_response(slow_motion(params, Realism()))
    err = np.linalg.norm(est[300:, :2] - true[300:, :2], axis=1) / 20.0
    print(f"realism on: worst relative error after 0.3 s {err.max():.4%}")
    assert err.max() < 0.05


def test_step_response_time_constant_is_50_ms(params):
    ideal = params.scaled(friction=0.0)
    est, _ = push_response(slow_motion(ideal, Realism.off(), ideal))
    proj = est[:, :2] @ F0 / 20.0
    target = (1 - np.exp(-1)) * 20.0
    i = int(np.argmax(proj >= target))
    # the force acts from sample 0 of the record; the estimate of sample k is row k
    t63 = (i - 1 + (target - proj[i - 1]) / (proj[i] - proj[i - 1])) * 1e-3
    print(f"time constant {t63 * 1e3:.2f} ms")
    assert t63 == pytest.approx(0.050, rel=0.05)


def test_free_motion_no_false_contact(params):
    s = variant(
        waypoints=[[0.15, 0.10, np.deg2rad(10)], [-0.15, -0.10, 0.0]],
        speed=0.4,
        start=[-0.15, -0.1, 0],
    )
    log = InProcessLoop(s, params, realism=Realism()).run(3.5)
    speed = np.linalg.norm(np.diff(log.x_true[:, :2], axis=0), axis=1) / 1e-3
    peak = np.abs(log.F_est).max(axis=0)
    print(f"free motion at {speed.max():.3f} m/s: max |F^| = {peak}")
    assert speed.max() > 0.39
    assert np.all(peak < 0.5 * np.array([10.0, 10.0, 1.0]))


def test_link2_force_shows_as_jacobian_transpose(params):
    loop = slow_motion(params, Realism())
    offset = (0.3, 0.0)
    f = np.array([-12.0, 16.0])  # 20 N
    est, _ = push_response(loop, "chain2_link2", offset, f)
    kin = Kinematics(params)
    x = loop.plant.ground_truth().pose
    cfg = kin.inverse(x, check=False)
    expected = kin.point_jacobian_x(cfg, BodyPoint("link2", 1, offset)).T @ f
    np.testing.assert_allclose(
        loop.plant.contact_wrench_on_platform_coordinates(), expected, rtol=1e-6, atol=1e-9
    )  # the same projection, up to the loop closure (um)
    rel = np.abs(est[-1] - expected) / np.abs(expected)
    print(f"link-2 force: F^ = {est[-1]}, J^T F = {expected}, rel. error {rel}")
    assert np.all(rel < 0.05)


def test_rejects_bad_input(params):
    obs = MomentumObserver(params)
    with pytest.raises(ValueError, match="finite"):
        obs.update([np.nan] * 6, np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="expects"):
        obs.update(np.zeros(5), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="gain"):
        MomentumObserver(params, gain=(20.0, -1.0, 20.0))


def test_detection_residual_is_the_faster_filtered_estimate(params):
    """At rest with a constant motor torque, the external wrench balances it: both residuals
    converge to -F_m, the detection residual with two 200 1/s poles, the estimate with one
    20 1/s pole; at the joints they read -tau."""
    obs = MomentumObserver(params)
    q = obs.kin.inverse(np.array([0.02, -0.03, 0.1]))
    qv = np.concatenate([q.qa, q.qp])
    tau = np.array([1.5, -0.7, 0.4])
    out = obs.update(qv, np.zeros(6), np.zeros(6))
    F_m = out.terms.J_qax.T @ tau
    outs = [obs.update(qv, np.zeros(6), np.concatenate([tau, np.zeros(3)])) for _ in range(400)]
    t = 10e-3
    k = round(t / obs.dt)
    slow = 1 - np.exp(-20.0 * t)
    fast = 1 - (1 + 200.0 * t) * np.exp(-200.0 * t)
    np.testing.assert_allclose(outs[k - 1].F_ext, -F_m * slow, rtol=0.03)
    np.testing.assert_allclose(outs[k - 1].F_fast, -F_m * fast, rtol=0.05)
    np.testing.assert_allclose(outs[-1].F_fast, -F_m, rtol=1e-6)
    np.testing.assert_allclose(outs[-1].tau_fast, -tau, rtol=1e-6)
    np.testing.assert_allclose(outs[-1].tau_ext, -tau * (1 - np.exp(-20.0 * 0.4)), rtol=1e-3)
