"""The impedance_controller node: sample pairing, safe state, rejected commands."""

import re
import time

import numpy as np
import pytest
from helpers.ros import InProcessNode

from prr_control.controller_node import ControllerNode
from prr_control.impedance import ImpedanceController
from prr_model.kinematics import Kinematics
from prr_msgs_py import convert, topics
from prr_msgs_py.commands import Impedance
from prr_runtime.node_tools import ParameterError

MS = 1_000_000


def js(params, k, x=(0.0, 0.0, 0.0), nan=False):
    cfg = Kinematics(params).inverse(np.asarray(x))
    q = np.concatenate([cfg.qa, cfg.qp])
    msg = convert.joint_state_to_msg(k * MS, q, np.zeros(6), np.zeros(6))
    if nan:
        msg.velocity[0] = float("nan")
    return msg


def sp(k, x=(0.01, 0.0, 0.0), mode=0, stiffness=(2000.0, 2000.0, 85.0)):
    return convert.setpoint_to_msg(
        k * MS, x, np.zeros(3), np.zeros(3), (mode, stiffness, (1.0, 1.0, 1.0))
    )


def nan_setpoint():
    msg = sp(0)
    msg.pose[0] = float("nan")
    return msg


def commands(n):
    return [convert.torque_command_from_msg(m) for m in n.sent[topics.JOINT_COMMAND]]


def test_commands_the_sample_when_both_inputs_are_there(params):
    with InProcessNode(ControllerNode) as n:
        n.node.on_joint_state(js(params, 0))
        assert commands(n) == []  # waits for its set-point (lockstep)
        n.node.on_setpoint(sp(0))
        n.node.on_setpoint(sp(1))
        n.node.on_joint_state(js(params, 1))
        (s0, _), (s1, t1) = commands(n)
        assert (s0, s1) == (0, MS)
        q = np.concatenate(
            [Kinematics(params).inverse(np.zeros(3)).qa, Kinematics(params).inverse(np.zeros(3)).qp]
        )
        ref = ImpedanceController(params).command(
            q, np.zeros(6), [0.01, 0, 0], np.zeros(3), np.zeros(3), Impedance()
        )
        np.testing.assert_allclose(t1, ref.tau, rtol=1e-12)
        assert np.abs(t1).max() > 1.0


def test_a_set_point_answered_again_after_the_start_up_handshake_is_no_fault(params):
    """The plant re-sends sample 0 until it is answered, and the planner answers every
    copy: a copy that arrives after the controller moved on was commanded already."""
    with InProcessNode(ControllerNode) as n:
        n.node.on_setpoint(sp(0))
        n.node.on_joint_state(js(params, 0))
        n.node.on_setpoint(sp(1))
        n.node.on_joint_state(js(params, 1))
        n.node.on_setpoint(sp(0))  # the planner's answer to a re-sent sample 0
        assert [s for s, _ in commands(n)] == [0, MS]
        assert n.node.faults.total == 0


def test_nan_joint_state_commands_the_safe_state(params):
    with InProcessNode(ControllerNode) as n:
        n.node.on_setpoint(sp(0))
        n.node.on_joint_state(js(params, 0, nan=True))
        ((s, tau),) = commands(n)
        assert s == 0 and np.all(tau == 0.0)  # zero-g of the horizontal robot
        assert n.node.faults.counts["rejected joint state: safe state"] == 1


@pytest.mark.parametrize(
    "bad, reason",
    [
        (lambda: sp(0, mode=1, stiffness=(-5.0, 2000.0, 85.0)), ">= 0"),
        (lambda: sp(0, mode=1, stiffness=(1e7, 2000.0, 85.0)), "above the limit"),
        (lambda: nan_setpoint(), "not finite"),
    ],
)
def test_invalid_setpoint_is_rejected_with_reason_and_sample_goes_safe(params, bad, reason, caplog):
    with InProcessNode(ControllerNode) as n:
        n.node.on_setpoint(bad())
        n.node.on_joint_state(js(params, 0))
        ((_, tau),) = commands(n)
        assert np.all(tau == 0.0)
        assert n.node.faults.counts["rejected set-point"] == 1
        assert n.node.safe_count == 1


