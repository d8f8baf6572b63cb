"""Kinematics: IK/DK round trip, Jacobians against central finite differences, limits."""

import dataclasses

import numpy as np
import pytest

from prr_model.kinematics import BodyPoint, Kinematics, WorkspaceError, wrap_angle

H = 1e-6


@pytest.fixture(scope="module")
def kin(params):
    return Kinematics(params)


@pytest.fixture(scope="module")
def poses(kin):
    return kin.random_poses(1000, np.random.default_rng(1))


def test_home_pose_matches_spec(kin):
    cfg = kin.inverse([0.0, 0.0, 0.0])
    np.testing.assert_allclose(np.rad2deg(cfg.qa), [25.52, 25.96, 24.38], atol=0.01)
    np.testing.assert_allclose(np.rad2deg(cfg.qp), [122.30, 121.77, 124.61], atol=0.01)


def test_ik_then_dk_round_trip(kin, poses):
    worst = 0.0
    for x in poses:
        cfg = kin.inverse(x)
        x_dk = kin.forward(cfg.qa, cfg.qp)
        worst = max(worst, float(np.max(np.abs(x_dk - x))))
        # all joint angles close the loops
        phi2 = kin.psi + cfg.qa + cfg.qp
        tip = cfg.B + kin.l2[:, None] * np.stack([np.cos(phi2), np.sin(phi2)], axis=1)
        np.testing.assert_allclose(tip, cfg.C, atol=1e-12)
        np.testing.assert_allclose(wrap_angle(phi2 + cfg.qc - x[2]), 0.0, atol=1e-12)
    print(f"IK then DK over {len(poses)} poses: worst {worst:.2e}")
    assert worst < 1e-9


def test_dk_from_active_angles_with_noisy_elbows(kin, poses):
    rng = np.random.default_rng(2)
    for x in poses[:100]:
        cfg = kin.inverse(x)
        qp_noisy = cfg.qp + rng.normal(0.0, np.deg2rad(0.5), 3)
        np.testing.assert_allclose(kin.forward(cfg.qa, qp_noisy), x, atol=1e-9)


def _fd(f, x0, h=H):
    cols = []
    for k in range(len(x0)):
        dx = np.zeros(len(x0))
        dx[k] = h
        cols.append((f(x0 + dx) - f(x0 - dx)) / (2 * h))
    return np.stack(cols, axis=-1)


def _rel_err(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-12))


def test_jacobian_qx_and_xqa_match_finite_differences(kin, poses):
    e_qx = e_xqa = 0.0
    for x in poses[:50]:
        cfg = kin.inverse(x)
        J = kin.jacobian_qx(cfg)
        J_fd = _fd(lambda y: kin.inverse(y, check=False).q, x)
        e_qx = max(e_qx, _rel_err(J, J_fd))
        Jx = kin.jacobian_xqa(cfg)
        Jx_fd = _fd(lambda qa, x=x: kin.forward(qa, x0=x), cfg.qa)
        e_xqa = max(e_xqa, _rel_err(Jx, Jx_fd))
    print(f"J_q,x vs central differences {e_qx:.1e}, J_x,qa {e_xqa:.1e} (relative)")
    assert e_qx < 1e-6
    assert e_xqa < 1e-6


@pytest.mark.parametrize(
    "point",
    [
        BodyPoint("platform", offset=(0.05, -0.03)),
        BodyPoint("link1", 0, (0.3, 0.02)),
        BodyPoint("link1", 2, (0.5, -0.01)),
        BodyPoint("link2", 1, (0.2, 0.0)),
        BodyPoint("link2", 2, (0.55, 0.02)),
    ],
)
def test_point_jacobians_match_finite_differences(kin, poses, point):
    for x in poses[:30]:
        cfg = kin.inverse(x)
        Jx = kin.point_jacobian_x(cfg, point)
        Jx_fd = _fd(lambda y: kin.point_position(kin.inverse(y, check=False), point), x)
        assert _rel_err(Jx, Jx_fd) < 1e-6
        Jqa = kin.point_jacobian_qa(cfg, point)
        Jqa_fd = _fd(
            lambda qa, x=x: kin.point_position(
                kin.inverse(kin.forward(qa, x0=x), check=False), point
            ),
            cfg.qa,
        )
        assert _rel_err(Jqa, Jqa_fd) < 1e-6
    if point.body == "platform":
        cfg = kin.inverse(poses[0])
        p = kin.point_position(cfg, point)
        direct = np.array([[1.0, 0.0, -(p[1] - cfg.x[1])], [0.0, 1.0, p[0] - cfg.x[0]]])
        np.testing.assert_allclose(kin.point_jacobian_x(cfg, point), direct, atol=1e-12)


@pytest.mark.parametrize(
    "x, limit",
    [
        ([0.40, 0.0, 0.0], "max_translation"),
        ([0.0, 0.0, np.deg2rad(35)], "max_rotation"),
    ],
)
def test_outside_workspace_names_the_limit(kin, x, limit):
    with pytest.raises(WorkspaceError) as err:
        kin.inverse(x)
    assert err.value.limit == limit
    assert limit in str(err.value)


def test_unreachable_and_singular_poses_raise(kin):
    with pytest.raises(WorkspaceError) as err:
        kin.inverse([1.5, 0.0, 0.0], check=False)
    assert err.value.limit == "reach"
    # Walk outward until a chain stretches: type I before reach is lost.
    found = None
    for s in np.linspace(0.3, 1.2, 400):
        try:
            cfg = kin.inverse([s, 0.0, 0.0], check=False)
        except WorkspaceError:
            break
        try:
            kin.check_configuration(cfg)
        except WorkspaceError as e:
            found = e
            break
    assert found is not None and found.limit in ("type1_singularity", "active_max", "active_min")


def test_non_finite_input_is_rejected(kin):
    with pytest.raises(ValueError, match="finite"):
        kin.inverse([np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="finite"):
        kin.forward([0.1, np.inf, 0.2])
    with pytest.raises(ValueError, match="finite"):
        kin.forward([0.1, 0.2, 0.3], qp=[1.0, 2.0])


def test_singularity_measures_fall_to_zero(kin):
    cfg = kin.inverse([0.0, 0.0, 0.0])
    t1, t2 = kin.singularity_measures(cfg)
    assert t1 == pytest.approx(np.min(np.abs(np.sin(cfg.qp))))
    # A stretched chain is a type I singularity: |sin qp| = 0 exactly.
    stretched = kin.configuration(cfg.x, cfg.qa, np.array([0.0, cfg.qp[1], cfg.qp[2]]))
    assert kin.singularity_measures(stretched)[0] == pytest.approx(0.0, abs=1e-15)
    assert t2 > 1.0
    # Type II: all links 2 radial to the platform (lines through its centre): det N = 0.
    rho = cfg.C - cfg.x[:2]
    radial = dataclasses.replace(cfg, B=cfg.C + kin.l2[:, None] * rho / kin.r)
    assert kin.singularity_measures(radial)[1] == pytest.approx(0.0, abs=1e-12)
