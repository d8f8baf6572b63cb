"""The contact detector's two modes, its thresholds and their two envelopes."""

import numpy as np
import pytest

from prr_reaction.detection import LEVER, ContactDetector, DetectionConfig

Z = np.zeros(3)


def test_per_axis_is_the_papers_eps_r_test():
    d = ContactDetector(DetectionConfig(mode="per_axis"), (10.0, 10.0, 1.0), (3.0, 3.0, 0.3))
    assert not d([9.99, 0.0, 0.0]).contact
    got = d([0.0, -10.0, 0.0])
    assert got.contact and got.ratio == pytest.approx(1.0) and not got.quiet
    assert d([2.9, -2.9, 0.29]).quiet and not d([3.0, 0.0, 0.0]).quiet
    # the detection residuals play no part in the paper's test
    assert not d(Z, [100.0, 0, 0], [100.0, 0, 0]).contact


def test_residual_mode_tests_every_channel_against_its_threshold():
    cfg = DetectionConfig(
        wrench=(5.0, 4.0, 0.5), joint=(1.0, 2.0, 3.0), accel_gain=0.0, friction_gain=0.0
    )
    d = ContactDetector(cfg)
    assert not d(Z, [4.99, 3.99, 0.49], [0.99, 1.99, 2.99]).contact
    for i, v in enumerate((5.0, 4.0, 0.5)):
        F = np.zeros(3)
        F[i] = -v
        assert d(Z, F, Z).contact
    for i, v in enumerate((1.0, 2.0, 3.0)):
        tau = np.zeros(3)
        tau[i] = v
        assert d(Z, Z, tau).contact
    assert d(Z, [2.4, 0, 0], [0.49, 0, 0]).quiet and not d(Z, [2.5, 0, 0], Z).quiet
    # a clamp's slow estimate under eps_r does not hide it: the joint channel decides
    assert d([6.0, 0.0, 0.0], Z, [1.5, 0, 0]).contact
    with pytest.raises(ValueError, match="detection residuals"):
        d(Z)


def test_thresholds_grow_with_speed_and_the_acceleration_envelope():
    cfg = DetectionConfig(wrench=(5.0, 5.0, 0.5), joint=(1.0, 1.0, 1.0), speed_gain=2.0,
                          accel_gain=0.1, accel_memory=0.03, friction_gain=0.0)  # fmt: skip
    d = ContactDetector(cfg)
    d.reset_time(1e-3)
    np.testing.assert_allclose(d.thresholds([0.3, 0.4, 0.0], Z), cfg.base() * 2.0)
    a = np.array([6.0, 8.0, 20.0])  # |a_t| = 10, alpha = 20 rad/s^2
    np.testing.assert_allclose(d.thresholds(Z, a), cfg.base() * (1 + 0.1 * (10 + LEVER * 20)))
    assert d.envelope == 0.0  # a test does not move the state
    d.advance(a)
    for _ in range(30):
        d.advance(Z)
    assert d.envelope == pytest.approx(12.0 * np.exp(-1.0), rel=1e-9)
    np.testing.assert_allclose(
        d.thresholds(Z, Z), cfg.base() * (1 + 0.1 * d.envelope * np.exp(-1 / 30))
    )


@pytest.mark.parametrize(
    "kw, msg",
    [
        ({"mode": "fast"}, "mode"),
        ({"wrench": (1.0, 0.0, 1.0)}, "wrench"),
        ({"joint": (1.0, 1.0)}, "joint"),
        ({"accel_gain": -0.1}, "accel_gain"),
        ({"friction_gain": -1.0}, "friction_gain"),
        ({"friction_width": 0.0}, "friction_width"),
        ({"friction_memory": float("nan")}, "friction_memory"),
        ({"release_ratio": 1.0}, "release_ratio"),
    ],
)
def test_bad_detection_parameters_are_refused(kw, msg):
    with pytest.raises(ValueError, match=msg):
        DetectionConfig(**kw)


