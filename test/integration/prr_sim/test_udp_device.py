"""The udp_device's pure parts: command rules, datagrams, link emulation (no sockets)."""

import numpy as np
import pytest

from prr_hardware import udp_protocol as p
from prr_sim.plant import Plant, Realism
from prr_sim.scenario import load_scenario
from prr_sim.udp_device import DeviceConfig, DeviceCore, LinkEmulator, build_plant, parse_args


@pytest.fixture
def core(params):
    sc = load_scenario("platform_collision")
    plant = Plant(params, sc.realism, sc.partner)
    plant.reset(sc.start_pose)
    return DeviceCore(plant, DeviceConfig(command_timeout=0.02, max_command_age=5))


def cmd(seq, sample, tau=(1.0, -1.0, 0.5), flags=0):
    return p.encode_command(seq, sample, tau, flags)


def test_state_datagram_is_the_plant_measurement_and_a_resend_draws_no_noise(core):
    a = p.parse_state(core.state_datagram())
    b = p.parse_state(core.state_datagram())
    assert (a.seq, b.seq, a.sample, b.sample) == (1, 2, 0, 0)
    assert a.q == b.q and a.tau == b.tau and a.sample_time_ns == 1_000_000
    assert a.flags == p.STATE_FTS_VALID and a.wrench == (0.0,) * 6
    core.step(0.0)
    c = p.parse_state(core.state_datagram())
    assert c.sample == 1 and c.flags & p.STATE_COMMAND_TIMEOUT and c.flags & p.STATE_TORQUE_OFF


def test_command_rules(core):
    assert core.choose(0.0)[1] & p.STATE_COMMAND_TIMEOUT  # none yet: zero torque
    assert core.on_command(cmd(1, 1), 0.0) == "future sample"
    assert core.on_command(cmd(2, 0), 0.0) == "accepted"  # (seq 1 was used)
    assert core.on_command(cmd(2, 0), 0.0) == "duplicate"
    tau, flags, answered = core.choose(0.001)
    assert list(tau) == [1.0, -1.0, 0.5] and flags == 0 and answered == 0
    rec = core.step(0.001)
    assert rec.answered == 0 and core.ages[0] == 1
    assert core.on_command(cmd(4, 1), 0.002) == "accepted"
    assert core.on_command(cmd(3, 0), 0.002) == "old"
    assert core.on_command(cmd(5, 0), 0.002) == "older than the applied command"
    bad = bytearray(cmd(6, 1))
    bad[40] ^= 4
    assert core.on_command(bytes(bad), 0.002) == "rejected: crc"
    assert core.choose(0.002 + 0.021)[1] & p.STATE_COMMAND_TIMEOUT  # 21 ms without a command
    core.on_command(cmd(7, 1, (0, 0, 0), p.CMD_SAFE_STOP), 0.003)
    tau, flags, _ = core.choose(0.004)
    assert not tau.any() and flags == p.STATE_TORQUE_OFF | p.STATE_SAFE_STOP
    core.on_command(cmd(8, 1), 0.004)
    for _ in range(6):  # the command answers sample 1; at sample 7 it is 6 samples old
        core.step(0.004)
    assert core.sample == 7
    assert core.choose(0.004)[1] & p.STATE_COMMAND_TIMEOUT
    assert core.zero_torque_steps == 0 and core.rejects["duplicate"] == 1


def test_device_steps_the_plant_exactly_like_the_plant(params):
    sc = load_scenario("platform_collision")
    ref = Plant(params, sc.realism, sc.partner)
    ref.reset(sc.start_pose)
    plant, _ = build_plant("platform_collision")
    core = DeviceCore(plant)
    rng = np.random.default_rng(3)
    for k in range(50):
        tau = rng.normal(0, 2, 3)
        m = ref.measure()
        got = p.parse_state(core.state_datagram())
        assert got.q == tuple(m.q) and got.tau == tuple(m.tau)
        core.on_command(p.encode_command(k + 1, k, tau), 0.0)
        core.step(0.0)
        ref.step(tau)
    np.testing.assert_array_equal(plant.data.qpos, ref.data.qpos)


def test_build_plant_without_realism_and_with_a_seed():
    plant, sc = build_plant("free_motion", realism=False)
    assert plant.realism == Realism.off() and sc.name == "free_motion"
    plant, _ = build_plant("free_motion", seed=7)
    assert plant.realism.seed == 7


def test_link_emulator_drops_delays_keeps_order_and_is_seeded():
    link = LinkEmulator(drop=0.05, jitter=0.002, seed=1)
    t = np.arange(20000) * 1e-3
    out = [link.schedule(x) for x in t]
    kept = np.array([(x, o) for x, o in zip(t, out, strict=True) if o is not None])
    assert 0.045 < link.dropped / len(t) < 0.055
    delay = kept[:, 1] - kept[:, 0]
    assert delay.min() >= 0 and delay.max() <= 0.002 + 1e-3  # FIFO may add to a delay
    assert np.all(np.diff(kept[:, 1]) >= 0)  # never reordered
    again = LinkEmulator(drop=0.05, jitter=0.002, seed=1)
    assert [again.schedule(x) for x in t] == out
    mixed = LinkEmulator(jitter=0.002, reorder=True, seed=2)
    arrive = [mixed.schedule(x) for x in t]
    assert np.any(np.diff(arrive) < 0)  # with reorder, some overtake
    with pytest.raises(ValueError):
        LinkEmulator(drop=1.0)


def test_arguments_are_checked():
    a = parse_args(["--drop", "0.05", "--jitter", "0.002", "--start-on-command"])
    assert a.drop == 0.05 and a.start_on_command and a.port == 47110 and a.peer_port == 47111
    for bad in (["--drop", "1.5"], ["--port", "0"], ["--time-scale", "0"]):
        with pytest.raises(SystemExit):
            parse_args(bad)
