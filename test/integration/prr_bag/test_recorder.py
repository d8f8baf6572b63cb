"""The recorder stopped by signals: SIGTERM leaves a complete bag, SIGKILL loses at most
the last flush interval, and ``prr_bag info``/``recover`` read and repair what is left; a
recorder stalled (SIGSTOP) loses nothing while the publishers' history holds the samples."""

from __future__ import annotations

import copy
import shutil
import signal
import struct
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from helpers import ros
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rosbags.rosbag2 import Reader

from prr_bag import cli, recorder, repair, writer
from prr_msgs_py import convert, topics

RATE = 1000.0  # joint states per wall s, the plant's target rate
FLUSH = 0.1  # the recorder's --flush-interval (s), its default
SLACK = 0.25  # wall s allowed for delivery and scheduling on a loaded CI machine


@pytest.fixture
def make_publisher():
    """Publishers of joint states, the plant's QoS unless another depth is asked for."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bag_kill_publisher", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)

    def make(depth: int | None = None):
        qos = copy.copy(topics.TOPIC_QOS[topics.JOINT_STATES])
        if depth is not None:
            qos.depth = depth
        pub = node.create_publisher(
            topics.TOPIC_TYPES[topics.JOINT_STATES], topics.JOINT_STATES, qos
        )
        return pub, ex

    yield make
    node.destroy_node()
    ex.shutdown()
    rclpy.try_shutdown(context=ctx)


@pytest.fixture
def publisher(make_publisher):
    """A node publishing joint states the way the plant does (same topic, type, QoS)."""
    return make_publisher()


def record(
    publisher,
    out: Path,
    n: int,
    sig: int,
    *flags: str,
    delivered: bool = False,
    stall: tuple[int, float] | None = None,
) -> tuple[list[float], float]:
    """Record ``n`` joint states (stamps 0..n-1 ms) published at RATE, then send ``sig``
    (``delivered``: once the recorder has acknowledged every one, else at once; a fixed
    0.5 s was not enough on a starved host). ``stall = (k, s)`` stops the recorder
    (SIGSTOP) at sample k for s wall seconds.

    Returns the wall time of every publish and of the signal.
    """
    pub, ex = publisher
    cmd = [*ros.executable("prr_bag", "prr_bag"), "record", "-o", str(out), "--wait", "0.2"]
    proc = subprocess.Popen([*cmd, *flags, topics.JOINT_STATES])
    try:
        ros.wait_for(
            lambda: pub.get_subscription_count() > 0,
            30.0,
            lambda: ex.spin_once(timeout_sec=0.01),
            "the recorder to subscribe",
        )
        time.sleep(0.2)  # the match is seen on both sides
        zero = np.zeros(6)
        sent = []
        t0 = time.monotonic()
        stopped_until = None
        for k in range(n):
            while time.monotonic() < t0 + k / RATE:
                pass
            if stall is not None and k == stall[0]:
                proc.send_signal(signal.SIGSTOP)
                stopped_until = time.monotonic() + stall[1]
            if stopped_until is not None and time.monotonic() >= stopped_until:
                proc.send_signal(signal.SIGCONT)
                stopped_until = None
            pub.publish(convert.joint_state_to_msg(k * 1_000_000, zero + k * 1e-6, zero, zero))
            sent.append(time.monotonic())
        if delivered:
            assert pub.wait_for_all_acked(Duration(seconds=30.0)), "not all delivered"
        proc.send_signal(sig)
        t_sig = time.monotonic()
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return sent, t_sig


def samples(path: Path) -> list[int]:
    """Sample numbers (stamp in ms) of the joint states of a bag, sorted; checks each once."""
    got = []
    with Reader(path) as reader:
        for _, _, raw in reader.messages():
            sec, nsec = struct.unpack_from("<iI", raw, 4)  # CDR header, then the stamp
            got.append((sec * 10**9 + nsec) // 1_000_000)
    return sorted(got)


def test_sigterm_leaves_a_complete_bag_with_every_sample(publisher, tmp_path):
    out = tmp_path / "bag"
    sent, _ = record(publisher, out, 1500, signal.SIGTERM, delivered=True)
    assert repair.is_closed(out)
    assert samples(out) == list(range(len(sent)))
    assert cli.main(["info", str(out)]) == 0


def test_sigkill_loses_at_most_the_last_flush_interval(publisher, tmp_path, capsys):
    out = tmp_path / "bag"
    n = 3000
    sent, t_kill = record(publisher, out, n, signal.SIGKILL)
    assert not repair.is_closed(out)
    meta = (out / "metadata.yaml").read_text()  # the provisional one, written at open
    assert topics.JOINT_STATES in meta and "unclosed" in meta

    assert cli.main(["info", str(out)]) == 0  # reads the complete records of a killed bag
    text = capsys.readouterr().out
    assert "NOT CLOSED" in text and "prr_bag recover" in text

    assert cli.main(["recover", str(out)]) == 0
    assert repair.is_closed(out)
    got = samples(out)
    assert got == list(range(len(got))), "the recovered bag is a prefix, without gaps"
    must_have = sum(t <= t_kill - FLUSH - SLACK for t in sent)
    lost = n - len(got)
    lost_ms = (t_kill - sent[len(got)]) * 1e3 if lost else 0.0
    with capsys.disabled():
        print(
            f"\nSIGKILL after {n} samples: {lost} lost, the last {lost_ms:.0f} ms before the kill"
        )
    assert len(got) >= must_have
    assert lost <= RATE * (FLUSH + SLACK)
    assert cli.main(["info", str(out)]) == 0
    assert "NOT CLOSED" not in capsys.readouterr().out
    assert (out / f"{out.name}.mcap.damaged").is_file()  # the original is kept beside it


def test_killed_before_the_first_message_recovers_an_empty_bag_with_its_topics(tmp_path):
    out = tmp_path / "bag"
    cmd = [*ros.executable("prr_bag", "prr_bag"), "record", "-o", str(out), "--wait", "0.1"]
    proc = subprocess.Popen(cmd)
    ros.wait_for(lambda: (out / "metadata.yaml").exists(), 30.0, what="the recorder to open")
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    recovered = tmp_path / "recovered"
    assert cli.main(["recover", str(out), "-o", str(recovered)]) == 0
    with Reader(recovered) as reader:
        assert reader.message_count == 0
        assert {c.topic for c in reader.connections} == {topics.resolve(t) for t in topics.RECORDED}


def test_recover_tolerates_a_file_cut_anywhere(publisher, tmp_path):
    whole = tmp_path / "whole"
    sent, _ = record(
        publisher, whole, 600, signal.SIGTERM, "--flush-messages", "50", delivered=True
    )
    full = samples(whole)
    assert full == list(range(len(sent)))
    data = writer.mcap_path(whole).read_bytes()
    cuts = sorted({8, 100, len(data) // 3, len(data) // 2, len(data) - 30, len(data) - 1})
    previous = -1
    for cut in cuts:
        damaged = tmp_path / f"cut{cut}"
        damaged.mkdir()
        (damaged / f"{damaged.name}.mcap").write_bytes(data[:cut])
        shutil.copy(whole / "metadata.yaml", damaged)
        assert not repair.is_closed(damaged)
        assert cli.main(["recover", str(damaged)]) == 0
        got = samples(damaged)
        assert got == full[: len(got)], f"cut at {cut} bytes"
        assert len(got) >= previous  # a longer file never gives fewer messages
        previous = len(got)
    assert previous >= len(full) - 50  # cut in the summary: every chunk was complete


STALL = (500, 1.5)
"""SIGSTOP the recorder at sample 500 for 1.5 s: 1500 samples at 1 kHz, more than the
publisher's history of 100 and the recorder's shared-memory port (Fast DDS: 512 messages)
can hold, less than a history of 2000."""


def test_stalled_recorder_loses_nothing_while_the_writer_holds_the_samples(
    make_publisher, tmp_path
):
    out = tmp_path / "bag"
    pub = make_publisher(depth=2000)  # 2 s at 1 kHz
    sent, _ = record(pub, out, 2500, signal.SIGTERM, delivered=True, stall=STALL)
    assert samples(out) == list(range(len(sent)))


def test_stalled_recorder_loses_nothing_with_the_graphs_qos(publisher, tmp_path):
    out = tmp_path / "bag"
    sent, _ = record(publisher, out, 2500, signal.SIGTERM, delivered=True, stall=STALL)
    got = samples(out)
    assert got == list(range(len(sent))), f"{len(sent) - len(got)} samples lost"


def test_a_stopping_recorder_takes_what_dds_had_delivered(tmp_path):
    # What a starved recorder had not taken when SIGTERM came (CI: 590 of 600 samples)
    # is in its reader's queue: after the signal it is taken, then the bag is closed.
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    out = tmp_path / "bag"
    rec = recorder.RecorderNode(out, [topics.JOINT_STATES], 0.0, context=ctx)
    node = rclpy.create_node("drain_publisher", context=ctx)
    pub = node.create_publisher(
        topics.TOPIC_TYPES[topics.JOINT_STATES],
        topics.JOINT_STATES,
        topics.TOPIC_QOS[topics.JOINT_STATES],
    )
    try:
        ros.wait_for(lambda: pub.get_subscription_count() > 0, 30.0, what="the recorder")
        n = 200  # within the depth the writer keeps (STATE_QOS), so DDS holds every one
        zero = np.zeros(6)
        for k in range(n):
            pub.publish(convert.joint_state_to_msg(k * 1_000_000, zero, zero, zero))
        assert pub.wait_for_all_acked(Duration(seconds=10.0))
        assert sum(rec.counts.values()) == 0  # delivered to its reader, nothing taken yet
        recorder.spin_then_drain(rec, stop_now=True)  # the signal came before any spin
        assert rec.counts == {topics.JOINT_STATES: n}
        rec.close()
    finally:
        node.destroy_node()
        rec.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert samples(out) == list(range(n))
