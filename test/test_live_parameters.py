"""Parameters through the parameter services, as `ros2 param set/describe` use them: a live
parameter gets the start-up checks and applies at once; any other is read-only and says so."""

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from prr_control.controller_node import ControllerNode
from prr_estimation.observer_node import ObserverNode
from prr_msgs_py.commands import Impedance, Mode
from prr_reaction.planner import REACTION_LIMITS as D_LIMITS
from prr_reaction.planner_node import PlannerNode


@pytest.fixture
def served():
    """start(NodeClass) -> (node, call): call(method, *args) runs a parameter-service call."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    client_node = rclpy.create_node("param_cli", context=ctx)
    ex.add_node(client_node)
    made = []

    def start(cls):
        node = cls(context=ctx)
        made.append(node)
        ex.add_node(node)
        client = AsyncParameterClient(client_node, node.get_name())
        assert client.wait_for_services(timeout_sec=10.0)

        def call(method, *args):
            fut = getattr(client, method)(*args)
            ex.spin_until_future_complete(fut, timeout_sec=10.0)
            assert fut.done()
            return fut.result()

        return node, call

    yield start
    for n in made:
        n.destroy_node()
    client_node.destroy_node()
    rclpy.try_shutdown(context=ctx)


def _set(call, name, value):
    (r,) = call("set_parameters", [Parameter(name, value=value)]).results
    return r


def test_torque_limit_applies_live(served):
    node, call = served(ControllerNode)
    q = node.ctl.kin.inverse(np.zeros(3))
    qv = np.concatenate([q.qa, q.qp])
    sp = (np.array([0.01, 0.0, 0.0]), np.zeros(3), np.zeros(3), Impedance(Mode.NORMAL))
    assert np.any(np.abs(node.ctl.command(qv, np.zeros(6), *sp).tau) > 1.0)
    r = _set(call, "torque_limit", 0.0)
    assert r.successful, r.reason
    np.testing.assert_array_equal(node.ctl.command(qv, np.zeros(6), *sp).tau, 0.0)
    r = _set(call, "torque_limit", -5.0)
    assert not r.successful and node.ctl.torque_limit == 0.0


def test_a_start_up_only_parameter_is_read_only(served):
    node, call = served(ObserverNode)
    r = _set(call, "gain", [-1.0, 30.0, 30.0])
    assert not r.successful and "read-only" in r.reason.lower()
    np.testing.assert_array_equal(node.observer.gain, [20.0, 20.0, 20.0])
    (d,) = call("describe_parameters", ["gain"]).descriptors
    assert d.read_only and "3 values, each in [0.1, 1000]" in d.additional_constraints


def test_planner_thresholds_apply_live_with_the_start_up_checks(served):
    node, call = served(PlannerNode)
    assert _set(call, "eps_r", [20.0, 20.0, 2.0]).successful
    assert node.planner.reaction.eps_r == (20.0, 20.0, 2.0)
    for bad, why in (
        ([-1.0, 10.0, 1.0], "outside"),
        ([1.0, 2.0], "3 entries"),
        ([50.0, 50.0, 5.0], "eps_g"),  # above eps_g: ReactionConfig refuses it
    ):
        r = _set(call, "eps_r", bad)
        assert not r.successful and why in r.reason, r.reason
    assert node.planner.reaction.eps_r == (20.0, 20.0, 2.0)
    assert _set(call, "detection_joint", [2.0, 2.0, 2.0]).successful
    np.testing.assert_array_equal(node.planner.detector.config.joint, (2.0, 2.0, 2.0))
    (d,) = call("describe_parameters", ["detection_joint"]).descriptors
    assert not d.read_only and "applies live" in d.additional_constraints
    assert not _set(call, "scenario", "platform_collision").successful  # read-only


def test_a_lower_stiffness_limit_applies_to_the_set_point_in_use(served):
    node, call = served(ControllerNode)
    nominal = (int(Mode.NORMAL), (2000.0, 2000.0, 85.0), (1.0, 1.0, 1.0))
    assert node.impedance(nominal).stiffness == (2000.0, 2000.0, 85.0)
    assert _set(call, "max_stiffness", [100.0, 100.0, 10.0]).successful
    with pytest.raises(ValueError, match="above the limit"):
        node.impedance(nominal)


def test_a_set_of_dependent_thresholds_is_taken_whole_or_not_at_all(served):
    node, call = served(PlannerNode)
    both = [
        Parameter("eps_r", value=[45.0, 45.0, 4.5]),
        Parameter("eps_g", value=[80.0, 80.0, 8.0]),
    ]
    assert call("set_parameters_atomically", both).result.successful
    assert node.planner.reaction.eps_r == (45.0, 45.0, 4.5)
    assert node.planner.reaction.eps_g == (80.0, 80.0, 8.0)
    bad = [Parameter("eps_g", value=[50.0, 50.0, 5.0]), Parameter("eps_r", value=[60.0, 60.0, 6.0])]
    r = call("set_parameters_atomically", bad).result
    assert not r.successful and "eps_g" in r.reason
    assert node.planner.reaction.eps_g == (80.0, 80.0, 8.0)  # nothing half-applied
    assert node.planner.reaction.eps_r == (45.0, 45.0, 4.5)
    assert list(node.get_parameter("eps_g").value) == [80.0, 80.0, 8.0]


def test_reaction_limits_and_line_of_action_apply_live(served):
    node, call = served(PlannerNode)
    assert node.planner.reaction.limits.jerk == 10000.0
    assert _set(call, "reaction_jerk", 4000.0).successful
    assert _set(call, "line_of_action", "estimate").successful
    cfg = node.planner.reaction
    assert (cfg.limits.jerk, cfg.limits.acceleration, cfg.line_of_action) == (
        4000.0,
        20.0,
        "estimate",
    )
    r = _set(call, "reaction_acceleration", 0.0)
    assert not r.successful and "out of range" in r.reason, r.reason
    r = _set(call, "line_of_action", "gut")
    assert not r.successful and node.planner.reaction.line_of_action == "estimate"
    r = _set(call, "refine_delay", 0.5)
    assert not r.successful and node.planner.reaction.refine_delay == 0.005
    (d,) = call("describe_parameters", ["reaction_jerk"]).descriptors
    assert not d.read_only and "m/s^3" in d.description
    from prr_reaction.trajectory import Segment

    x1 = np.array([0.05, 0.0, 0.0])
    node.planner._plan(0, np.zeros(3), x1, np.zeros(3), np.zeros(3))
    slow = Segment(np.zeros(3), x1, cfg.limits).duration
    assert node.planner._segment.duration == slow
    assert slow > Segment(np.zeros(3), x1, D_LIMITS).duration  # the change reached it
