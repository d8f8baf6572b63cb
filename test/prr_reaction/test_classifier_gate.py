"""The planner's wait for a needed classification, without ROS."""

from prr_reaction.classification import Classification
from prr_reaction.classifier_gate import ClassifierGate


def cls(k, clamping=True, chain=1):
    return Classification(k, clamping, 0.9 if clamping else 0.1, chain, (0.0, 1.0, 0.0))


def gate(lockstep=True, timeout=0.2):
    lines = []
    return ClassifierGate(lockstep, timeout, lambda level, text: lines.append((level, text))), lines


def test_a_sample_that_needs_its_class_waits_for_it_and_no_other_does():
    g, _ = gate()
    assert g.sample(5, "e5", lambda: False, started=True, now=0.0) == [(5, "e5", None)]
    assert g.sample(6, "e6", lambda: True, started=True, now=0.0) == []  # waits for class 5
    assert g.classification(cls(4)) == []
    c5 = cls(5)
    assert g.classification(c5) == [(6, "e6", c5)]
    assert g.waiting is None


def test_the_class_in_hand_is_used_without_asking():
    g, _ = gate()
    g.classification(cls(6, clamping=False))

    def never():
        raise AssertionError("asked although the class is there")

    assert g.sample(7, "e7", never, started=True, now=0.0) == [(7, "e7", cls(6, clamping=False))]


def test_no_wait_before_the_first_plan_and_none_with_the_classifier_down():
    g, _ = gate()
    assert g.sample(0, "e0", lambda: True, started=False, now=0.0) == [(0, "e0", None)]
    g.up = False
    assert g.sample(1, "e1", lambda: True, started=True, now=0.0) == [(1, "e1", None)]


def test_a_newer_sample_overtakes_the_waiting_one():
    g, _ = gate()
    g.sample(6, "e6", lambda: True, started=True, now=0.0)
    assert g.is_stale(6) and not g.is_stale(7)
    assert g.sample(7, "e7", lambda: False, started=True, now=0.0) == [
        (6, "e6", None),
        (7, "e7", None),
    ]


def test_lockstep_waits_while_the_classifier_lives_and_degrades_when_it_is_gone():
    g, lines = gate(lockstep=True, timeout=0.2)
    g.sample(6, "e6", lambda: True, started=True, now=0.0)
    assert g.check(now=100.0, started=True, gone_for=0.0) == []  # slow, not gone
    assert g.check(now=100.0, started=True, gone_for=0.3) == [(6, "e6", None)]
    assert not g.up and [lv for lv, _ in lines] == ["warning", "warning"]
    g.classification(cls(7))
    assert g.up and lines[-1][0] == "info"


def test_real_time_degrades_after_the_timeout_of_a_needed_class():
    g, lines = gate(lockstep=False, timeout=0.2)
    g.sample(6, "e6", lambda: True, started=True, now=1.0)
    assert g.check(now=1.1, started=True) == []
    assert g.check(now=1.3, started=True) == [(6, "e6", None)]
    assert not g.up and "within 0.2 s" in lines[-1][1]


def test_real_time_a_silent_classifier_is_down_only_while_estimates_flow():
    g, _ = gate(lockstep=False)
    g.check(now=5.0, started=True, estimates_flow=False, silent=True)
    assert g.up
    g.check(now=5.0, started=True, estimates_flow=True, silent=True)
    assert not g.up


def test_old_classifications_are_dropped():
    g, _ = gate()
    for k in range(30):
        g.classification(cls(k))
    assert min(g.classes) == 19 and max(g.classes) == 29
