"""Every package.xml is a manifest that catkin_pkg (colcon, ros2 pkg, rosdep) accepts."""

from pathlib import Path

import pytest
from catkin_pkg.package import parse_package

MANIFESTS = sorted((Path(__file__).resolve().parents[1] / "src").glob("*/package.xml"))


@pytest.mark.parametrize("path", MANIFESTS, ids=lambda p: p.parent.name)
def test_manifest_parses_as_an_ament_python_package(path):
    pkg = parse_package(str(path))
    assert pkg.name == path.parent.name
    assert pkg.get_build_type() == "ament_python"
    assert pkg.description and pkg.licenses and pkg.maintainers


def test_every_package_has_a_manifest():
    assert {p.parent.name for p in MANIFESTS} >= {
        "prr_control", "prr_estimation", "prr_model", "prr_msgs_py", "prr_reaction", "prr_sim"
    }  # fmt: skip
