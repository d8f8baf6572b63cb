"""Contact metrics from the force-torque sensor signal and the planner's events."""

import numpy as np
import pytest

from prr_fts.fts import ContactEvaluator, evaluate


def test_metrics_of_two_contacts():
    t = np.arange(0, 0.3, 1e-3)
    f = np.zeros_like(t)
    f[100:130] = np.concatenate([np.linspace(5, 60, 10), np.linspace(60, 1, 20)])  # 30 ms
    f[200:205] = 3.0
    events = [(0.104, "detection"), (0.104, "reaction_start"), (0.05, "detection")]
    c1, c2 = evaluate(t, f, events, body_region="hand")
    assert c1.start == pytest.approx(0.100) and c1.end == pytest.approx(0.130)
    assert c1.detection == pytest.approx(0.104) and c1.reaction_start == pytest.approx(0.105)
    assert c1.peak_force == pytest.approx(60.0) and c1.peak_time == pytest.approx(0.109)
    assert c1.duration == pytest.approx(0.030)
    assert c1.detection_delay == pytest.approx(0.004)
    assert c1.end_after_detection == pytest.approx(0.026)
    assert c1.end_after_reaction == pytest.approx(0.025)
    assert c1.iso_transient_limit == 280.0 and c1.below_iso
    assert (
        c2.start == pytest.approx(0.2) and c2.detection is None and c2.end == pytest.approx(0.205)
    )


def test_open_contact_has_no_end():
    (c,) = evaluate([0.0, 0.001, 0.002], [0.0, 5.0, 6.0])
    assert c.end is None and c.duration is None and c.as_dict()["duration"] is None


def test_unknown_region():
    with pytest.raises(ValueError, match="body region"):
        ContactEvaluator(1e-3, "elbow_of_an_elephant")
