"""The reactive planner core on given estimates: Alg. 1, the ladder, holds, release and resume."""

import numpy as np
import pytest

from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.planner import Phase, ReactionConfig, reaction_from_dict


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
    from prr_reaction.classification import Classification

    p = _planner("structure_opening", classify_delay=0.0)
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
    from prr_reaction.classification import Classification

    p = _planner("structure_opening", classify_delay=0.0)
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


@pytest.mark.parametrize("clamping", [True, False])
def test_the_class_of_the_decision_sample_alone_decides_the_opening(clamping):
    """classify_delay: retraction at detection whatever the class says then; the class the
    planner reads at detection + delay (of the sample before) adds the opening, once."""
    from prr_reaction.planner import Classification

    p = _planner("retraction_opening")
    delay = round(p.reaction.classify_delay / p.dt)
    assert delay == 5
    x0 = np.array([0.061, 0.043, np.radians(-23.7)])  # dq_p2/dx_r = 0.12: opening acts
    for k in range(80):
        p.step(k, np.zeros(3), x0, None, None, *QUIET)
    F, Ff = np.array([-5.0, 1.0, 0.0]), np.array([-10.0, 0.0, 0.0])
    wrong = Classification(0, not clamping, 0.9, 1, (0.005, 0.99, 0.005))
    right = Classification(0, clamping, 0.9, 1, (0.005, 0.99, 0.005))
    assert not p.needs_classification(F, None, Ff, np.zeros(3), 80)
    for k in range(80, 80 + 4 * delay):  # before the contact's escalation time
        needed = p.needs_classification(F, None, Ff, np.zeros(3), k)
        assert needed == (k == 80 + delay), k
        p.step(k, F, x0, None, right if k == 80 + delay else wrong, Ff, np.zeros(3))
        if k == 80:
            retraction = p._segment.x1.copy()
    (rs,) = [e for e in p.events if e.kind == "reaction_start"]
    assert rs.sample == 80 and rs.detail.startswith("retraction") and "opening" not in rs.detail
    added = [e for e in p.events if e.kind == "opening_added"]
    assert p.decision_sample() == 80 + delay
    if clamping:
        assert [e.sample for e in added] == [80 + delay]
        assert p._segment.x1[2] == pytest.approx(
            x0[2] - np.sign(p.elbow_gradient(x0)[1]) * p.reaction.gamma
        )
    else:
        assert added == []
        assert p._segment.x1[2] == pytest.approx(retraction[2])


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


# ---------------------------------------------------------------- the line of action
def _detect_at_80(p, F, F_fast):
    x = np.zeros(3)
    for k in range(80):
        p.step(k, np.zeros(3), x, None, None, *QUIET)
    p.step(80, F, x, None, None, F_fast, np.zeros(3))


@pytest.mark.parametrize("source", ["residual", "estimate"])
def test_the_retraction_follows_the_chosen_line_of_action(source):
    """Eq. 15 along F^_fast (ours) or along F^_ext (the paper's), when the two disagree."""
    p = _planner("retraction", line_of_action=source, refine_delay=0.0)
    F, Ff = np.array([-6.0, 6.0, 0.0]), np.array([0.0, -12.0, 0.0])
    _detect_at_80(p, F, Ff)
    line = Ff if source == "residual" else F
    n = line[:2] / np.linalg.norm(line[:2])
    np.testing.assert_allclose(p._segment.x1[:2], p.reaction.d_react * n, atol=1e-12)
    for k in range(81, 200):
        p.step(k, F, np.zeros(3), None, None, Ff, np.zeros(3))
    assert "line_refined" not in [e.kind for e in p.events]


@pytest.mark.parametrize("mode", ["residual", "per_axis"])
def test_auto_takes_the_line_of_action_from_the_detecting_signal(mode):
    """line_of_action auto (the default): F^_fast with residual detection, F^_ext with the
    paper's per-axis thresholds, at detection and at every escalation after it."""
    p = _planner("retraction", refine_delay=0.0, detection={"mode": mode})
    assert p.reaction.line_of_action == "auto"
    F, Ff = np.array([-12.0, 12.0, 0.0]), np.array([0.0, -12.0, 0.0])
    _detect_at_80(p, F, Ff)
    line = Ff if mode == "residual" else F
    n = line[:2] / np.linalg.norm(line[:2])
    np.testing.assert_allclose(p._segment.x1[:2], p.reaction.d_react * n, atol=1e-12)
    # the contact persists on the detecting signal, while the other one points elsewhere
    F2, Ff2 = np.array([-11.0, 0.0, 0.0]), np.array([0.0, 11.0, 0.0])
    x = np.array([0.01, -0.02, 0.0])
    for k in range(81, 200):
        p.step(k, F2, x, None, None, Ff2, np.zeros(3))
        if any(e.kind == "escalation" for e in p.events):
            break
    (esc,) = [e for e in p.events if e.kind == "escalation"]
    line = Ff2 if mode == "residual" else F2
    m = line[:2] / np.linalg.norm(line[:2])
    np.testing.assert_allclose(np.array(esc.target[:2]), x[:2] + p.reaction.d_react * m)


