"""rosbags alone, in a process without the workspace, decodes the typed prr_msgs topics of
a bag from the schemas its MCAP carries."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

from helpers.bags import write_typed_bag

from prr_msgs_py import topics

READER = textwrap.dedent(
    """
    import importlib.util, json, sys
    from pathlib import Path
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    assert importlib.util.find_spec("prr_msgs") is None, "the workspace is on the path"
    store = get_typestore(Stores.ROS2_JAZZY)
    assert "prr_msgs/msg/Classification" not in store.types
    out = {}
    with AnyReader([Path(sys.argv[1])], default_typestore=store) as reader:
        for conn, _, raw in reader.messages():
            m = reader.deserialize(raw, conn.msgtype)
            out[conn.topic] = (conn.msgtype, {
                k: (v.tolist() if hasattr(v, "tolist") else v)
                for k, v in vars(m).items() if k != "header"
            })
    print(json.dumps(out))
    """
)


def test_rosbags_alone_decodes_them_from_the_schemas_in_the_mcap(tmp_path):
    write_typed_bag(tmp_path / "b")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "AMENT_PREFIX_PATH")}
    run = subprocess.run(
        [sys.executable, "-c", READER, str(tmp_path / "b")],
        env=env, capture_output=True, text=True, timeout=60, cwd=tmp_path,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    got = {topics.graph_name(t): v for t, v in json.loads(run.stdout).items()}
    assert {t: v[0] for t, v in got.items()} == {
        topics.DESIRED_TRAJECTORY: "prr_msgs/msg/ImpedanceSetpoint",
        topics.CLASSIFICATION: "prr_msgs/msg/Classification",
        topics.PLANNER_EVENTS: "prr_msgs/msg/PlannerEvent",
        topics.CONTACT_METRICS: "prr_msgs/msg/ContactMetrics",
    }
    sp = got[topics.DESIRED_TRAJECTORY][1]
    assert (sp["pose"], sp["mode"], sp["stiffness"]) == ([0.1, -0.2, 0.3], 1, [800.0, 900.0, 35.0])
    c = got[topics.CLASSIFICATION][1]
    assert (c["contact"], c["chain"], c["p_clamping"], c["p_chain"]) == (
        1,
        3,
        0.875,
        [0.0625, 0.125, 0.8125],
    )
    assert c["d_elbow"] == [0.0, 0.5, 0.25]
    ev = got[topics.PLANNER_EVENTS][1]
    assert (ev["kind"], ev["target"], ev["chain"]) == (1, [0.05, 0.04, -0.5], 2)
    m = got[topics.CONTACT_METRICS][1]
    assert (m["reaction_start"], m["peak_force"], m["released"]) == (1.265, 87.5, True)


MCAP_READER = textwrap.dedent(
    """
    import importlib.util, json, sys
    from pathlib import Path
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    assert importlib.util.find_spec("prr_msgs") is None, "the workspace is on the path"
    (path,) = Path(sys.argv[1]).glob("*.mcap")
    out = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, _, m in reader.iter_decoded_messages():
            out[channel.topic] = (schema.name, {
                k: (list(getattr(m, k)) if isinstance(getattr(m, k), (list, tuple))
                    else getattr(m, k))
                for k in ("pose", "mode", "stiffness", "contact", "chain", "p_clamping",
                          "p_chain", "d_elbow", "kind", "target", "reaction_start",
                          "peak_force", "released") if hasattr(m, k)
            })
    print(json.dumps(out))
    """
)


def test_the_mcap_ros2_reader_alone_decodes_them_too(tmp_path):
    """The ``mcap`` + ``mcap-ros2-support`` readers (Foxglove's), from the MCAP's schemas."""
    write_typed_bag(tmp_path / "b")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "AMENT_PREFIX_PATH")}
    run = subprocess.run(
        [sys.executable, "-c", MCAP_READER, str(tmp_path / "b")],
        env=env, capture_output=True, text=True, timeout=60, cwd=tmp_path,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    got = {topics.graph_name(t): v for t, v in json.loads(run.stdout).items()}
    assert got[topics.DESIRED_TRAJECTORY][0] == "prr_msgs/msg/ImpedanceSetpoint"
    sp = got[topics.DESIRED_TRAJECTORY][1]
    assert (sp["pose"], sp["mode"], sp["stiffness"]) == ([0.1, -0.2, 0.3], 1, [800.0, 900.0, 35.0])
    c = got[topics.CLASSIFICATION][1]
    assert (c["contact"], c["chain"], c["p_clamping"]) == (1, 3, 0.875)
    assert c["p_chain"] == [0.0625, 0.125, 0.8125] and c["d_elbow"] == [0.0, 0.5, 0.25]
    ev = got[topics.PLANNER_EVENTS][1]
    assert (ev["kind"], ev["target"], ev["chain"]) == (1, [0.05, 0.04, -0.5], 2)
    m = got[topics.CONTACT_METRICS][1]
    assert (m["reaction_start"], m["peak_force"], m["released"]) == (1.265, 87.5, True)
