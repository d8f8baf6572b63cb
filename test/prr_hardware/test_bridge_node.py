"""The hardware_bridge node in-process, against a fake target on a loopback UDP socket."""

import socket
import time

import numpy as np
import pytest
import yaml
from helpers.ros import InProcessNode, wait_for
from std_srvs.srv import Trigger

from prr_bringup.graph import share_dir
from prr_hardware import udp_protocol as p
from prr_hardware.bridge_node import BridgeNode
from prr_msgs_py import convert, stamps, topics
from prr_msgs_py.names import FRAME_FTS
from prr_runtime.node_tools import ParameterError

Q = np.array([0.44, 0.45, 0.43, 2.13, 2.12, 2.17])


def free_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


class FakeTarget:
    """A UDP socket that sends state datagrams to the bridge and collects its commands."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.0)
        self.port = self.sock.getsockname()[1]
        self.seq = 0
        self.received: list[tuple[float, p.CommandDatagram]] = []

    def send(self, sample, bridge_port, flags=p.STATE_FTS_VALID, data=None):
        """Send one state; ``sample=None``: the sample of the target's clock (1 ms)."""
        now = time.monotonic()
        self.t0 = getattr(self, "t0", now)
        if sample is None:  # by the clock, never repeating one
            sample = max(int((now - self.t0) / 1e-3), getattr(self, "last_sample", -1) + 1)
        self.seq += 1
        data = data or p.encode_state(
            self.seq,
            sample,
            Q + sample * 1e-4,
            np.zeros(6),
            [0.5, -0.5, 0.1, 0, 0, 0],
            [3.0, -4.0, 0.0, 0.0, 0.0, 0.2],
            flags,
        )
        self.sock.sendto(data, ("127.0.0.1", bridge_port))
        self.last_sample = sample
        return time.monotonic()

    def poll(self):
        while True:
            try:
                data, _ = self.sock.recvfrom(2048)
            except BlockingIOError:
                return self.received
            self.received.append((time.monotonic(), p.parse_command(data)))

    def close(self):
        self.sock.close()


@pytest.fixture
def rig():
    target = FakeTarget()
    port = free_port()
    with InProcessNode(BridgeNode, port=port, peer_port=target.port, timeout=0.02) as n:
        yield n, target, port
    target.close()


def states(n):
    return n.sent.get(topics.JOINT_STATES, [])


def test_yaml_matches_declared_defaults():
    raw = yaml.safe_load(
        (share_dir("prr_hardware") / "config" / "hardware_bridge.yaml").read_text()
    )
    values = raw["hardware_bridge"]["ros__parameters"]
    with InProcessNode(BridgeNode, port=free_port()) as n:
        declared = {k: n.node.get_parameter(k).value for k in n.node._parameters}
    for key, value in values.items():
        assert key in declared, f"hardware_bridge.yaml sets unknown parameter {key}"
        if key not in ("use_sim_time", "port"):
            assert declared[key] == value, f"{key}: yaml {value}, node default {declared[key]}"
    assert values["port"] == 47111
    missing = set(declared) - set(values) - {"use_sim_time", "start_type_description_service"}
    assert not missing, f"hardware_bridge.yaml does not list {sorted(missing)}"


@pytest.mark.parametrize(
    "bad",
    [{"timeout": 0.0}, {"port": 0}, {"stamp_origin": "gps"}, {"peer_address": "no.such.host."}],
)
def test_bad_parameters_refuse_to_start(bad):
    with pytest.raises(ParameterError, match=next(iter(bad))):
        with InProcessNode(BridgeNode, **{"port": free_port(), **bad}):
            pass


def test_port_in_use_refuses_to_start():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    try:
        with pytest.raises(ParameterError, match="cannot bind"):
            with InProcessNode(BridgeNode, port=s.getsockname()[1]):
                pass
    finally:
        s.close()


