"""Conversions between integer nanoseconds and ``builtin_interfaces/Time`` stamps.

Stamps are simulated (or ROS) time in integer nanoseconds; Python ints keep them exact.
"""

import operator

from builtin_interfaces.msg import Time
from rosgraph_msgs.msg import Clock

NS_PER_S = 1_000_000_000
_SEC_MIN = -(2**31)
_SEC_MAX = 2**31 - 1


def stamp_to_ns(stamp: Time) -> int:
    """Return the time of ``stamp`` in integer nanoseconds.

    Raises ``ValueError`` if ``stamp.nanosec`` is outside [0, 1e9) and ``TypeError`` if a field
    is not an integer.
    """
    sec = operator.index(stamp.sec)
    nanosec = operator.index(stamp.nanosec)
    if not 0 <= nanosec < NS_PER_S:
        raise ValueError(f"nanosec {nanosec} is outside [0, {NS_PER_S})")
    return sec * NS_PER_S + nanosec


def split_ns(ns: int) -> tuple[int, int]:
    """``(sec, nanosec)`` of ``ns`` integer nanoseconds, checked as in :func:`ns_to_stamp`."""
    sec, nanosec = divmod(operator.index(ns), NS_PER_S)
    if not _SEC_MIN <= sec <= _SEC_MAX:
        raise ValueError(f"{ns} ns does not fit a Time stamp (sec {sec} is outside int32)")
    return sec, nanosec


def ns_to_stamp(ns: int, msg: Time | None = None) -> Time:
    """Return a ``Time`` holding ``ns`` integer nanoseconds, filling ``msg`` in place if given.

    Raises ``TypeError`` for a non-integer ``ns`` (floats would lose nanoseconds) and
    ``ValueError`` if the seconds do not fit the message's int32 ``sec``; ``msg`` is left
    unchanged on error.
    """
    sec, nanosec = split_ns(ns)
    if msg is None:
        msg = Time()
    msg.sec = sec
    msg.nanosec = nanosec
    return msg


def clock_msg(ns: int, msg: Clock | None = None) -> Clock:
    """Return a ``/clock`` message for time ``ns`` [ns], filling ``msg`` in place if given."""
    if msg is None:
        msg = Clock()
    ns_to_stamp(ns, msg.clock)
    return msg
