"""The source guard: a second writer, or a publisher other than the expected node."""

from prr_runtime.sources import SourceGuard


def test_one_writer_is_fine_and_a_second_is_a_stranger_at_once():
    g = SourceGuard("/prr/joint_states")
    assert not g.matched_changed(1) and not g.present
    assert g.matched_changed(2) and g.present  # before the graph names it
    assert g.times_present == 1
    assert not g.graph(["/mujoco_plant", "/rosbag2_player"])  # still present: no change
    assert g.strangers() == []  # without an expected name, the names do not tell
    assert "2 writers matched" in g.describe() and "/rosbag2_player" in g.describe()
    assert g.matched_changed(1) and not g.graph(["/mujoco_plant"]) and not g.present


def test_the_expected_name_catches_a_stranger_that_replaced_the_node():
    g = SourceGuard("/prr/joint_torque_command", "impedance_controller")
    g.matched_changed(1)
    assert not g.graph(["/impedance_controller"]) and not g.present
    assert g.graph(["/plant_test_commander"]) and g.present
    assert g.strangers() == ["/plant_test_commander"]
    assert g.graph(["/left/impedance_controller"]) and not g.present  # any namespace


def test_a_fully_qualified_name_pins_the_namespace():
    g = SourceGuard("/prr/desired_trajectory", "/left/reactive_planner")
    g.matched_changed(1)
    assert g.graph(["/right/reactive_planner"]) and g.present
    assert g.graph(["/left/reactive_planner"]) and not g.present
    assert g.times_present == 1


def test_the_graph_lagging_the_matched_count_decides_nothing():
    g = SourceGuard("/prr/joint_torque_command", "impedance_controller")
    g.matched_changed(1)
    assert not g.graph(["_NODE_NAMESPACE_UNKNOWN_/_NODE_NAME_UNKNOWN_"])  # not yet named
    assert not g.present
    g.graph(["/impedance_controller"])
    assert g.matched_changed(2) and g.present
    g.graph(["/impedance_controller", "/outside_tool"])
    # the stranger left: one writer matched, the graph still lists it for a moment
    assert g.matched_changed(1) and not g.present
