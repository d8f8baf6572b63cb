"""Alg. 1 in simulation: every branch, the paper's collision and clamping reactions."""

import dataclasses

import numpy as np
import pytest

from prr_control.impedance import Mode
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.classifier import ContactClassifier
from prr_reaction.dataset import clamp_case
from prr_reaction.loop import InProcessLoop
from prr_reaction.planner import Phase, ReactionConfig, reaction_from_dict
from prr_sim.scenario import load_scenario


def collision(strategy, **reaction):
    s = load_scenario("platform_collision")
    return dataclasses.replace(s, reaction={"strategy": strategy, **reaction})


def run(scenario, seconds, classifier=None):
    loop = InProcessLoop(scenario, classifier=classifier)
    log = loop.run(seconds)
    return loop, log


def events(loop, kind):
    return [e for e in loop.planner.events if e.kind == kind]


def test_no_reaction_keeps_pushing():
    loop, log = run(collision("none"), 1.3)
    assert loop.planner.events == [] and np.all(log.mode == Mode.NORMAL)
    assert log.f_contact[-1] > 100.0


def test_platform_collision_retraction_at_025_m_per_s():
    loop, log = run(collision("retraction"), 1.6)
    f = log.f_contact
    start = int(np.argmax(f > 0))
    (det,) = events(loop, "detection")
    (rs,) = events(loop, "reaction_start")
    assert rs.sample == det.sample  # planned at detection: the set-point of the next sample
    assert log.mode[det.sample] == Mode.NORMAL and log.mode[det.sample + 1] == Mode.REDUCED
    end = start + int(np.argmax(f[start:] == 0))
    print(f"contact {start} ms, detected {det.sample} ms, ended {end} ms, peak {f.max():.1f} N")
    assert det.sample - start < 20
    assert np.all(f[end:] == 0)  # contact back to 0 and stays there: the robot is clear
    obstacle = np.array(load_scenario("platform_collision").partner.center)
    gap = np.linalg.norm(log.x_true[-1, :2] - obstacle) - 0.04 - 0.13
    assert gap > 0.02
    assert loop.planner.phase in (Phase.HOLDING, Phase.WAIT_RESUME)


def test_retraction_direction_is_along_the_estimated_force():
    loop = InProcessLoop(collision("retraction"))
    while not events(loop, "detection"):
        _, obs, _ = loop.step()
    F, x_det = obs.F_ext, obs.x
    n = F[:2] / np.linalg.norm(F[:2])
    target = loop.planner._segment.x1
    np.testing.assert_allclose(target[:2], x_det[:2] + 0.05 * n, atol=1e-12)  # eq. 15
    assert n[1] < -0.95  # the obstacle is ahead in +y: retract in -y


@pytest.mark.parametrize("strategy", ["zero_g", "retraction", "retraction_measured"])
def test_contact_ends_for_each_collision_strategy(strategy):
    loop, log = run(collision(strategy), 1.6)
    f = log.f_contact
    start = int(np.argmax(f > 0))
    end = start + int(np.argmax(f[start:] == 0))
    (det,) = events(loop, "detection")
    print(
        f"{strategy}: contact {end - start} ms, {end - det.sample} ms after detection, peak {f.max():.1f} N"
    )
    assert np.all(f[end:] == 0)


def test_zero_g_threshold_overrides_the_reaction():
    loop, log = run(collision("retraction", eps_g=[12.0, 12.0, 1.2]), 1.3)
    assert events(loop, "zero_g")
    k = events(loop, "zero_g")[0].sample
    hold = round(loop.planner.reaction.escalation_time / loop.planner.dt)
    assert np.all(log.mode[k + 1 : k + hold] == Mode.ZERO_G)


def test_hold_release_and_resume_continue_the_task():
    s = collision("retraction")
    loop = InProcessLoop(s)
    for _ in range(1600):
        loop.step()
    assert loop.planner.phase == Phase.WAIT_RESUME
    x_hold = loop.plant.ground_truth().pose.copy()
    for _ in range(300):  # holds without a resume
        loop.step()
    np.testing.assert_allclose(loop.plant.ground_truth().pose, x_hold, atol=2e-3)
    assert loop.planner.resume()
    for _ in range(50):
        loop.step()
    assert loop.planner.phase == Phase.TASK and events(loop, "resumed")
    np.testing.assert_allclose(loop.planner.task.end, s.task.waypoints[-1])


