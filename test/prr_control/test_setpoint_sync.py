"""The controller's set-point synchronisation, without ROS."""

import pytest

from prr_control.setpoint_sync import LATEST, LOCKSTEP, Command, SetpointSync

MS = 1_000_000


class Log:
    def __init__(self):
        self.faults, self.lines = [], []

    def fault(self, reason, detail):
        self.faults.append(reason)

    def log(self, level, text):
        self.lines.append((level, text))


def make(mode=LOCKSTEP, timeout=0.5, startup=30.0):
    rec = Log()
    return SetpointSync(mode, timeout, startup, rec.fault, rec.log), rec


def test_lockstep_commands_each_sample_with_its_own_setpoint_in_either_order():
    s, _ = make()
    assert s.store(1 * MS, "sp1", 0.0) is None  # set-point first: kept
    assert s.joint_state(1 * MS, "q1", "qd1", 0.0) == Command(1 * MS, "q1", "qd1", "sp1")
    assert s.joint_state(2 * MS, "q2", "qd2", 0.0) is None  # joint state first: it waits
    assert s.pending[0] == 2 * MS
    assert s.store(2 * MS, "sp2", 0.1) == Command(2 * MS, "q2", "qd2", "sp2")
    assert s.pending is None
    assert set(s.setpoints) == {2 * MS}  # older ones pruned


def test_lockstep_drops_stale_setpoints_and_counts_them():
    s, rec = make()
    s.store(3 * MS, "sp3", 0.0)
    s.joint_state(3 * MS, "q", "qd", 0.0)
    assert s.wants(3 * MS, last_js=3 * MS) is False  # the answer to a re-sent sample
    assert rec.faults == []
    assert s.wants(2 * MS, last_js=3 * MS) is False  # one already stored: a repeat
    assert rec.faults == []
    s.store(4 * MS, "sp4", 0.0)
    s.joint_state(4 * MS, "q", "qd", 0.0)
    s.joint_state(6 * MS, "q", "qd", 0.0)  # waits for 6
    assert s.wants(5 * MS, last_js=6 * MS) is False  # never stored, behind: stale
    assert rec.faults == ["stale set-point ignored"]
    assert s.wants(4 * MS, last_js=3 * MS) is True


def test_lockstep_waits_while_the_planner_is_alive_and_gives_up_when_it_is_gone():
    s, rec = make(timeout=0.5)
    s.commanded = True
    s.joint_state(5 * MS, "q", "qd", now=0.0)
    assert s.check(now=10.0, planner_gone_for=0.0) is None  # slow, not gone
    assert s.check(now=10.0, planner_gone_for=0.4) is None
    cmd = s.check(now=10.0, planner_gone_for=0.6)
    assert cmd == Command(5 * MS, "q", "qd", None) and s.planner_lost
    assert rec.faults == ["no set-point in time: safe state"]
    assert rec.lines[-1][0] == "warning" and "0.600 s" in rec.lines[-1][1]
    # lost: the next samples get the safe state at once, until a set-point comes back
    assert s.joint_state(6 * MS, "q", "qd", 10.0) == Command(6 * MS, "q", "qd", None)
    assert s.wants(6 * MS, last_js=6 * MS) is False and not s.planner_lost  # behind: wait again
    assert s.joint_state(7 * MS, "q", "qd", 10.0) is None


def test_before_the_first_command_the_startup_timeout_counts():
    s, _ = make(timeout=0.5, startup=2.0)
    s.joint_state(0, "q", "qd", now=0.0)
    assert s.check(now=1.5, planner_gone_for=99.0) is None
    assert s.check(now=2.5, planner_gone_for=0.0) == Command(0, "q", "qd", None)
    assert not s.planner_lost  # nothing was commanded yet: not a lost planner


def test_latest_uses_the_newest_setpoint_not_after_the_sample_and_notices_a_stop():
    s, rec = make(LATEST, timeout=0.05)
    assert s.joint_state(1 * MS, "q", "qd", 0.0) == Command(1 * MS, "q", "qd", None)
    s.commanded = True
    s.store(1 * MS, "sp1", 0.0)
    s.store(3 * MS, "sp3", 0.0)
    assert s.joint_state(2 * MS, "q", "qd", 0.01).setpoint == "sp1"
    assert s.joint_state(4 * MS, "q", "qd", 0.02).setpoint == "sp3"
    assert s.joint_state(5 * MS, "q", "qd", 0.2).setpoint is None  # 0.2 s without one
    assert s.planner_lost and rec.lines[-1][0] == "warning"
    s.store(5 * MS, "sp5", 0.2)
    assert not s.planner_lost and s.joint_state(5 * MS, "q", "qd", 0.2).setpoint == "sp5"


def test_an_invalid_setpoint_gives_that_sample_the_safe_state():
    s, _ = make()
    s.joint_state(1 * MS, "q", "qd", 0.0)
    assert s.store(1 * MS, None, 0.0) == Command(1 * MS, "q", "qd", None)


def test_unknown_mode_is_refused():
    with pytest.raises(ValueError, match="lockstep or latest"):
        SetpointSync("fast", 0.5, 1.0)