def test_states_published_commands_forwarded_watchdog_trips(rig):
    n, target, port = rig
    node = n.node
    sent = []
    for _ in range(20):  # samples by the target's clock: on time however this host sleeps
        target.send(None, port)
        sent.append(target.last_sample)
        time.sleep(0.001)
    wait_for(lambda: len(states(n)) == 20, 2.0, what="20 joint states")
    js = states(n)
    ks = [stamps.stamp_to_ns(m.header.stamp) for m in js]
    epoch = node.core.epoch_ns
    assert ks == [epoch + k * 1_000_000 for k in sent] and epoch % 1_000_000 == 0
    assert abs(epoch - time.time_ns()) < 5e9  # wall time
    k5 = sent[5]
    stamp, q, _, tau = convert.joint_state_from_msg(js[5])
    np.testing.assert_array_equal(q, Q + k5 * 1e-4)
    assert list(tau) == [0.5, -0.5, 0.1, 0, 0, 0]
    w = n.sent[topics.GT_CONTACT_WRENCH][5]
    assert w.header.frame_id == FRAME_FTS and convert.wrench6_from_msg(w)[0] == stamp
    np.testing.assert_array_equal(convert.wrench6_from_msg(w)[1], [3.0, -4.0, 0, 0, 0, 0.2])
    assert topics.GT_PLATFORM_POSE not in n.sent and topics.CLOCK not in n.sent

    k19 = sent[-1]
    bad = convert.torque_command_to_msg(epoch + k19 * 1_000_000, [0.0, 0.0, 0.0])
    bad.effort = [float("nan"), 0.0, 0.0]
    node.on_command(bad)  # rejected by the message check: never forwarded
    assert node.faults.counts["rejected torque command"] == 1
    node.on_command(convert.torque_command_to_msg(epoch + k19 * 1_000_000, [1.0, -2.0, 3.0]))
    # silence from now: the watchdog (armed by that command) trips after 20 ms
    t_last = target.send(None, port)  # the sample of now: not late
    wait_for(lambda: len(target.poll()) >= 1, 2.0, what="the command at the target")
    _, cmd = target.received[0]
    assert (cmd.sample, cmd.flags, cmd.tau) == (k19, 0, (1.0, -2.0, 3.0))
    wait_for(lambda: len(states(n)) == 21, 2.0, what="sample 20")
    wait_for(lambda: any(c.safe_stop for _, c in target.poll()), 2.0, what="the safe stop")
    t_safe = next(t for t, c in target.received if c.safe_stop)
    delay = t_safe - t_last
    print(f"\nwatchdog: safe stop at the target {delay * 1e3:.1f} ms after the last datagram")
    assert 0.020 <= delay < 0.045
    assert node.core.trips == 1 and 0.020 <= node.core.trip_delays[0] < 0.04
    published = len(states(n))
    time.sleep(0.05)
    assert len(states(n)) == published  # nothing (stale) published while silent
    assert sum(c.safe_stop for _, c in target.poll()) >= 4  # re-sent every 10 ms
    k = target.last_sample
    node.on_command(convert.torque_command_to_msg(epoch + k * 1_000_000, [1.0, 1.0, 1.0]))
    time.sleep(0.01)
    assert all(c.safe_stop for _, c in target.poll()[1:])  # nothing but safe stops

    # back: fresh samples published again, commands answered by a safe stop until rearm
    target.send(None, port)
    k = target.last_sample
    wait_for(lambda: len(states(n)) == published + 1, 2.0, what="the target back")
    before = len(target.poll())
    node.on_command(convert.torque_command_to_msg(epoch + k * 1_000_000, [1.0, 1.0, 1.0]))
    wait_for(lambda: len(target.poll()) > before, 2.0, what="the latched answer")
    assert target.received[-1][1].safe_stop and target.received[-1][1].sample == k
    resp = node.on_rearm(Trigger.Request(), Trigger.Response())
    assert resp.success
    target.send(None, port)  # keep the target alive for the check below
    node.on_command(convert.torque_command_to_msg(epoch + k * 1_000_000, [1.0, 1.0, 1.0]))
    wait_for(lambda: not target.poll()[-1][1].safe_stop, 2.0, what="forwarding again")

    node.publish_diagnostics()
    (diag,) = n.sent["/diagnostics"]
    assert diag.status[0].name == "/hardware_bridge: prr_hardware/hardware_bridge"
    assert diag.status[0].hardware_id == "prr"
    vals = {kv.key: kv.value for kv in diag.status[0].values}
    assert vals["trips"] in ("1", "2") and vals["latched"] == "0"
    assert float(vals["publish_latency_p50_us"]) > 0


def test_foreign_senders_and_garbage_are_counted_not_published(rig):
    n, target, port = rig
    stranger = FakeTarget()
    try:
        stranger.send(0, port)
        target.send(0, port, data=b"\x00" * 228)
        target.send(0, port, data=p.encode_command(1, 0, (0, 0, 0)))
        target.send(0, port)
        wait_for(lambda: len(states(n)) == 1, 2.0, what="one joint state")
        time.sleep(0.02)
        counts = n.node.faults.counts
        assert counts["datagram from a foreign sender dropped"] == 1
        assert counts["rejected datagram: magic"] == 1
        assert counts["rejected datagram: type"] == 1
        assert len(states(n)) == 1
    finally:
        stranger.close()


def test_samples_wait_for_the_joint_state_subscribers_and_are_counted():
    target = FakeTarget()
    port = free_port()
    try:
        with InProcessNode(
            BridgeNode, port=port, peer_port=target.port, timeout=1.0, min_subscribers=2
        ) as n:
            js = n.node.pub_js
            for _ in range(5):  # one subscriber (the capture) of the two it waits for
                target.send(None, port)
                time.sleep(0.002)
            wait_for(lambda: n.node.held_back == 5, 2.0, what="5 samples held back")
            assert states(n) == []
            n.node.publish_diagnostics()
            vals = {kv.key: kv.value for kv in n.sent["/diagnostics"][-1].status[0].values}
            assert vals["held_back_for_subscribers"] == "5"
            js.get_subscription_count = lambda: 2  # the second subscriber matches
            target.send(None, port)
            wait_for(lambda: len(states(n)) == 1, 2.0, what="the first published sample")
            assert n.node.held_back == 5
            assert stamps.stamp_to_ns(states(n)[0].header.stamp) == (
                n.node.core.epoch_ns + target.last_sample * 1_000_000
            )
    finally:
        target.close()