@pytest.fixture(scope="module")
def classifier(params):
    return ContactClassifier.load(Kinematics(params))


# Poses where a platform rotation opens chain i the most (|dq_p,i/dx_r| ~ 0.13): near the
# symmetric home pose the gradient is ~0 and a 5 deg rotation opens no chain noticeably.
OPENABLE = {0: (0.009, -0.198, -0.303), 1: (0.2, 0.056, -0.3), 2: (-0.202, 0.05, -0.302)}


@pytest.mark.xfail(
    strict=True,
    reason="detection now comes 10-30 ms into a clamp, when the 20 1/s F^_ext that FNN 1 "
    "reads is still small: it classifies a collision and the planner retracts without "
    "opening (issue 13's classification part, open)",
)
@pytest.mark.parametrize("strategy", ["structure_opening", "retraction_opening"])
@pytest.mark.parametrize("chain", [0, 1, 2])
def test_clamping_structure_opening_opens_the_right_chain(params, classifier, chain, strategy):
    kin = Kinematics(params)
    case = clamp_case(
        kin, np.array(OPENABLE[chain]), chain, np.random.default_rng(10 + chain), 0, 0
    )
    task = dataclasses.replace(case.scenario.task, speed=0.05)
    s = dataclasses.replace(case.scenario, task=task, reaction={"strategy": strategy}, duration=2.5)
    loop, log = run(s, s.duration, classifier)
    (rs,) = events(loop, "reaction_start")
    opening = [e for e in loop.planner.events if f"opening of chain {chain + 1}" in e.detail]
    assert opening  # at the reaction start, or added once the clamping is classified
    assert not any("opening of chain" in e.detail for e in loop.planner.events if e not in opening)
    if strategy == "retraction_opening":
        assert rs.detail.startswith("retraction")
    qp_before = kin.inverse(log.x_true[rs.sample], check=False).qp[chain]
    qp_after = kin.inverse(log.x_true[-1], check=False).qp[chain]
    f = log.f_contact
    start = int(np.argmax(f > 0))
    released = f[-1] == 0
    end = start + int(np.argmax(f[start:] == 0))
    print(
        f"{strategy}, clamp chain {chain + 1}: opening {opening[0].sample - rs.sample} samples after the "
        f"reaction start, opened by {np.rad2deg(qp_before - qp_after):.2f} deg, "
        + (f"released after {end - start} ms" if released else f"not released, {f[-1]:.1f} N left")
    )
    assert qp_after < qp_before  # the clamping angle pi - qp grew
    if strategy == "retraction_opening":  # Alg. 1 as written: retraction plus opening
        assert released and np.all(f[end:] == 0)


def test_missing_classification_degrades_to_retraction():
    kin = Kinematics(load_params())
    case = clamp_case(kin, np.zeros(3), 0, np.random.default_rng(10), 0, 0)
    s = dataclasses.replace(case.scenario, reaction={"strategy": "structure_opening"}, duration=1.5)
    loop, _ = run(s, s.duration, classifier=None)
    assert events(loop, "degraded")
    (rs,) = events(loop, "reaction_start")
    assert rs.detail.startswith("retraction") and "opening" not in rs.detail


def test_nan_estimate_is_refused():
    loop = InProcessLoop(collision("retraction"))
    with pytest.raises(ValueError, match="finite"):
        loop.planner.step(0, [np.nan, 0.0, 0.0], np.zeros(3))
    assert loop.planner.events == [] and loop.planner.phase == Phase.TASK


@pytest.mark.parametrize(
    "raw, msg",
    [
        ({"strategy": "dance"}, "unknown"),
        ({"eps_r": [10, 10, 1], "eps_g": [5, 40, 4]}, "eps_g"),
        ({"d_react": -0.1}, "d_react"),
        ({"bogus": 1}, "unknown key"),
    ],
)
def test_bad_reaction_parameters_are_refused(raw, msg):
    with pytest.raises(ValueError, match=msg):
        reaction_from_dict(raw)
    assert ReactionConfig().eps_g == tuple(4 * v for v in ReactionConfig().eps_r)