def test_the_first_retraction_is_refined_along_the_later_line_of_action():
    """refine_delay after detection: re-planned from the running set-point, which moves on
    without a stall, to x_det + d_react n_f of that sample."""
    p = _planner("retraction")
    n_ref = round(p.reaction.refine_delay / p.dt)
    assert n_ref == 5
    _detect_at_80(p, np.array([-2.0, 0.0, 0.0]), np.array([-8.0, -6.0, 0.0]))
    first = p._segment.x1.copy()
    np.testing.assert_allclose(first[:2], 0.05 * np.array([-0.8, -0.6]), atol=1e-12)
    later = np.array([0.0, -20.0, 0.0])
    for k in range(81, 80 + n_ref):
        p.step(k, np.zeros(3), np.zeros(3), None, None, later, np.zeros(3))
        assert p._segment.x1[:2].tolist() == first[:2].tolist()
    before = p.last
    nxt = p.step(80 + n_ref, np.zeros(3), np.zeros(3), None, None, later, np.zeros(3))
    (ev,) = [e for e in p.events if e.kind == "line_refined"]
    assert ev.sample == 80 + n_ref
    np.testing.assert_allclose(p._segment.x1[:2], [0.0, -0.05], atol=1e-12)
    np.testing.assert_allclose(ev.target, p._segment.x1, atol=1e-12)
    assert np.linalg.norm(before.xd[:2]) > 0.01  # the retraction is under way
    step = nxt.x[:2] - before.x[:2]
    np.testing.assert_allclose(step, before.xd[:2] * p.dt, atol=2e-5)  # moves on, no stall
    assert np.linalg.norm(nxt.xd[:2] - before.xd[:2]) <= 20.0 * np.sqrt(2.0) * p.dt


def test_each_reaction_set_point_moves_on_from_the_one_before():
    """A reaction planned from the set-point of sample k gives sample k + 1 the state one
    sample further along it, not sample k's pose again."""
    p = _planner("retraction", refine_delay=0.0)
    x = np.zeros(3)
    sps = [p.step(k, np.zeros(3), x, None, None, *QUIET) for k in range(80)]
    sps.append(p.step(80, np.zeros(3), x, None, None, np.array([-10.0, 0.0, 0.0]), np.zeros(3)))
    sps += [
        p.step(k, np.zeros(3), x, None, None, np.array([-10.0, 0.0, 0.0]), np.zeros(3))
        for k in range(81, 90)
    ]
    xs = np.array([sp.x[0] for sp in sps])
    vs = np.array([sp.xd[0] for sp in sps])
    assert abs(vs[81]) > 0.01  # the task's speed, on which the reaction starts
    # a stall would leave one step 5e-5 m short; a jerk-limited cubic is off the trapezoid by 1e-6
    np.testing.assert_allclose(np.diff(xs[79:]), 0.5 * (vs[79:-1] + vs[80:]) * p.dt, atol=2e-6)


def test_no_refinement_of_a_shrunk_or_reversed_residual():
    """If the residual has shrunk since detection (the contact ended), or would turn the
    retraction by 90 deg or more, the first direction stays."""
    for later in (np.array([0.3, -0.3, 0.0]), np.array([4.0, 0.0, 0.0]), [12.0, -1.0, 0.0]):
        p = _planner("retraction")
        _detect_at_80(p, np.zeros(3), np.array([0.0, 8.0, 0.0]))
        first = p._segment.x1.copy()
        for k in range(81, 90):
            p.step(k, np.zeros(3), np.zeros(3), None, None, np.asarray(later), np.zeros(3))
        assert "line_refined" not in [e.kind for e in p.events]
        np.testing.assert_allclose(p._segment.x1, first, atol=1e-12)


def test_no_refinement_after_zero_g_or_a_hold_move():
    """Only the first retraction, still running unchanged, is refined: not the move back to
    the onset after a zero-g hold."""
    p = _planner("retraction", dwell=0.0, refine_delay=0.004)
    path = [np.array([1e-5 * k, 0.0, 0.0]) for k in range(100)]
    for k in range(80):
        p.step(k, np.zeros(3), path[k], None, None, *QUIET)
    Ff = np.array([-10.0, 0.0, 0.0])
    p.step(80, np.zeros(3), path[80], None, None, Ff, np.zeros(3))
    p.step(81, np.array([-50.0, 0.0, 0.0]), path[81], None, None, Ff, np.zeros(3))
    assert p.phase == Phase.ZERO_G
    for k in (82, 83):  # quiet: the zero-g hold lies inside the onset and moves back
        p.step(k, np.zeros(3), path[81], None, None, *QUIET)
    p.step(84, np.zeros(3), path[81], None, None, np.array([0.0, -20.0, 0.0]), np.zeros(3))
    kinds = [(e.sample, e.kind) for e in p.events]
    assert (81, "zero_g") in kinds and (83, "hold_moved") in kinds, kinds
    assert "line_refined" not in [kind for _, kind in kinds]


