"""The MuJoCo plant core: loop closure, feed-forward tracking, sensors, safety, contacts."""

import dataclasses

import numpy as np
import pytest

from prr_model.dynamics import Dynamics
from prr_model.kinematics import BodyPoint, Kinematics
from prr_sim.contact import ClampObject, Obstacle, obstacle_contacts, obstacle_near
from prr_sim.mjcf import LOOP_SOLIMP, LOOP_SOLREF
from prr_sim.plant import Plant, Realism


def min_jerk(x0, x1, T, t):
    """Minimum-jerk pose, twist and acceleration from x0 to x1 in T seconds."""
    s = np.clip(t / T, 0.0, 1.0)
    d = x1 - x0
    pos = 10 * s**3 - 15 * s**4 + 6 * s**5
    vel = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    acc = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    return x0 + d * pos, d * vel, d * acc


X0 = np.array([-0.15, -0.10, 0.0])
X1 = np.array([0.15, 0.10, np.deg2rad(10.0)])
T_MOVE = 1.875 * np.linalg.norm(X1[:2] - X0[:2]) / 0.4  # peak speed 0.4 m/s


def run_feedforward(params, realism, seconds=1.0):
    plant = Plant(params, realism)
    # the plant's dry friction (MuJoCo frictionloss) is closest to a sharp sign function
    dyn = Dynamics(params, friction=realism.friction_scale > 0, coulomb_eps=1e-3)
    plant.reset(X0)
    err, loop, speed = 0.0, 0.0, 0.0
    for k in range(round(seconds / plant.dt)):
        xd, vd, ad = min_jerk(X0, X1, T_MOVE, (k + 0.5) * plant.dt)
        t = dyn.at_pose(xd, vd)
        plant.step(t.torques(dyn.inverse_dynamics(t, ad)))
        gt = plant.ground_truth()
        x_ref = min_jerk(X0, X1, T_MOVE, (k + 1) * plant.dt)[0]
        err = max(err, float(np.linalg.norm(gt.pose[:2] - x_ref[:2])))
        loop = max(loop, gt.loop_error)
        speed = max(speed, float(np.linalg.norm(gt.twist[:2])))
    return err, loop, speed


@pytest.mark.parametrize("friction", [False, True])
def test_feedforward_follows_planned_trajectory(params, friction):
    err, loop, speed = run_feedforward(params, Realism.off(friction=friction))
    print(f"feed-forward: max position error {err * 1e3:.3f} mm, loop error {loop * 1e3:.5f} mm")
    assert speed > 0.39  # the test reaches 0.4 m/s
    assert err < 1e-3


def test_loop_closure_at_04_m_per_s(params):
    _, loop, speed = run_feedforward(params, Realism.off(friction=True))
    print(
        f"solref {LOOP_SOLREF}, solimp {LOOP_SOLIMP}: loop error {loop * 1e3:.5f} mm at {speed:.3f} m/s"
    )
    assert speed > 0.39
    assert loop < 0.5e-3


def test_loop_closure_with_realism_and_contact(params):
    plant = Plant(params, Realism(), Obstacle(center=(0.0, 0.30)))
    plant.reset([0.0, 0.12, 0.0], xd=[0.0, 0.4, 0.0])
    worst = 0.0
    for _ in range(200):
        plant.step(np.zeros(3))
        worst = max(worst, plant.loop_error())
    assert plant.ground_truth().sensor is not None
    assert worst < 0.5e-3


def test_quantization_and_velocity_from_differences(params):
    r = dataclasses.replace(Realism(), torque_noise=0.0, cogging=0.0)
    plant = Plant(params, r)
    plant.reset([0.0, 0.0, 0.0], xd=[0.1, 0.0, 0.0])
    m0 = plant.measure()
    res_a = 2 * np.pi / 2**params.motor_encoder_bits
    res_p = 2 * np.pi / params.elbow_encoder_counts
    np.testing.assert_allclose(m0.q[:3] / res_a, np.round(m0.q[:3] / res_a), atol=1e-6)
    np.testing.assert_allclose(m0.q[3:] / res_p, np.round(m0.q[3:] / res_p), atol=1e-6)
    true_q = np.concatenate([plant.data.qpos[plant._qa], plant.data.qpos[plant._qp]])
    assert np.all(np.abs(m0.q - true_q) <= np.array([res_a] * 3 + [res_p] * 3) / 2 + 1e-15)
    plant.step(np.zeros(3))
    m1 = plant.measure()
    np.testing.assert_allclose(m1.qd, (m1.q - m0.q) / plant.dt, rtol=1e-12)


def test_measured_torque_is_applied_torque_plus_noise(params):
    plant = Plant(params, Realism.off())
    plant.step([1.0, -2.0, 3.0])
    np.testing.assert_array_equal(plant.measure().tau, [1.0, -2.0, 3.0, 0.0, 0.0, 0.0])
    noisy = Plant(params, dataclasses.replace(Realism(), torque_noise=0.05, seed=3))
    taus = []
    for _ in range(2000):
        noisy.step(np.zeros(3))
        taus.append(noisy.measure().tau[:3])
    assert np.std(taus) == pytest.approx(0.05, rel=0.1)


