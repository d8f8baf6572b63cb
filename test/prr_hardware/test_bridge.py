"""The bridge core: sequencing, stamps, freshness, commands and the watchdog (no ROS)."""

import math

import pytest

from prr_hardware import udp_protocol as p
from prr_hardware.bridge import BridgeConfig, BridgeCore, Link
from prr_hardware.udp_protocol import DUPLICATE, NEW, OLD, SequenceTracker

PEER = ("127.0.0.1", 47110)
DT = 1_000_000
WALL0 = 1_700_000_000_123_456_789  # ns


def state(seq, sample, flags=p.STATE_FTS_VALID, dt=DT, q0=0.1):
    return p.encode_state(
        seq, sample, (q0,) * 6, (0.0,) * 6, (0.5,) * 3 + (0.0,) * 3, (1, 2, 0, 0, 0, 3), flags, dt
    )


class Clock:
    """Feeds a core one datagram per sample at t = t0 + sample * dt + delay."""

    def __init__(self, core):
        self.core = core

    def rx(self, seq, sample, delay=0.0, data=None, addr=PEER):
        now = 10.0 + sample * 1e-3 + delay
        data = state(seq, sample) if data is None else data
        return self.core.on_datagrams([(data, addr)], now, WALL0 + round((now - 10.0) * 1e9))


def make(**kw):
    return BridgeCore(BridgeConfig(**kw), PEER)


def test_sequence_tracker_drops_duplicates_and_old_and_counts_gaps():
    t = SequenceTracker()
    assert [t.check(s) for s in (5, 6, 6, 4, 9, 10, 8, 20)] == [
        NEW,
        NEW,
        DUPLICATE,
        OLD,
        NEW,
        NEW,
        OLD,
        NEW,
    ]
    assert (t.accepted, t.duplicates, t.old, t.gaps, t.lost) == (5, 1, 2, 2, 2 + 9)


