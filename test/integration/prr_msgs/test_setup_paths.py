"""After the README's two set-up commands, ``source .venv/bin/activate`` and
``source install/setup.bash``, the ament index holds the wheels' packages and ours, as the
ROS tools look them up (``ros2 interface show``, ``ros2 pkg list``: ament_index_python).

The check runs in a fresh shell that has only those two commands, with the venv and the
install of this test run.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
import textwrap
from pathlib import Path

from ament_index_python.packages import get_package_prefix

PRR_PACKAGES = {
    "prr_control", "prr_estimation", "prr_model", "prr_msgs", "prr_msgs_py", "prr_reaction",
    "prr_sim",
}  # fmt: skip

LOOKUP = textwrap.dedent(
    """
    import json
    from pathlib import Path
    from ament_index_python.packages import get_package_share_directory, get_packages_with_prefixes
    from ament_index_python.resources import get_resource

    out = {}
    for pkg in ("sensor_msgs", "prr_msgs"):
        content, prefix = get_resource("rosidl_interfaces", pkg)
        out[pkg] = sorted(content.split())
    share = Path(get_package_share_directory("sensor_msgs"))
    out["JointState.msg"] = (share / "msg" / "JointState.msg").read_text()
    out["Classification.msg"] = (
        Path(get_package_share_directory("prr_msgs")) / "msg" / "Classification.msg"
    ).read_text()
    out["packages"] = sorted(get_packages_with_prefixes())
    from prr_msgs.msg import Classification
    out["import"] = Classification.__module__
    print(json.dumps(out))
    """
)


def test_the_readme_set_up_finds_every_interface_and_package():
    venv = Path(sys.prefix)
    install = Path(get_package_prefix("prr_msgs")).parent
    script = (
        f"source {venv}/bin/activate && source {install}/setup.bash && "
        f"python -c {shlex.quote(LOOKUP)}"
    )
    env = {"HOME": os.environ.get("HOME", "/root"), "PATH": "/usr/local/bin:/usr/bin:/bin"}
    run = subprocess.run(
        ["bash", "-c", script], env=env, capture_output=True, text=True, timeout=60, cwd="/"
    )
    assert run.returncode == 0, run.stderr
    got = json.loads(run.stdout.splitlines()[-1])
    assert "msg/JointState.msg" in got["sensor_msgs"] and "msg/JointState.idl" in got["sensor_msgs"]
    assert {
        f"msg/{n}.msg"
        for n in ("Classification", "ContactMetrics", "ImpedanceSetpoint", "PlannerEvent")
    } <= set(got["prr_msgs"])
    assert "float64[] position" in got["JointState.msg"]
    assert "float64[3] p_chain" in got["Classification.msg"]
    assert PRR_PACKAGES <= set(got["packages"])
    assert {"sensor_msgs", "rclpy", "rosidl_default_runtime"} <= set(got["packages"])
    assert got["import"].startswith("prr_msgs.msg")
