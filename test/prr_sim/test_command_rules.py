"""The real-time command rules shared by udp_device's target and the plant's realtime mode."""

import pytest

from prr_sim import command_rules as rules


@pytest.mark.parametrize(
    ("answers", "sample", "held", "why"),
    [
        (5, 5, None, None),  # the first command, for the current sample
        (3, 5, None, None),  # a late first command is still the newest
        (6, 5, None, rules.FUTURE),
        (6, 5, 4, rules.FUTURE),
        (4, 5, 4, None),  # the held one again: not older
        (5, 5, 4, None),
        (3, 5, 4, rules.OLDER),  # out of order
    ],
)
def test_refusal(answers, sample, held, why):
    assert rules.refusal(answers, sample, held) == why


def test_too_old_is_more_than_max_age_samples():
    assert not rules.too_old(120, 100, 20)
    assert rules.too_old(121, 100, 20)
    assert not rules.too_old(100, 100, 0)
    assert rules.too_old(101, 100, 0)