def test_stamps_are_epoch_plus_sample_on_the_grid():
    core = make()
    c = Clock(core)
    (s,), ev = c.rx(1, 0)
    assert core.epoch_ns == (WALL0 // DT) * DT and s.stamp_ns == core.epoch_ns
    assert any("first sample" in e.text for e in ev)
    for n in range(1, 50):  # network jitter never enters the stamps
        (s,), _ = c.rx(n + 1, n, delay=(n % 3) * 4e-4)
        assert s.stamp_ns == core.epoch_ns + n * DT and s.stamp_ns % DT == 0
    assert s.q == (0.1,) * 6 and s.wrench == (1, 2, 0, 0, 0, 3) and not s.repeat
    zero = make(stamp_origin="zero")
    (s,), _ = Clock(zero).rx(1, 7)
    assert s.stamp_ns == 7 * DT


def test_epoch_of_a_target_already_running_is_its_virtual_start():
    core = make()
    (s,), _ = Clock(core).rx(100, 500)
    assert s.stamp_ns == (WALL0 // DT) * DT + round(0.5e9)
    assert core.epoch_ns == s.stamp_ns - 500 * DT


def test_duplicates_old_gaps_and_rejects_are_counted_never_published():
    core = make()
    c = Clock(core)
    assert len(c.rx(1, 0)[0]) == 1
    assert c.rx(1, 0)[0] == []  # duplicate sequence
    assert len(c.rx(4, 1)[0]) == 1  # gap of 2 datagrams
    assert c.rx(3, 2)[0] == []  # older sequence
    assert c.rx(5, 0)[0] == []  # sample counter went back
    bad = bytearray(state(6, 3))
    bad[40] ^= 1
    assert c.rx(6, 3, data=bytes(bad))[0] == []  # CRC
    assert c.rx(6, 3, data=state(6, 3, dt=2 * DT))[0] == []  # sample time mismatch
    assert c.rx(6, 3, addr=("127.0.0.1", 9))[0] == []  # foreign sender
    assert c.rx(6, 3, addr=("127.0.0.2", 47110))[0] == []
    nan = p.with_crc(bytearray(state(6, 3))[:32] + b"\xff" * 192 + bytes(4))
    assert c.rx(6, 3, data=nan)[0] == []
    assert len(c.rx(6, 3)[0]) == 1
    f = core.faults.counts
    assert f == {
        "duplicate datagram dropped": 1,
        "old datagram dropped": 1,
        "rejected datagram: sample counter went back": 1,
        "rejected datagram: crc": 1,
        "rejected datagram: sample time mismatch": 1,
        "datagram from a foreign sender dropped": 2,
        "rejected datagram: non_finite": 1,
    }
    assert (core.rx.gaps, core.rx.lost) == (1, 2)  # 1 -> 4: seq 2 and 3 missing (3 came late)
    assert core.published == 3


def test_a_target_holding_its_first_sample_is_not_late_when_it_starts():
    core = make(max_age=0.005)
    for now, seq, n in ((10.0, 1, 0), (10.06, 2, 1), (10.061, 3, 2), (10.062, 4, 3)):
        out, _ = core.on_datagrams([(state(seq, n), PEER)], now, WALL0)
        assert [s.sample for s in out] == [n]  # held 60 ms without a repeat
    held = make(max_age=0.005)
    for now, seq, n in ((10.0, 1, 0), (10.1, 2, 0), (10.15, 3, 1), (10.151, 4, 2)):
        out, _ = held.on_datagrams([(state(seq, n), PEER)], now, WALL0)
        assert [s.sample for s in out] == [n]  # re-sent once, answered 50 ms later
    out, _ = held.on_datagrams([(state(5, 3), PEER)], 10.160, WALL0)
    assert out == [] and held.faults.counts == {"stale datagram dropped": 1}  # 8 ms late


def test_repeated_sample_is_published_again_with_its_stamp():
    core = make()
    c = Clock(core)
    (a,), _ = c.rx(1, 0)
    (b,), _ = core.on_datagrams([(state(2, 0), PEER)], 10.1, WALL0 + 10**8)
    assert b.repeat and b.stamp_ns == a.stamp_ns and core.repeats == 1


def test_wrench_only_with_a_valid_sensor_reading():
    core = make()
    (s,), _ = Clock(core).rx(1, 0, data=state(1, 0, flags=0))
    assert s.wrench is None


def test_late_datagrams_are_stale_and_dropped():
    core = make(max_age=0.005)
    c = Clock(core)
    for n in range(10):
        assert len(c.rx(n + 1, n, delay=0.0005)[0]) == 1
    assert c.rx(11, 10, delay=0.008)[0] == []  # 8 ms late > 5 ms
    assert core.faults.counts == {"stale datagram dropped": 1}
    assert len(c.rx(12, 11, delay=0.004)[0]) == 1
    off = make(max_age=0.0)
    co = Clock(off)
    co.rx(1, 0)
    assert len(co.rx(2, 1, delay=5.0)[0]) == 1  # no age check


def command(core, sample, tau=(1.0, 2.0, 3.0), now=11.0):
    return core.on_command(core.stamp_of(sample), tau, now)


def test_commands_answer_published_samples_in_order():
    core = make(torque_limit=10.0)
    c = Clock(core)
    for n in range(5):
        c.rx(n + 1, n)
    m = p.parse_command(command(core, 4))
    assert (m.seq, m.sample, m.flags, m.tau) == (1, 4, 0, (1.0, 2.0, 3.0)) and core.armed
    assert command(core, 3) is None  # older than one answered
    assert command(core, 5) is None  # not published yet
    assert core.on_command(core.stamp_of(4) + 1, (0, 0, 0), 11.0) is None  # off the grid
    m = p.parse_command(command(core, 4, tau=(50.0, -50.0, 1.0)))
    assert m.tau == (10.0, -10.0, 1.0) and m.seq == 2  # clipped, re-answer allowed
    for n in range(5, 40):
        c.rx(n + 1, n)
    assert command(core, 15) is None  # 24 samples = 24 ms old > max_age
    assert p.parse_command(command(core, 30)).sample == 30
    assert core.faults.counts["torque command clipped"] == 1
    assert core.faults.counts["stale torque command dropped"] >= 2
    empty = make()
    assert empty.on_command(0, (0, 0, 0), 1.0) is None


def test_watchdog_trips_after_timeout_sends_safe_stop_and_publishes_nothing_stale():
    core = make(timeout=0.02, safe_period=0.01, latch=True)
    c = Clock(core)
    for n in range(10):
        c.rx(n + 1, n)
    assert core.poll(10.5)[0] is None  # not armed yet: no command went out
    command(core, 9, now=10.0095)
    last = 10.0095  # armed by the command: the silence counts from then (sample 9 came earlier)
    assert core.poll(last + 0.019)[0] is None and core.link is Link.RUNNING
    assert 0.0005 < core.next_wakeup(last + 0.019) <= 0.0011
    safe, ev = core.poll(last + 0.0201)
    m = p.parse_command(safe)
    assert m.safe_stop and m.sample == 9 and m.tau == (0.0, 0.0, 0.0)
    assert core.link is Link.TRIPPED and core.trips == 1 and core.latched
    assert ev[0].level == "error" and "20.1 ms" in ev[0].text
    assert core.poll(last + 0.025)[0] is None
    assert p.parse_command(core.poll(last + 0.031)[0]).safe_stop  # every safe_period
    assert command(core, 9) is None  # dropped while tripped
    # the target comes back: stale queued datagrams dropped, only the newest is used
    batch = [(state(11 + i, 10 + i), PEER) for i in range(5)]
    out, ev = core.on_datagrams(batch, last + 0.2, WALL0 + 2 * 10**8)
    assert [s.sample for s in out] == [14] and core.link is Link.RUNNING
    assert any("latched" in e.text for e in ev)
    assert core.faults.counts["stale datagram dropped"] == 4
    m = p.parse_command(command(core, 14, now=last + 0.2))  # latched: replaced by a safe stop
    assert m.safe_stop and m.sample == 14
    ok, _ = core.rearm()
    assert ok and not core.latched
    assert not p.parse_command(command(core, 14, now=last + 0.2)).safe_stop


def test_unlatched_trip_forwards_again_when_the_target_is_back():
    core = make(latch=False)
    c = Clock(core)
    c.rx(1, 0)
    command(core, 0, now=10.0)
    assert core.poll(10.03)[0] is not None and core.link is Link.TRIPPED
    assert core.rearm() == (False, "not latched")
    (s,), _ = c.rx(2, 100)
    assert s.sample == 100 and not core.latched
    assert not p.parse_command(command(core, 100, now=10.1)).safe_stop


def test_a_stalled_host_trips_before_it_looks_at_what_queued():
    core = make()
    c = Clock(core)
    for n in range(5):
        c.rx(n + 1, n)
    command(core, 4, now=10.0045)
    # the host did not run for 30 ms: 30 datagrams wait in the socket
    now = 10.004 + 0.030
    safe, _ = core.poll(now)
    assert safe is not None and core.link is Link.TRIPPED
    batch = [(state(6 + i, 5 + i), PEER) for i in range(30)]
    out, _ = core.on_datagrams(batch, now, WALL0 + 34 * 10**6)
    assert [s.sample for s in out] == [34]


def test_arming_late_does_not_trip_at_once():
    core = make()
    c = Clock(core)
    c.rx(1, 0)  # at t = 10.0; the graph answers only 50 ms later (start-up)
    assert p.parse_command(command(core, 0, now=10.05)).sample == 0
    assert core.poll(10.06)[0] is None and core.link is Link.RUNNING
    assert core.poll(10.0701)[0] is not None  # 20 ms after arming


def test_rearm_refused_while_the_target_is_silent():
    core = make()
    Clock(core).rx(1, 0)
    command(core, 0, now=10.0)
    core.poll(10.05)
    ok, text = core.rearm()
    assert not ok and "tripped" in text


def test_target_flags_are_logged_on_change():
    core = make()
    c = Clock(core)
    _, ev = c.rx(1, 0, data=state(1, 0, flags=p.STATE_FTS_VALID | p.STATE_COMMAND_TIMEOUT))
    assert any("command timeout" in e.text for e in ev)
    _, ev = c.rx(2, 1, data=state(2, 1, flags=p.STATE_FTS_VALID | p.STATE_COMMAND_TIMEOUT))
    assert not any("command timeout" in e.text for e in ev)
    _, ev = c.rx(3, 2, data=state(3, 2, flags=p.STATE_FTS_VALID | p.STATE_DEVICE_FAULT))
    texts = [e.text for e in ev]
    assert any("device fault" in t for t in texts) and any("cleared" in t for t in texts)


def test_config_is_validated():
    with pytest.raises(ValueError):
        BridgeConfig(sample_time_ns=0)
    with pytest.raises(ValueError):
        BridgeConfig(stamp_origin="gps")
    with pytest.raises(ValueError):
        BridgeConfig(timeout=-1.0)
    with pytest.raises(ValueError):
        BridgeConfig(torque_limit=math.nan)