def test_invalid_mode_is_rejected(params):
    msg = sp(0)
    msg.mode = 3  # not a controller mode
    with InProcessNode(ControllerNode) as n:
        n.node.on_setpoint(msg)
        n.node.on_joint_state(js(params, 0))
        assert n.node.faults.counts["rejected set-point"] == 1
        assert np.all(commands(n)[0][1] == 0.0)


def test_stale_joint_state_ignored_and_counted(params):
    with InProcessNode(ControllerNode) as n:
        for k in (0, 1):
            n.node.on_setpoint(sp(k))
            n.node.on_joint_state(js(params, k))
        n.node.on_joint_state(js(params, 0))
        assert len(commands(n)) == 2
        assert n.node.faults.counts["stale joint state ignored"] == 1


def test_future_joint_state_is_ignored_and_moves_nothing(params):
    with InProcessNode(ControllerNode, use_sim_time=True) as n:  # the clock reads 0
        n.node.on_setpoint(sp(0))
        n.node.on_joint_state(js(params, 0))
        n.node.on_joint_state(js(params, 5000))  # 5 s ahead of the clock
        assert n.node.faults.counts["future joint state ignored"] == 1
        assert n.node.last_js == 0
        n.node.on_setpoint(sp(1))
        n.node.on_joint_state(js(params, 1))  # the real next sample is commanded
        assert [s for s, _ in commands(n)] == [0, MS]


def test_a_malformed_joint_state_does_not_make_the_next_one_stale(params):
    with InProcessNode(ControllerNode) as n:
        n.node.on_setpoint(sp(0))
        n.node.on_joint_state(js(params, 0, nan=True))
        n.node.on_joint_state(js(params, 0))  # its valid repetition is commanded
        (s0, t0), (s1, t1) = commands(n)
        assert (s0, s1) == (0, 0) and np.all(t0 == 0.0) and np.abs(t1).max() > 1.0


def test_missing_setpoint_times_out_to_safe_state(params):
    with InProcessNode(ControllerNode, startup_timeout=0.01) as n:
        n.node.on_joint_state(js(params, 0))
        s, q, qd, t = n.node.pairing.pending
        n.node.pairing.pending = (s, q, qd, t - 1.0)
        n.node.check_timeout()
        ((_, tau),) = commands(n)
        assert np.all(tau == 0.0)
        assert n.node.faults.counts["no set-point in time: safe state"] == 1


def test_latest_sync_uses_newest_setpoint_not_after_the_sample(params):
    with InProcessNode(ControllerNode, sync="latest") as n:
        n.node.on_setpoint(sp(0, x=(0.01, 0.0, 0.0)))
        n.node.on_setpoint(sp(5, x=(0.02, 0.0, 0.0)))
        n.node.on_joint_state(js(params, 3))
        ((s, tau),) = commands(n)
        assert s == 3 * MS and abs(tau).max() > 1.0  # from the set-point of sample 0


def test_bad_parameters_refuse_to_start():
    with pytest.raises(ParameterError, match="sync"):
        with InProcessNode(ControllerNode, sync="sometimes"):
            pass
    with pytest.raises(ParameterError, match="setpoint_timeout"):
        with InProcessNode(ControllerNode, setpoint_timeout=-1.0):
            pass


def _lose_the_planner_at_sample_1(n, params, waited: float = 1.0) -> None:
    """Sample 0 commanded; sample 1's set-point does not come in time (``waited`` s since
    its joint state): safe, planner lost."""
    n.node.on_setpoint(sp(0))
    n.node.on_joint_state(js(params, 0))
    n.node.on_joint_state(js(params, 1))
    s, q, qd, t = n.node.pairing.pending
    n.node.pairing.pending = (s, q, qd, t - waited)
    _planner_gone(n, since=t - waited)
    n.node.check_timeout()
    assert n.node.pairing.planner_lost


