"""Stamp conversions: exact integer nanoseconds, in-place fill, range checks."""

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock

from prr_msgs_py import clock_msg, ns_to_stamp, stamp_to_ns

LARGE_NS = 1_700_000_000_123_456_789
MAX_NS = (2**31 - 1) * 1_000_000_000 + 999_999_999
MIN_NS = -(2**31) * 1_000_000_000


def test_large_stamp_is_exact():
    stamp = ns_to_stamp(LARGE_NS)
    assert (stamp.sec, stamp.nanosec) == (1_700_000_000, 123_456_789)
    assert stamp_to_ns(stamp) == LARGE_NS


@pytest.mark.parametrize(
    "ns, sec, nanosec",
    [
        (0, 0, 0),
        (1, 0, 1),
        (999_999_999, 0, 999_999_999),
        (1_000_000_000, 1, 0),
        (LARGE_NS + 1, 1_700_000_000, 123_456_790),
        (MAX_NS, 2**31 - 1, 999_999_999),
        (-1, -1, 999_999_999),
        (MIN_NS, -(2**31), 0),
    ],
)
def test_round_trip_exact(ns, sec, nanosec):
    stamp = ns_to_stamp(ns)
    assert (stamp.sec, stamp.nanosec) == (sec, nanosec)
    assert type(stamp.sec) is int and type(stamp.nanosec) is int
    back = stamp_to_ns(stamp)
    assert back == ns and type(back) is int


def test_numpy_integer_is_exact():
    stamp = ns_to_stamp(np.int64(LARGE_NS))
    assert (stamp.sec, stamp.nanosec) == (1_700_000_000, 123_456_789)
    assert type(stamp.sec) is int


def test_fills_given_time_in_place():
    stamp = Time(sec=5, nanosec=7)
    out = ns_to_stamp(LARGE_NS, stamp)
    assert out is stamp
    assert (stamp.sec, stamp.nanosec) == (1_700_000_000, 123_456_789)


def test_float_is_rejected():
    with pytest.raises(TypeError):
        ns_to_stamp(1.5e18)


@pytest.mark.parametrize("ns", [MAX_NS + 1, MIN_NS - 1, 10**30])
def test_out_of_int32_range_is_rejected_and_msg_untouched(ns):
    stamp = Time(sec=3, nanosec=4)
    with pytest.raises(ValueError, match="int32"):
        ns_to_stamp(ns, stamp)
    assert (stamp.sec, stamp.nanosec) == (3, 4)


def test_stamp_to_ns_rejects_unnormalized_nanosec():
    with pytest.raises(ValueError, match="nanosec"):
        stamp_to_ns(Time(sec=1, nanosec=1_000_000_000))


def test_clock_msg_new_and_reused():
    msg = clock_msg(LARGE_NS)
    assert isinstance(msg, Clock)
    assert (msg.clock.sec, msg.clock.nanosec) == (1_700_000_000, 123_456_789)
    reused = clock_msg(2_000_000_001, msg)
    assert reused is msg
    assert (msg.clock.sec, msg.clock.nanosec) == (2, 1)
    assert stamp_to_ns(msg.clock) == 2_000_000_001
