"""Every package.xml is a manifest that catkin_pkg (colcon, ros2 pkg, rosdep) accepts."""

from pathlib import Path

import pytest
from catkin_pkg.package import parse_package

MANIFESTS = sorted((Path(__file__).resolve().parents[1] / "src").glob("*/package.xml"))


INTERFACE_PACKAGES = {"prr_msgs"}
"""ament_cmake + rosidl packages (messages); every other one is an ament_python package."""


@pytest.mark.parametrize("path", MANIFESTS, ids=lambda p: p.parent.name)
def test_manifest_parses_as_an_ament_package(path):
    pkg = parse_package(str(path))
    assert pkg.name == path.parent.name
    kind = "ament_cmake" if pkg.name in INTERFACE_PACKAGES else "ament_python"
    assert pkg.get_build_type() == kind
    assert pkg.description and pkg.licenses and pkg.maintainers


def test_the_interface_package_is_a_rosidl_package():
    pkg = parse_package(str(MANIFESTS[0].parents[1] / "prr_msgs" / "package.xml"))
    pkg.evaluate_conditions({})
    assert "rosidl_interface_packages" in {g.name for g in pkg.member_of_groups}
    assert {"ament_cmake", "rosidl_default_generators"} <= {d.name for d in pkg.buildtool_depends}


def test_every_package_has_a_manifest():
    assert {p.parent.name for p in MANIFESTS} >= {
        "prr_control", "prr_estimation", "prr_model", "prr_msgs", "prr_msgs_py", "prr_reaction",
        "prr_sim",
    }  # fmt: skip


ROSDEP = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "numba": "python3-numba",
    "matplotlib": "python3-matplotlib",
    "mujoco": "python3-mujoco",
    "rosbags": "python3-rosbags",
    "tqdm": "python3-tqdm",
    "torch": "python3-torch",
    "PIL": "python3-pil",
    "ruckig": "ruckig",
}
"""The manifest key of each third-party Python module (ROS packages go by their own name)."""


def _imports(package_dir: Path) -> set[str]:
    import ast
    import sys

    names: set[str] = set()
    for f in package_dir.rglob("*.py"):
        for n in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(n, ast.Import):
                names |= {a.name.split(".")[0] for a in n.names}
            elif isinstance(n, ast.ImportFrom) and n.level == 0 and n.module:
                names.add(n.module.split(".")[0])
    return {m for m in names if m not in sys.stdlib_module_names and m != package_dir.name}


@pytest.mark.parametrize("path", MANIFESTS, ids=lambda p: p.parent.name)
def test_manifest_declares_every_package_the_code_imports(path):
    pkg = parse_package(str(path))
    declared = {d.name for d in pkg.exec_depends + pkg.build_export_depends + pkg.build_depends}
    used = {ROSDEP.get(m, m) for m in _imports(path.parent / pkg.name)}
    missing = sorted(used - declared)
    assert not missing, f"{pkg.name} imports {missing} but package.xml does not declare them"
