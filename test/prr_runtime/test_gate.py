"""The sample gate: future stamps are refused before they move anything."""

import pytest

from prr_runtime.gate import Admit, SampleGate

MS = 1_000_000


def test_samples_in_order_are_new_and_advance_only_when_accepted():
    g = SampleGate(200 * MS)
    assert g.check(0, 0) is Admit.NEW
    g.accept(0)
    assert g.check(0, 0) is Admit.RESENT
    assert g.check(1 * MS, 0) is Admit.NEW
    assert g.last == 0  # checking alone moves nothing
    g.accept(1 * MS)
    assert g.check(0, 5 * MS) is Admit.STALE
    g.accept(0)  # accepting an older stamp never moves the gate back
    assert g.last == 1 * MS


def test_a_future_stamp_is_refused_and_leaves_the_stream_running():
    g = SampleGate(200 * MS)
    g.accept(10 * MS)
    wall_now = 1_797_000_000 * 1_000_000_000  # a tool stamping with the wall clock
    assert g.check(wall_now, 10 * MS) is Admit.FUTURE
    assert g.check(10 * MS + 200 * MS + 1, 10 * MS) is Admit.FUTURE
    assert g.rejected_future == 2
    assert g.last == 10 * MS
    assert g.check(11 * MS, 10 * MS) is Admit.NEW  # the real next sample still passes


def test_the_tolerance_bounds_the_lead_exactly():
    g = SampleGate(20 * MS)
    assert g.check(120 * MS, 100 * MS) is Admit.NEW
    assert g.check(120 * MS + 1, 100 * MS) is Admit.FUTURE
    # before the first /clock a sim-time node reads 0: sample 0 and a clock period pass
    assert g.check(0, 0) is Admit.NEW
    assert g.check(10 * MS, 0) is Admit.NEW


def test_a_future_stamp_never_counts_as_re_sent():
    g = SampleGate(0)
    g.accept(5 * MS)
    assert g.check(5 * MS, 4 * MS) is Admit.FUTURE


def test_describe_names_the_lead():
    text = SampleGate.describe(Admit.FUTURE, 3_500 * MS, 0, 1_000 * MS)
    assert "2.500 s ahead" in text


def test_a_negative_tolerance_is_refused():
    with pytest.raises(ValueError, match="negative"):
        SampleGate(-1)
