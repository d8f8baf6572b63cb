"""Line of action and features: eq. 13-16 against closed forms, simulation and FD."""

import numpy as np
import pytest
from helpers.scenarios import variant

from prr_control.impedance import ImpedanceController
from prr_estimation.observer import MomentumObserver
from prr_experiments.loop import InProcessLoop
from prr_model.kinematics import BodyPoint, Kinematics
from prr_reaction.features import (
    clamp_angles,
    coupling_distances,
    direction,
    elbow_gradient,
    features,
    lever,
    lever_pinv,
    line_distance,
    line_point,
)
from prr_sim.contact import ClampObject
from prr_sim.plant import BodyForce, Realism


def test_lever_closed_form_equals_moore_penrose():
    rng = np.random.default_rng(0)
    for _ in range(200):
        F = rng.normal(0, 20, 3)
        np.testing.assert_allclose(lever(F), lever_pinv(F), atol=1e-12)
        r = lever(F)
        assert r[0] * F[1] - r[1] * F[0] == pytest.approx(F[2], abs=1e-10)  # m = r x f
        assert abs(r @ F[:2]) < 1e-9  # the shortest lever is normal to f
        np.testing.assert_allclose(line_point(F, 0.3) - r, 0.3 * direction(F), atol=1e-15)
    np.testing.assert_array_equal(lever([0.0, 0.0, 1.0]), [0.0, 0.0])


def test_distances_eq16():
    F = np.array([0.0, 10.0, 2.0])  # m = r x f: the line x = 0.2 m, parallel to y
    r = lever(F)
    pts = np.array([[r[0], 5.0], [r[0] + 0.1, 0.0], [r[0] - 0.3, 1.0]])
    np.testing.assert_allclose(line_distance(F, pts), [0.0, 0.1, 0.3], atol=1e-12)


def test_elbow_gradient_matches_finite_differences(params):
    kin = Kinematics(params)
    for x in kin.random_poses(20, np.random.default_rng(3)):
        h = 1e-6
        fd = (kin.inverse(x + [0, 0, h]).qp - kin.inverse(x - [0, 0, h]).qp) / (2 * h)
        np.testing.assert_allclose(
            elbow_gradient(kin=kin, cfg=kin.inverse(x)), fd, rtol=1e-6, atol=1e-9
        )
        np.testing.assert_allclose(clamp_angles(kin.inverse(x)), np.pi - kin.inverse(x).qp)


ONE_RETRACTION = {"strategy": "retraction", "detection": {"mode": "per_axis"}, "max_escalations": 0}


def converged_estimate(params, body, offset, force, moving=False, realism=None, reaction=None):
    """Push with a constant force (holding or moving slowly), return the estimate."""
    wps = [[0.06, 0.0, 0.05]] if moving else []
    s = variant(
        waypoints=wps,
        speed=0.05,
        start=[0.02, -0.03, 0.05],
        reaction=reaction or {"strategy": "none"},
    )
    loop = InProcessLoop(
        s,
        params,
        realism=realism or Realism(),
        observer=MomentumObserver(params),
        controller=ImpedanceController(params),
    )
    loop.step()
    loop.plant.body_forces = [BodyForce(body, offset, force)]
    for _ in range(600):
        _, obs, _ = loop.step()
    kin = Kinematics(params)
    return obs.F_ext, obs.x, kin.inverse(obs.x, check=False), loop


@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.06, 0.05), (-0.08, 0.03)])
def test_platform_force_line_of_action_passes_through_the_point(params, offset):
    F, x, cfg, _loop = converged_estimate(params, "platform", offset, (12.0, -16.0))
    p = Kinematics(params).point_position(cfg, BodyPoint("platform", offset=offset))
    dist = line_distance(F, (p - x[:2])[None])[0]
    print(f"platform point {offset}: LoA misses it by {dist * 1e3:.2f} mm")
    assert dist < 0.010


@pytest.mark.parametrize(
    "link, chain, s", [("link1", 0, 0.3), ("link1", 2, 0.5), ("link2", 1, 0.45), ("link2", 2, 0.2)]
)
def test_link_force_line_of_action_passes_through_the_coupling_joint(params, link, chain, s):
    """A force on chain i reaches the platform through its passive coupling joint C_i only.

    So the estimated LoA passes through C_i (d_i ~ 0), not through the point pushed: for
    a force on a link, F^_ext has two independent numbers (the chain's two joint
    torques), too few to place the contact along the link. The push triggers the
    paper's per-axis detection and one retraction, and the estimate converges in the hold.
    """
    F, _x, cfg, _ = converged_estimate(
        params, f"chain{chain + 1}_{link}", (s, 0.0), (12.0, 16.0), True, reaction=ONE_RETRACTION
    )
    d = coupling_distances(F, cfg)
    print(f"{link} of chain {chain + 1}: d = {np.round(d * 1e3, 2)} mm")
    assert np.argmin(d) == chain
    assert d[chain] < 0.010


@pytest.mark.parametrize("chain", [0, 1, 2])
def test_clamping_distance_smallest_at_the_clamped_chain(params, chain):
    from prr_experiments.dataset import clamp_case

    kin = Kinematics(params)
    case = clamp_case(kin, np.zeros(3), chain, np.random.default_rng(chain), 0, 0)
    assert isinstance(case.scenario.partner, ClampObject)
    loop = InProcessLoop(case.scenario)
    hits = []
    for _ in range(round(case.scenario.duration / 1e-3)):
        _, obs, _ = loop.step()
        if np.any(np.abs(obs.F_ext) > [10.0, 10.0, 1.0]):
            hits.append(features(obs.F_ext, kin.inverse(obs.x, check=False)).d)
    assert len(hits) > 20
    d = np.array(hits)
    frac = np.mean(np.argmin(d, axis=1) == chain)
    print(f"clamp at chain {chain + 1}: d smallest at the chain in {frac:.1%} of {len(d)} samples")
    assert frac > 0.99