def test_thresholds_grow_near_a_joint_at_rest():
    """An active joint near rest raises its own channel and the wrench's; an elbow near
    rest the wrench's only; the growth decays with friction_memory."""
    cfg = DetectionConfig(wrench=(5.0, 5.0, 0.5), joint=(1.0, 2.0, 3.0), accel_gain=0.0,
                          friction_gain=2.0, friction_width=0.05, friction_memory=0.03)  # fmt: skip
    d = ContactDetector(cfg)
    d.reset_time(1e-3)
    moving = np.full(6, 0.5)
    np.testing.assert_allclose(d.thresholds(Z, Z, moving), cfg.base())
    slow_a2 = moving.copy()
    slow_a2[1] = -0.025  # half the width: growth 2 * 0.5
    np.testing.assert_allclose(d.thresholds(Z, Z, slow_a2), cfg.base() * [2, 2, 2, 1, 2, 1])
    elbow_still = moving.copy()
    elbow_still[4] = 0.0
    np.testing.assert_allclose(d.thresholds(Z, Z, elbow_still), cfg.base() * [3, 3, 3, 1, 1, 1])
    np.testing.assert_allclose(d.thresholds(Z, Z, None), cfg.base() * 3)  # unknown: at rest
    # the same joint residual is a contact while A1 moves, not while it rests
    assert d(Z, Z, [1.5, 0.0, 0.0], qd=moving).contact
    a1_still = moving.copy()
    a1_still[0] = 0.0
    assert not d(Z, Z, [1.5, 0.0, 0.0], qd=a1_still).contact
    assert np.all(d.friction == 0.0)  # a test does not move the state
    d.advance(Z, elbow_still)
    for _ in range(30):
        d.advance(Z, moving)
    np.testing.assert_allclose(d.friction, [np.exp(-1.0)] * 3 + [0.0] * 3, rtol=1e-9)
    grown = 1 + 2 * np.exp(-1.0) * np.exp(-1 / 30)
    want = cfg.base() * np.array([grown] * 3 + [1.0] * 3)
    np.testing.assert_allclose(d.thresholds(Z, Z, moving), want)
    with pytest.raises(ValueError, match="joint rates"):
        d.thresholds(Z, Z, np.zeros(3))
    with pytest.raises(ValueError, match="joint rates"):
        d.advance(Z, [0.0, 0.0, np.nan, 0.0, 0.0, 0.0])


def test_advance_after_a_test_of_the_same_sample_moves_the_envelopes_as_alone():
    """advance() reuses what the test of the same sample computed (the same arrays), and
    computes afresh for other arguments: the envelopes are those of advance alone."""
    rng = np.random.default_rng(3)
    cfg = DetectionConfig(friction_gain=1.0, friction_width=0.05)
    tested, alone = ContactDetector(cfg), ContactDetector(cfg)
    for d in (tested, alone):
        d.reset_time(1e-3)
    for k in range(300):
        xdd, qd = rng.normal(size=3) * 5, rng.normal(size=6) * 0.05
        tested(np.zeros(3), rng.normal(size=3), rng.normal(size=3), np.zeros(3), xdd, qd)
        if k % 3 == 0:  # other arguments than the test's: not reused
            xdd, qd = xdd.copy() * 2, qd.copy() * 0.5
        tested.advance(xdd, qd)
        alone.advance(xdd, qd)
        assert tested.envelope == alone.envelope
        np.testing.assert_array_equal(tested.friction, alone.friction)
    assert alone.envelope > 0 and 0 < alone.friction.max() <= 1


def test_advance_does_not_reuse_the_growth_of_an_array_refilled_since_the_test():
    d, fresh = ContactDetector(DetectionConfig()), ContactDetector(DetectionConfig())
    for x in (d, fresh):
        x.reset_time(1e-3)
    xdd, qd = np.zeros(3), np.full(6, 0.1)
    d.thresholds(np.zeros(3), xdd, qd)
    xdd[0] = 20.0  # the caller's buffer, refilled in place
    d.advance(xdd, qd)
    fresh.advance(xdd, qd)
    assert d.envelope == fresh.envelope == 20.0
