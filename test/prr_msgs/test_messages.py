"""The interface package: found through the ament index, its messages import, and their
constants are the ones the graph uses."""

from __future__ import annotations

import ast
from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from ament_index_python.resources import get_resource

from prr_msgs_py import convert

MESSAGES = ("Classification", "ContactMetrics", "ImpedanceSetpoint", "PlannerEvent")
PLANNER = Path(__file__).resolve().parents[2] / "src/prr_reaction/prr_reaction/planner.py"


def test_the_package_is_in_the_ament_index_and_its_messages_import():
    import prr_msgs.msg as m

    content, _ = get_resource("rosidl_interfaces", "prr_msgs")
    assert {f"msg/{n}.msg" for n in MESSAGES} <= set(content.split())
    share = Path(get_package_share_directory("prr_msgs"))
    for name in MESSAGES:
        assert (share / "msg" / f"{name}.msg").is_file()
        cls = getattr(m, name)
        assert cls.get_fields_and_field_types()["header"] == "std_msgs/Header"


def test_every_event_kind_the_planner_emits_has_a_constant():
    """The kinds are read from the planner's source: every ``Event(k, "kind", ...)``."""
    emitted = set()
    for node in ast.walk(ast.parse(PLANNER.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "Event":
            kind = node.args[1]
            assert isinstance(kind, ast.Constant), ast.unparse(node)
            emitted.add(kind.value)
    assert len(emitted) == 11
    assert emitted == set(convert.EVENT_KINDS)