def test_refinement_and_the_opening_on_one_sample():
    """With both delays at 5 ms, the decision sample refines the translation and adds the
    opening of the classified chain to it."""
    from prr_reaction.planner import Classification

    p = _planner("retraction_opening")
    x0 = np.array([0.061, 0.043, np.radians(-23.7)])  # dq_p2/dx_r = 0.12: opening acts
    for k in range(80):
        p.step(k, np.zeros(3), x0, None, None, *QUIET)
    p.step(80, np.zeros(3), x0, None, None, np.array([-8.0, -6.0, 0.0]), np.zeros(3))
    cls = Classification(84, True, 0.9, 1, (0.005, 0.99, 0.005))
    later = np.array([0.0, -20.0, 0.0])
    for k in range(81, 86):
        p.step(k, np.zeros(3), x0, None, cls if k == 85 else None, later, np.zeros(3))
    kinds = [(e.sample, e.kind) for e in p.events]
    assert (85, "line_refined") in kinds and (85, "opening_added") in kinds, kinds
    np.testing.assert_allclose(p._segment.x1[:2], x0[:2] + [0.0, -0.05], atol=1e-12)
    assert p._segment.x1[2] == pytest.approx(
        x0[2] - np.sign(p.elbow_gradient(x0)[1]) * p.reaction.gamma
    )
    (added,) = [e for e in p.events if e.kind == "opening_added"]
    assert added.chain == 1 and added.target == tuple(p._segment.x1)


def test_structure_opening_alone_is_not_refined_and_keeps_the_onset():
    """SO alone has no retraction to refine: its translation target stays the onset."""
    from prr_reaction.classification import Classification

    p = _planner("structure_opening", classify_delay=0.0)
    x0 = np.array([0.061, 0.043, np.radians(-23.7)])
    for k in range(80):
        p.step(k, np.zeros(3), x0, None, None, *QUIET)
    cls = Classification(79, True, 0.99, 1, (0.005, 0.99, 0.005))
    p.step(80, np.array([-5.0, 1.0, 0.0]), x0, None, cls, np.array([-10.0, 0.0, 0.0]), np.zeros(3))
    target = p._segment.x1.copy()
    for k in range(81, 90):
        p.step(k, np.zeros(3), x0, None, cls, np.array([0.0, -20.0, 0.0]), np.zeros(3))
    assert "line_refined" not in [e.kind for e in p.events]
    np.testing.assert_allclose(p._segment.x1, target, atol=1e-12)


def test_reaction_limits_and_line_of_action_from_a_scenario():
    cfg = reaction_from_dict(
        {"reaction_acceleration": 12.5, "reaction_jerk": 3000, "line_of_action": "estimate"}
    )
    from prr_reaction.planner import REACTION_LIMITS

    assert (cfg.limits.acceleration, cfg.limits.jerk) == (12.5, 3000.0)
    assert cfg.limits.speed == REACTION_LIMITS.speed and cfg.line_of_action == "estimate"
    assert ReactionConfig().limits == REACTION_LIMITS
    for raw, msg in (
        ({"line_of_action": "gut"}, "line_of_action"),
        ({"refine_delay": 0.2}, "refine_delay"),
        ({"reaction_jerk": -1.0}, "jerk"),
        ({"reaction_jerk": 2e6}, "reaction_jerk must be in"),
        ({"reaction_speed": "fast"}, "reaction_speed must be a number"),
        ({"reaction_snap": 1.0}, "reaction_jerk"),
    ):
        with pytest.raises(ValueError, match=msg):
            reaction_from_dict(raw)


def test_a_zero_g_hold_is_judged_along_the_detecting_signal():
    """Zero-g at a residual detection: the hold is tested against the onset along F^_fast,
    the retraction's line, not along the 20 1/s F^_ext, which at detection carries a few
    newtons in any direction. Here F^_ext points 76 deg off the contact normal and would
    call the hold, 0.5 mm deeper than the onset, outside."""
    p = _planner("zero_g", dwell=0.0)
    path = [np.array([1e-5 * k, 0.0, 0.0]) for k in range(100)]
    for k in range(80):
        p.step(k, np.zeros(3), path[k], None, None, *QUIET)
    p.step(
        80,
        np.array([0.5, 2.0, 0.0]),
        path[80],
        None,
        None,
        np.array([-10.0, 0.0, 0.0]),
        np.zeros(3),
    )
    assert p.phase == Phase.ZERO_G
    for k in (81, 82):
        p.step(k, np.zeros(3), path[80], None, None, *QUIET)
    kinds = [(e.sample, e.kind) for e in p.events]
    assert (80, "zero_g") in kinds and (82, "hold_moved") in kinds, kinds
    (moved,) = [e for e in p.events if e.kind == "hold_moved"]
    np.testing.assert_allclose(moved.target[:2], p._onset[:2], atol=1e-12)
    assert moved.target[0] < path[80][0] - 4e-4  # back to the onset, against the motion
