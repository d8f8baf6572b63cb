"""Classification and planner events as DiagnosticArray, both ways."""

import pytest

from prr_msgs_py import status
from prr_msgs_py.convert import MessageError


def test_classification_round_trip():
    msg = status.classification_to_msg(7_000_000, True, 0.93, 2, (0.01, 0.04, 0.95))
    assert msg.status[0].message == "clamping at chain 3"
    assert status.classification_from_msg(msg) == (7_000_000, True, 0.93, 2, (0.01, 0.04, 0.95))


def test_event_round_trip():
    msg = status.event_to_msg(12_000_000, "detection", "[10, 0, 0]")
    assert status.event_from_msg(msg) == (12_000_000, "detection", "[10, 0, 0]")


@pytest.mark.parametrize("bad", [dict(p=1.5), dict(p=float("nan")), dict(chain=3)])
def test_bad_classification_rejected(bad):
    kw = {"p": 0.5, "chain": 0} | bad
    with pytest.raises(MessageError):
        status.classification_to_msg(0, False, kw["p"], kw["chain"], (0.3, 0.3, 0.4))


def test_malformed_message_rejected():
    msg = status.classification_to_msg(0, False, 0.2, 1, (0.2, 0.7, 0.1))
    msg.status[0].values[1].value = "lots"
    with pytest.raises(MessageError, match="malformed"):
        status.classification_from_msg(msg)
    with pytest.raises(MessageError, match="expected one status"):
        status.event_from_msg(msg)
