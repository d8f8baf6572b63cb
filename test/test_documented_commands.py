"""Every ``ros2 run`` and ``ros2 launch`` line of the README and docs names an installed
executable or launch file, where ``ros2 run``/``ros2 launch`` look (lib/<pkg>, share/<pkg>)."""

import re
from pathlib import Path

import pytest

from prr_bringup.graph import executable_path, share_dir

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
RUN = re.compile(r"ros2 run ([a-z_]+) ([A-Za-z_][A-Za-z0-9_]*)")
LAUNCH = re.compile(r"ros2 launch ([a-z_]+) ([A-Za-z0-9_.]+\.launch\.py)")


def _found(pattern) -> list[tuple[str, str, str]]:
    out = set()
    for doc in DOCS:
        for m in pattern.finditer(doc.read_text(encoding="utf-8")):
            out.add((doc.name, *m.groups()))
    return sorted(out)


def test_the_docs_have_commands_to_check():
    assert len(_found(RUN)) >= 10 and _found(LAUNCH)


@pytest.mark.parametrize("doc, pkg, exe", _found(RUN))
def test_ros2_run_lines_name_installed_executables(doc, pkg, exe):
    assert executable_path(pkg, exe).is_file(), f"{doc}: ros2 run {pkg} {exe}"


@pytest.mark.parametrize("doc, pkg, launch", _found(LAUNCH))
def test_ros2_launch_lines_name_installed_launch_files(doc, pkg, launch):
    assert (share_dir(pkg) / "launch" / launch).is_file(), f"{doc}: ros2 launch {pkg} {launch}"