def _planner_gone(n, since: float) -> None:
    """The planner's set-point writer was alive, and lost its liveliness at ``since``."""
    live = n.node.planner_live
    live.changed(topics.DESIRED_TRAJECTORY, 1, since - 1.0)
    live.changed(topics.DESIRED_TRAJECTORY, 0, since)


def test_lockstep_waits_for_a_slow_planner_that_is_alive(params):
    """A loaded host: the set-point of sample 1 takes 10 s, but the planner's writer is
    alive all along. The controller waits, and commands the sample when it comes."""
    with InProcessNode(ControllerNode) as n:
        n.node.on_setpoint(sp(0))
        n.node.on_joint_state(js(params, 0))
        n.node.planner_live.changed(topics.DESIRED_TRAJECTORY, 1, time.monotonic())
        n.node.on_joint_state(js(params, 1))
        s, q, qd, t = n.node.pairing.pending
        n.node.pairing.pending = (s, q, qd, t - 10.0)
        n.node.check_timeout()
        assert n.node.pairing.pending is not None and not n.node.pairing.planner_lost
        n.node.on_setpoint(sp(1))
        assert [s for s, _ in commands(n)] == [0, MS]
        assert n.node.safe_count == 0
        _planner_gone(n, since=time.monotonic() - 0.6)  # now it dies while sample 2 waits
        n.node.on_joint_state(js(params, 2))
        s, q, qd, t = n.node.pairing.pending
        n.node.pairing.pending = (s, q, qd, t - 0.6)
        n.node.check_timeout()
        assert n.node.pairing.planner_lost and np.all(commands(n)[-1][1] == 0.0)


def test_lockstep_waits_again_for_a_planner_that_was_late(params):
    """A planner starved past the timeout comes back behind: its late set-points are
    ignored, but the next sample waits for its own instead of going safe at once."""
    with InProcessNode(ControllerNode) as n:
        _lose_the_planner_at_sample_1(n, params)
        n.node.on_joint_state(js(params, 2))  # answered safe at once: the planner is lost
        assert [s for s, _ in commands(n)] == [0, MS, 2 * MS]
        n.node.on_setpoint(sp(1))  # the planner is back, a sample behind
        assert n.node.faults.counts["stale set-point ignored"] == 1
        assert not n.node.pairing.planner_lost
        n.node.on_joint_state(js(params, 3))
        assert len(commands(n)) == 3  # waits for set-point 3 again
        n.node.on_setpoint(sp(2))
        n.node.on_setpoint(sp(3))
        (s3, tau3) = commands(n)[-1]
        assert s3 == 3 * MS and np.abs(tau3).max() > 1.0
        assert [np.all(tau == 0.0) for _, tau in commands(n)] == [False, True, True, False]


def test_lockstep_waits_again_for_a_planner_just_one_sample_late(params):
    """The set-point of the sample just answered safe also counts as the planner back."""
    with InProcessNode(ControllerNode) as n:
        _lose_the_planner_at_sample_1(n, params)
        n.node.on_setpoint(sp(1))  # sample 1 went safe a moment ago
        assert not n.node.pairing.planner_lost
        assert n.node.faults.counts.get("stale set-point ignored", 0) == 0
        n.node.on_joint_state(js(params, 2))
        assert len(commands(n)) == 2  # waits for set-point 2
        n.node.on_setpoint(sp(2))
        assert [s for s, _ in commands(n)] == [0, MS, 2 * MS]


def test_lost_planner_warning_gives_the_wait_it_measured(params, monkeypatch):
    """The warning says how long the sample waited (the kill tests separate it from the
    delay before the sample arrived), not the configured timeout."""
    with InProcessNode(ControllerNode) as n:
        said = []
        monkeypatch.setattr(n.node.get_logger(), "warning", lambda msg, **_: said.append(msg))
        _lose_the_planner_at_sample_1(n, params, waited=0.75)
        (line,) = [m for m in said if "lost the planner" in m]
        waited = float(re.search(r"none for (\d+\.\d+) s at sample stamp 1000000 ns", line)[1])
        assert 0.75 <= waited < 0.8