# ---------------------------------------------------------------- Alg. 1 on every sample
def _planner(strategy="retraction", **reaction):
    from prr_reaction.trajectory import Limits

    kin = Kinematics(load_params())
    cfg = reaction_from_dict({"strategy": strategy, **reaction})
    start = np.array([0.0, 0.0, 0.0])
    from prr_reaction.planner import ReactivePlanner

    p = ReactivePlanner(
        start, [[0.1, 0.0, 0.0]], Limits(speed=0.05), 1e-3, reaction=cfg, kinematics=kin
    )
    p.initial(0)
    return p


QUIET = (np.zeros(3), np.zeros(3))


def test_a_squeeze_between_release_and_eps_r_is_escalated():
    """A slow estimate between 3 and 10 N while the joint residual says contact: more reaction."""
    p = _planner("retraction")
    x = np.zeros(3)
    for k in range(20):
        p.step(k, np.zeros(3), x, None, None, *QUIET)
    squeeze_F = np.array([6.0, 0.0, 0.0])  # between release (3 N) and eps_r (10 N)
    tau = np.array([3.0, 0.0, 0.0])  # the clamped chain's active joint: over its 1.25 N m
    for k in range(20, 400):
        p.step(k, squeeze_F, x, None, None, np.zeros(3), tau)
    kinds = [e.kind for e in p.events]
    assert kinds[:2] == ["detection", "reaction_start"]
    assert kinds.count("escalation") + kinds.count("zero_g") >= 3, kinds
    assert "released" not in kinds and p.phase != Phase.WAIT_RESUME


def test_per_axis_force_over_eps_r_after_a_reaction_gets_more_reaction():
    p = _planner("retraction", detection={"mode": "per_axis"})
    x = np.zeros(3)
    for k in range(10):
        p.step(k, np.zeros(3), x)
    for k in range(10, 300):
        p.step(k, np.array([12.0, 0.0, 0.0]), x)
    esc = [e for e in p.events if e.kind == "escalation"]
    assert len(esc) >= 2 and esc[0].sample - 10 >= round(p.reaction.escalation_time / p.dt)


def test_structure_opening_at_a_zero_gradient_pose_adds_the_retraction():
    from prr_reaction.planner import Classification

    p = _planner("structure_opening")
    x = np.zeros(3)  # home: dq_p1/dx_r ~ 0
    assert abs(p.elbow_gradient(x)[0]) < 0.01
    for k in range(10):
        p.step(k, np.zeros(3), x, None, None, *QUIET)
    cls = Classification(9, True, 0.99, 0, (0.99, 0.005, 0.005))
    F = np.array([-8.0, 0.0, 0.0])
    p.step(10, F, x, None, cls, np.array([-10.0, 0.0, 0.0]), np.zeros(3))
    kinds = [e.kind for e in p.events]
    assert "opening_ineffective" in kinds
    (rs,) = [e for e in p.events if e.kind == "reaction_start"]
    assert rs.detail.startswith("retraction")
    target = p._segment.x1
    assert target[0] == pytest.approx(-p.reaction.d_react, abs=1e-9)
    assert target[2] == pytest.approx(0.0)


def test_structure_opening_where_it_acts_rotates_and_goes_back_to_the_onset():
    from prr_reaction.planner import Classification

    p = _planner("structure_opening")
    x0 = np.array([0.061, 0.043, np.radians(-23.7)])  # dq_p2/dx_r = 0.12
    grad = p.elbow_gradient(x0)[1]
    assert abs(grad) >= 0.1
    path = [x0 + np.array([1e-5 * k, 0.0, 0.0]) for k in range(80)]
    for k, x in enumerate(path[:-1]):
        p.step(k, np.zeros(3), x, None, None, *QUIET)
    cls = Classification(78, True, 0.99, 1, (0.005, 0.99, 0.005))
    p.step(
        79,
        np.array([-5.0, 1.0, 0.0]),
        path[-1],
        None,
        cls,
        np.array([-10.0, 0.0, 0.0]),
        np.zeros(3),
    )
    assert "opening_ineffective" not in [e.kind for e in p.events]
    target = p._segment.x1
    onset = path[79 - round(p.reaction.onset_lookback / p.dt)]
    np.testing.assert_allclose(target[:2], onset[:2], atol=1e-12)
    assert target[2] == pytest.approx(x0[2] - np.sign(grad) * p.reaction.gamma)