def test_torque_clipped_and_bad_commands_rejected(params):
    plant = Plant(params, Realism.off())
    plant.step([1e6, -1e6, 5.0])
    np.testing.assert_array_equal(
        plant.tau_applied, [params.torque_limit, -params.torque_limit, 5.0]
    )
    for bad in ([np.nan, 0, 0], [0, np.inf, 0], [1.0, 2.0]):
        with pytest.raises(ValueError, match="finite"):
            plant.step(bad)
    assert np.all(np.isfinite(plant.data.qpos))


def test_obstacle_force_is_the_spring(params):
    obs = Obstacle(center=(0.0, 0.30), damping=0.0)
    plant = Plant(params, Realism.off(), obs)
    y = 0.30 - obs.radius - params.platform_contact_radius + 0.002  # 2 mm deep
    plant.reset([0.0, y, 0.0])
    (c,) = plant.contacts
    assert c.body == "platform"
    np.testing.assert_allclose(c.force, [0.0, -obs.stiffness * 0.002], atol=1e-9)
    s = plant.ground_truth().sensor
    np.testing.assert_allclose(s.force, [0.0, obs.stiffness * 0.002], atol=1e-9)
    assert s.magnitude == pytest.approx(80.0)
    F = plant.contact_wrench_on_platform_coordinates()
    np.testing.assert_allclose(F, [0.0, -80.0, 0.0], atol=1e-9)


def test_link_contact_maps_through_point_jacobian(params):
    kin = Kinematics(params)
    plant = Plant(params, Realism.off(), Obstacle(center=(0.25, 0.40), damping=0.0))
    plant.reset([0.0, 0.0, 0.0])
    cfg = kin.inverse([0.0, 0.0, 0.0])
    # put the obstacle 1 mm into link 2 of chain 1 at 40 % of its length
    B, C = cfg.B[0], cfg.C[0]
    e = (C - B) / np.linalg.norm(C - B)
    n = np.array([-e[1], e[0]])
    p = B + 0.4 * (C - B)
    centre = p + n * (0.04 + params.link_radius - 0.001)
    plant.partner = Obstacle(center=tuple(centre), damping=0.0, bodies=("chain1_link2",))
    plant.reset([0.0, 0.0, 0.0])
    (c,) = plant.contacts
    np.testing.assert_allclose(np.linalg.norm(c.force), 40.0, rtol=1e-9)
    offset = (0.4 * np.linalg.norm(C - B), -params.link_radius)
    J = kin.point_jacobian_x(cfg, BodyPoint("link2", 0, offset))
    np.testing.assert_allclose(
        plant.contact_wrench_on_platform_coordinates(), J.T @ c.force, atol=1e-9
    )


def test_clamp_squeezes_between_link1_and_link2(params):
    clamp = ClampObject(chain=0, distance_from_elbow=0.12, radius=0.03, damping=0.0)
    plant = Plant(params, Realism.off(), clamp)
    plant.reset([0.0, 0.0, 0.0])
    assert plant.contacts == []
    plant.reset([0.09, 0.0, 0.0])  # chain 1's elbow angle closes as x grows
    c2, c1 = plant.contacts
    assert (c2.body, c1.body) == ("chain1_link2", "chain1_link1")
    np.testing.assert_allclose(c2.force, -c1.force)
    assert np.linalg.norm(c2.force) == pytest.approx(clamp.stiffness * c2.penetration)
    s = plant.ground_truth().sensor
    assert s.magnitude == pytest.approx(np.linalg.norm(c2.force))
    # the projected wrench passes through chain 1's coupling joint: zero moment about it
    F = plant.contact_wrench_on_platform_coordinates()
    cfg = Kinematics(params).inverse([0.09, 0.0, 0.0])
    rho = cfg.C[0] - cfg.x[:2]
    assert abs(F[2] - (rho[0] * F[1] - rho[1] * F[0])) < 1e-9 * np.linalg.norm(F)


def test_realism_off_is_deterministic_and_cogging_disturbs(params):
    def final(r):
        plant = Plant(params, r)
        for _ in range(300):
            plant.step(np.zeros(3))
        return plant.data.qpos.copy()

    np.testing.assert_array_equal(final(Realism.off()), final(Realism.off()))
    cog = dataclasses.replace(Realism.off(), cogging=0.3)
    assert np.max(np.abs(final(cog) - final(Realism.off()))) > 1e-5


def test_broad_phase_never_skips_a_contact(params):
    """Obstacles all over the workspace: whenever the exact test finds a contact, the
    broad phase said "near"; far from every body it says "far"."""
    rng = np.random.default_rng(3)
    plant = Plant(params, Realism.off(), None)
    segs, _ = plant._segments()
    fsegs = plant._float_segments()
    for name, (a, b) in segs.items():
        np.testing.assert_allclose(fsegs[name], [*a, *b], rtol=0, atol=1e-15)
    centre = plant.data.qpos[plant._x[:2]]
    near = touching = 0
    for _ in range(3000):
        obs = Obstacle(
            center=tuple(rng.uniform(-0.6, 0.6, 2)), radius=float(rng.uniform(0.01, 0.1))
        )
        exact = obstacle_contacts(obs, segs, centre, plant.geom, lambda body, p: np.zeros(2))
        broad = obstacle_near(obs, fsegs, centre, plant.geom)
        assert broad or not exact
        near += broad
        touching += bool(exact)
    assert 100 < touching <= near < 3000  # both kinds of case were drawn
