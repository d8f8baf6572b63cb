"""The reactive planner in the closed loop (MuJoCo plant, observer, controller): contacts end."""

import dataclasses

import numpy as np
import pytest

from prr_experiments.dataset import clamp_case
from prr_experiments.loop import InProcessLoop
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_msgs_py.commands import Mode
from prr_reaction.classifier import ContactClassifier
from prr_reaction.planner import Phase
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


def contact_span(f):
    """(first sample with contact force, first sample after it without) of a force log."""
    start = int(np.argmax(f > 0))
    return start, start + int(np.argmax(f[start:] == 0))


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


@pytest.mark.parametrize("source", ["residual", "estimate"])
def test_retraction_direction_is_along_the_line_of_action(source):
    """Eq. 15 along F^_fast (ours) or F^_ext (the paper's) at detection, 3 ms after contact
    start; refine_delay later the retraction follows the same source's grown direction."""
    loop = InProcessLoop(collision("retraction", line_of_action=source))
    while not events(loop, "detection"):
        _, obs, _ = loop.step()
    line, x_det = (obs.F_fast if source == "residual" else obs.F_ext), obs.x
    n = line[:2] / np.linalg.norm(line[:2])
    target = loop.planner._segment.x1
    np.testing.assert_allclose(target[:2], x_det[:2] + 0.05 * n, atol=1e-12)  # eq. 15
    while not events(loop, "line_refined"):
        _, obs, _ = loop.step()
    (ev,) = events(loop, "line_refined")
    (det,) = events(loop, "detection")
    assert ev.sample - det.sample == round(0.005 / loop.planner.dt)
    line = obs.F_fast if source == "residual" else obs.F_ext
    m = line[:2] / np.linalg.norm(line[:2])
    np.testing.assert_allclose(ev.target[:2], x_det[:2] + 0.05 * m, atol=1e-12)
    print(f"{source}: n at detection {n}, refined {m}")
    assert m[1] < -0.99  # the obstacle is ahead in +y: retract in -y
    assert n[1] < (-0.95 if source == "residual" else -0.85)


@pytest.mark.parametrize("strategy", ["zero_g", "retraction", "retraction_measured"])
def test_contact_ends_for_each_collision_strategy(strategy):
    loop, log = run(collision(strategy), 1.6)
    f = log.f_contact
    start, end = contact_span(f)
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
    start, end = contact_span(f)
    released = f[-1] == 0
    print(
        f"{strategy}, clamp chain {chain + 1}: opening {opening[0].sample - rs.sample} samples after the "
        f"reaction start, opened by {np.rad2deg(qp_before - qp_after):.2f} deg, "
        + (f"released after {end - start} ms" if released else f"not released, {f[-1]:.1f} N left")
    )
    assert qp_after < qp_before  # the clamping angle pi - qp grew
    if strategy == "retraction_opening":  # Alg. 1 as written: retraction plus opening
        assert released and np.all(f[end:] == 0)


def test_a_classifier_shared_by_runs_starts_each_run_afresh(params, classifier):
    """The shipped FNN 1 reads an earlier sample's inputs; a new loop forgets the last
    run's, so a run classifies as with a fresh classifier."""
    from prr_reaction.classifier import lag_of

    assert lag_of(classifier.clamp.feature_set) > 0  # otherwise there is nothing to forget

    def first_classes(clf):
        loop = InProcessLoop(collision("retraction"), classifier=clf)
        out = []
        for _ in range(8):
            loop.step()
            out.append(loop.classification.p_clamping)
        return out

    run(collision("retraction"), 0.6, classifier)  # ends in the contact's reaction
    fresh = ContactClassifier.load(Kinematics(params))
    assert first_classes(classifier) == first_classes(fresh)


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


def _clamp_run(base, strategy, speed, k=2.0):
    from prr_experiments.experiments import derive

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
    start, end = contact_span(f)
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


def test_per_axis_detection_retracts_along_its_own_estimate_and_frees_the_contact():
    """The paper's per-axis thresholds with the default line of action (auto: F^_ext). With
    F^_fast as the line, the escalations after this contact ended followed the retraction's
    own model error, drove link 1 into the partner again and the robot out of its working
    mode (WorkspaceError)."""
    from pathlib import Path

    s = load_scenario(Path(__file__).parent / "scenarios" / "per_axis_chain3_link1.yaml")
    loop, log = run(s, s.duration)
    f = log.f_contact
    start, end = contact_span(f)
    (det,) = events(loop, "detection")
    print(
        f"detection {det.sample - start} ms after start, end {end - start} ms, peak {f.max():.0f} N"
    )
    assert det.sample - start <= 20 and end - det.sample <= 80
    assert np.all(f[end:] == 0.0)  # released: no second contact
    assert loop.planner.phase in (Phase.HOLDING, Phase.WAIT_RESUME)