def _clamp_run(base, strategy, speed, k=2.0):
    from prr_reaction.experiments import derive

    params = load_params()
    sc = derive(params, load_scenario(base), "t", speed, strategy, k, 0.2)
    loop = InProcessLoop(sc, params, classifier=ContactClassifier.load(Kinematics(params)))
    n = round(sc.duration / loop.plant.dt)
    f, sp = [], []
    for _ in range(n):
        f.append(loop.plant.ground_truth().sensor.magnitude)
        sp.append(loop.setpoint)
        loop.step()
    return loop, np.array(f), sp


@pytest.mark.parametrize(
    "base, strategy, speed",
    [
        ("clamp_chain1", "structure_opening", 0.05),
        ("clamp_chain2_open", "structure_opening", 0.25),
        ("clamp_chain3_open", "zero_g", 0.13),
        ("link1_collision", "retraction", 0.42),
    ],
)
def test_holds_stay_outside_and_release_comes_only_after_the_contact(base, strategy, speed):
    """No hold set-point lies in the contact; 'released' only with zero contact force."""
    from prr_sim.plant import Plant, Realism

    loop, f, sps = _clamp_run(base, strategy, speed)
    start = int(np.argmax(f > 0))
    end = start + int(np.argmax(f[start:] == 0))
    assert end > start and np.all(f[end:] == 0.0)
    probe = Plant(load_params(), Realism.off(), loop.scenario.partner)
    holds = [  # a pose commanded at rest on two samples in a row, not zero-g
        s
        for prev, s in zip(sps[start:-1], sps[start + 1 :], strict=True)
        if s.impedance.mode != Mode.ZERO_G
        and np.all(s.xd == 0)
        and np.all(s.xdd == 0)
        and np.array_equal(s.x, prev.x)
    ]
    assert holds
    for s in holds[:: max(1, len(holds) // 50)]:
        probe.reset(s.x)
        assert not probe.contacts, f"hold at {s.x} (sample {s.stamp_sample}) touches the partner"
    released = [e for e in loop.planner.events if e.kind == "released"]
    assert released, [e.kind for e in loop.planner.events]
    for e in released:
        assert f[e.sample] == 0.0 and np.all(f[e.sample :] == 0.0)


def _released_planner():
    """A retraction that has been released: the planner waits for resume."""
    p = _planner("retraction", dwell=0.05)
    x = np.zeros(3)
    for k in range(10):
        p.step(k, np.zeros(3), x, None, None, *QUIET)
    p.step(10, np.array([-8.0, 0.0, 0.0]), x, None, None, np.array([-10.0, 0.0, 0.0]), np.zeros(3))
    k = 11
    while p.phase != Phase.WAIT_RESUME:
        p.step(k, np.zeros(3), p.last.x, None, None, *QUIET)
        k += 1
        assert k < 2000
    return p, k


def test_resume_waits_for_a_quiet_detector_and_a_contact_while_waiting_is_new():
    p, k = _released_planner()
    assert p.resume()
    touch = (np.array([-8.0, 0.0, 0.0]), p.last.x, None, None, np.array([-10.0, 0, 0]), np.zeros(3))
    p.step(k, *touch)  # a new contact while waiting: detected and reacted to, no resume
    assert [e.kind for e in p.events].count("detection") == 2
    assert p.phase == Phase.REACTING and not p._resume_requested
    assert "resumed" not in [e.kind for e in p.events]


def test_zero_dwell_still_needs_a_quiet_sample():
    p = _planner("zero_g", dwell=0.0)
    x = np.zeros(3)
    for k in range(10):
        p.step(k, np.zeros(3), x, None, None, *QUIET)
    p.step(10, np.zeros(3), x, None, None, np.array([-10.0, 0.0, 0.0]), np.zeros(3))
    assert p.phase == Phase.ZERO_G
    p.step(11, np.zeros(3), x, None, None, np.array([-4.0, 0.0, 0.0]), np.zeros(3))  # not quiet
    assert p.phase == Phase.ZERO_G
    p.step(12, np.zeros(3), x, None, None, *QUIET)
    assert p.phase == Phase.WAIT_RESUME
