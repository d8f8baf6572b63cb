"""The demo graph with FTS evaluator and recorder: contact metrics, a complete bag, and the
committed example bag is what this run records (``make example-bag`` regenerates it)."""

import json
from pathlib import Path

import pytest

from prr_bag import cli, reader
from prr_experiments import example_bag
from prr_experiments.demo import run_demo
from prr_msgs_py import qos, topics

DURATION = example_bag.DURATION
EXAMPLE = Path(__file__).resolve().parents[3] / "bags" / "example"


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "bag"
    return run_demo(example_bag.SCENARIO, DURATION, out)


def test_contact_detected_terminated_and_evaluated(demo):
    assert demo["plant_code"] == 0
    (c,) = demo["contacts"]
    print(json.dumps(c, indent=1))
    assert c["detection_delay"] < 0.020
    assert c["end"] is not None and c["end_after_detection"] < 0.080
    assert c["reaction_start"] == pytest.approx(c["detection"] + 0.001)
    assert c["below_iso"] and c["iso_transient_limit"] == 320.0


def test_bag_holds_every_sample_the_plant_published(demo):
    msgs = reader.read_bag(demo["bag"])  # every message of every topic deserializes
    for topic in (topics.JOINT_COMMAND, topics.DESIRED_TRAJECTORY, topics.GT_PLATFORM_POSE):
        assert len(msgs[topic]) > 1000, topic  # serialized publishers (prr_msgs_py.wire) too
    n = round(DURATION / 1e-3) + 1  # samples 0..N
    for topic in (topics.JOINT_STATES, topics.GT_CONTACT_WRENCH, topics.CLOCK):
        stamp = (lambda m: m.clock) if topic == topics.CLOCK else (lambda m: m.header.stamp)
        st = sorted({stamp(m).sec * 10**9 + stamp(m).nanosec for _, m in msgs[topic]})
        every = 10 if topic == topics.CLOCK else 1  # the plant's clock_period
        assert st == [k * 1_000_000 for k in range(0, n, every)], topic
    est = {
        m.header.stamp.nanosec + m.header.stamp.sec * 10**9
        for _, m in msgs[topics.EST_EXTERNAL_WRENCH]
    }
    assert len(est) == n


def test_info_and_plot(demo, capsys, tmp_path):
    assert cli.main(["info", demo["bag"]]) == 0
    out = capsys.readouterr().out
    assert "mcap" in out and topics.JOINT_STATES in out and "sensor_msgs/msg/JointState" in out
    png = tmp_path / "plot.png"
    assert cli.main(["plot", demo["bag"], "-o", str(png)]) == 0
    assert png.stat().st_size > 10_000


def test_qos_is_in_the_metadata(demo):
    import yaml

    meta = yaml.safe_load(open(f"{demo['bag']}/metadata.yaml"))["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap"
    js = next(
        t
        for t in meta["topics_with_message_count"]
        if t["topic_metadata"]["name"] == topics.resolve(topics.JOINT_STATES)
    )
    (offer,) = js["topic_metadata"]["offered_qos_profiles"]  # the plant's publisher
    state = qos.STATE_QOS
    assert (offer["reliability"], offer["durability"], offer["liveliness"]) == (
        state.reliability.name.lower(),
        state.durability.name.lower(),
        state.liveliness.name.lower(),
    )
    lease = offer["liveliness_lease_duration"]
    assert lease["sec"] * 10**9 + lease["nsec"] == state.liveliness_lease_duration.nanoseconds
    assert (offer["history"], offer["depth"]) == ("unknown", 0)  # not in DDS discovery
    assert js["topic_metadata"]["type_description_hash"].startswith("RIHS01_")
    assert meta["ros_distro"] == "jazzy"
    assert js["message_count"] >= round(DURATION / 1e-3) + 1


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_recorder_closes_the_bag_on_signal(tmp_path, sig):
    import signal
    import subprocess
    import sys
    import time

    from prr_bringup.graph import executable_path

    out = tmp_path / "bag"
    p = subprocess.Popen(
        [
            sys.executable,
            str(executable_path("prr_bag", "prr_bag")),
            "record",
            "-o",
            str(out),
            "--wait",
            "0.2",
        ]
    )
    deadline = time.monotonic() + 30
    opened = (out / f"{out.name}.mcap", out / "metadata.yaml")  # provisional metadata at open
    while not all(f.exists() for f in opened) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    p.send_signal(getattr(signal, sig))
    assert p.wait(20) == 0
    assert (out / "metadata.yaml").is_file()
    assert cli.main(["info", str(out)]) == 0


def test_the_committed_example_bag_is_what_the_code_records(demo):
    committed, current = example_bag.decoded(EXAMPLE), example_bag.decoded(demo["bag"])
    assert sorted(committed) == sorted(current)
    stale = []
    for topic, msgs in current.items():
        old = committed[topic]
        if old != msgs:
            i = next(
                (i for i, (a, b) in enumerate(zip(old, msgs, strict=False)) if a != b),
                min(len(old), len(msgs)),
            )
            stale.append(f"{topic}: {len(old)} vs {len(msgs)} messages, first differs at {i}")
    assert not stale, "bags/example is stale, run `make example-bag`: " + "; ".join(stale)
