"""``udp_device``: the MuJoCo plant behind the UDP protocol, a stand-in real-time target.

What a real-time target (the paper's Simulink/EtherLab bench) does, with the simulated
plant (``prr_sim.plant.Plant``, from a scenario like ``mujoco_plant``) as the robot:

- steps at 1 kHz on the wall clock (absolute deadlines, never a burst to catch up: after
  falling 0.1 s behind it resynchronises and counts an overrun);
- sends one ``STATE`` datagram per sample (``prr_hardware.udp_protocol``) to its peer, the
  ``hardware_bridge``: joint positions, velocities, measured torques, the force-torque
  sensor wrench, status flags;
- applies the newest valid ``COMMAND`` (by the sample it answers; duplicates, older
  sequence numbers and commands for samples it has not sent are dropped) in the step
  after it arrived; zero torque when the host asks for the safe stop, when no valid
  command came for ``command_timeout`` or when the newest one answers a sample more than
  ``max_command_age`` samples old;
- ``--start-on-command``: holds sample 0 (re-sent every ``resend_interval``) until a
  command answers it, the way ``mujoco_plant`` starts in lockstep, so a run starts where
  the simulated plant's does.

Test options emulate the network: ``--drop`` (fraction of datagrams lost in each
direction), ``--jitter`` (each datagram delayed by a uniform 0..jitter s; FIFO unless
``--reorder``), ``--seed``; ``--silence-at``/``--silence-for`` stop the state datagrams
for a while (the target goes silent but keeps stepping and listening); ``--time-scale``
runs slower than real time (sample period = time_scale * dt of wall time).

Times given in options are the target's (simulated) seconds; wall durations are scaled
by ``time_scale``. Not a ROS node (a real target is not one): argparse, then a JSON
summary on stdout (and ``--summary``); ``--log`` writes per-sample truth (npz). The pure
parts (:class:`DeviceCore`, :class:`LinkEmulator`) need neither sockets nor rclpy.

    ros2 run prr_sim udp_device --scenario platform_collision --port 47110 \\
        --peer-port 47111 --start-on-command
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import faulthandler
import heapq
import json
import math
import select
import signal
import socket
import sys
import time
from pathlib import Path

import numpy as np

from prr_hardware import udp_protocol as proto
from prr_hardware.udp_protocol import DUPLICATE, OLD, SequenceTracker
from prr_model.params import load_params
from prr_sim import command_rules as rules
from prr_sim.plant import Plant, Realism
from prr_sim.scenario import ScenarioError, load_scenario

DEFAULT_PORT = 47110
"""UDP port of the target."""
DEFAULT_PEER_PORT = 47111
"""UDP port of the host (the ``hardware_bridge``)."""


@dataclasses.dataclass(frozen=True)
class DeviceConfig:
    """Command rules of the target (its own seconds and samples)."""

    command_timeout: float = 0.02  # s of target time without a valid command: zero torque
    max_command_age: int = 20  # samples: an older answered sample means zero torque
    fts: bool = True  # the target has a force-torque sensor (STATE_FTS_VALID)

    def __post_init__(self):
        if not self.command_timeout > 0 or self.max_command_age < 0:
            raise ValueError("command_timeout must be > 0 and max_command_age >= 0")


@dataclasses.dataclass
class StepRecord:
    """What one step applied: sample it started from, torque [N m], why, command answered."""

    sample: int
    tau: np.ndarray
    flags: int  # STATE_* bits of the step (TORQUE_OFF, SAFE_STOP, COMMAND_TIMEOUT)
    answered: int  # sample answered by the applied command (-1: none applied)


class DeviceCore:
    """Plant + protocol of the target, no sockets and no clock (``now`` is passed in, s).

    ``state_datagram()`` encodes the current sample (measured once per sample, so a
    re-send draws no new sensor noise); ``on_command(data, now)`` validates a received
    datagram; ``step(now)`` applies the command rules and advances the plant one sample.
    """

    def __init__(self, plant: Plant, config: DeviceConfig | None = None):
        self.plant = plant
        self.cfg = config or DeviceConfig()
        self.dt_ns = round(plant.dt * 1e9)
        self.seq = 0
        self.rx = SequenceTracker()
        self.cmd: proto.CommandDatagram | None = None
        self.cmd_time = -math.inf
        self.flags = 0  # status of the last step
        self.rejects: collections.Counter[str] = collections.Counter()
        self.accepted = 0
        self.zero_torque_steps = 0
        self.safe_stop_steps = 0
        self.timeout_steps = 0
        self.ages: collections.Counter[int] = collections.Counter()  # applied command age
        self._meas: tuple[int, tuple] | None = None

    @property
    def sample(self) -> int:
        """The current sample counter (the plant's)."""
        return self.plant.sample

    def state_datagram(self) -> bytes:
        """The state datagram of the current sample (new sequence number every call)."""
        if self._meas is None or self._meas[0] != self.plant.sample:
            m = self.plant.measure()
            gt = self.plant.ground_truth()
            w = np.zeros(6)
            if gt.sensor is not None:
                w[:2] = gt.sensor.force
                w[5] = gt.sensor.torque
            self._meas = (self.plant.sample, (m.q, m.qd, m.tau, w))
        q, qd, tau, w = self._meas[1]
        flags = self.flags | (proto.STATE_FTS_VALID if self.cfg.fts else 0)
        self.seq += 1
        return proto.encode_state(
            self.seq, self.plant.sample, q, qd, tau, w, flags, sample_time_ns=self.dt_ns
        )

    def on_command(self, data: bytes, now: float) -> str:
        """Validate a received datagram; returns ``"accepted"`` or the reason it was dropped."""
        try:
            msg = proto.parse_command(data)
        except proto.ProtocolError as exc:
            reason = f"rejected: {exc.reason}"
            self.rejects[reason] += 1
            return reason
        verdict = self.rx.check(msg.seq)
        if verdict in (DUPLICATE, OLD):
            self.rejects[verdict] += 1
            return verdict
        why = rules.refusal(
            msg.sample, self.plant.sample, None if self.cmd is None else self.cmd.sample
        )
        if why is not None:
            self.rejects[why] += 1
            return why
        self.cmd = msg
        self.cmd_time = now
        self.accepted += 1
        return "accepted"

    def choose(self, now: float, timeout_s: float | None = None) -> tuple[np.ndarray, int, int]:
        """``(tau [N m], STATE_* flags, answered sample or -1)`` for the step at ``now``.

        ``timeout_s`` is the command timeout in the caller's clock (default: the config's).
        """
        timeout = self.cfg.command_timeout if timeout_s is None else timeout_s
        c = self.cmd
        zero = np.zeros(3)
        if c is None or now - self.cmd_time > timeout:
            return zero, proto.STATE_TORQUE_OFF | proto.STATE_COMMAND_TIMEOUT, -1
        if c.safe_stop:
            return zero, proto.STATE_TORQUE_OFF | proto.STATE_SAFE_STOP, c.sample
        if rules.too_old(self.plant.sample, c.sample, self.cfg.max_command_age):
            return zero, proto.STATE_TORQUE_OFF | proto.STATE_COMMAND_TIMEOUT, -1
        return np.array(c.tau), 0, c.sample

    def step(self, now: float, timeout_s: float | None = None) -> StepRecord:
        """Apply the command rules at ``now`` and advance the plant by one sample."""
        tau, flags, answered = self.choose(now, timeout_s)
        rec = StepRecord(self.plant.sample, tau, flags, answered)
        if flags & proto.STATE_TORQUE_OFF:
            self.zero_torque_steps += 1
            self.safe_stop_steps += bool(flags & proto.STATE_SAFE_STOP)
            self.timeout_steps += bool(flags & proto.STATE_COMMAND_TIMEOUT)
        else:
            self.ages[self.plant.sample - answered] += 1
        self.plant.step(tau)
        self.flags = flags
        return rec


class LinkEmulator:
    """Loss and delay of one direction of the network (seeded, pure).

    ``schedule(t)`` returns when a datagram handed over at ``t`` (s) is delivered, or
    None when it is lost (probability ``drop``). The delay is uniform in [0, jitter];
    without ``reorder`` a datagram never overtakes the one before it (a FIFO queue).
    """

    def __init__(self, drop: float = 0.0, jitter: float = 0.0, reorder: bool = False, seed=0):
        if not 0.0 <= drop < 1.0 or jitter < 0.0:
            raise ValueError(f"drop must be in [0, 1) and jitter >= 0, got {drop}, {jitter}")
        self.drop, self.jitter, self.reorder = drop, jitter, reorder
        self.rng = np.random.default_rng(seed)
        self._last = -math.inf
        self.dropped = 0
        self.passed = 0

    def schedule(self, t: float) -> float | None:
        """Delivery time of a datagram sent at ``t``; None if it is dropped."""
        lost = self.drop > 0 and self.rng.random() < self.drop
        delay = self.rng.uniform(0.0, self.jitter) if self.jitter > 0 else 0.0
        if lost:
            self.dropped += 1
            return None
        t_out = t + delay
        if not self.reorder:
            t_out = max(t_out, self._last)
            self._last = t_out
        self.passed += 1
        return t_out


def build_plant(scenario: str, realism: bool = True, seed: int = -1) -> tuple[Plant, object]:
    """The plant of a scenario at its start pose, as ``mujoco_plant`` builds it."""
    sc = load_scenario(scenario)
    r = sc.realism if realism else Realism.off()
    if seed >= 0:
        r = dataclasses.replace(r, seed=seed)
    plant = Plant(load_params(), r, sc.partner)
    plant.reset(sc.start_pose)
    return plant, sc


class _Log:
    """Per-step truth for tests and plots (SI units)."""

    def __init__(self):
        self.rows: dict[str, list] = {
            k: [] for k in ("sample", "t", "x_true", "f_contact", "tau", "flags", "answered")
        }

    def add(self, rec: StepRecord, t: float, plant: Plant) -> None:
        gt = plant.ground_truth()
        r = self.rows
        r["sample"].append(rec.sample)
        r["t"].append(t)
        r["x_true"].append(gt.pose)
        r["f_contact"].append(gt.sensor.magnitude if gt.sensor is not None else 0.0)
        r["tau"].append(rec.tau)
        r["flags"].append(rec.flags)
        r["answered"].append(rec.answered)

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(path, **{k: np.asarray(v) for k, v in self.rows.items()})


def _peer(host: str, port: int) -> tuple[str, int]:
    return socket.getaddrinfo(host, port, socket.AF_INET, socket.SOCK_DGRAM)[0][4][0], port


def run_device(a: argparse.Namespace) -> dict:
    """The real-time loop with sockets; returns the summary (also printed as JSON)."""
    plant, sc = build_plant(a.scenario, a.realism, a.realism_seed)
    core = DeviceCore(plant, DeviceConfig(a.command_timeout, a.max_command_age, not a.no_fts))
    scale = a.time_scale
    dt_wall = plant.dt * scale
    timeout_wall = a.command_timeout * scale
    duration = sc.duration if a.duration < 0 else a.duration
    max_samples = round(duration / plant.dt) if duration > 0 else None
    peer = _peer(a.peer_address, a.peer_port)
    rng = np.random.SeedSequence(a.seed).spawn(2)
    link_out = LinkEmulator(a.drop, a.jitter * scale, a.reorder, rng[0])
    link_in = LinkEmulator(a.drop, a.jitter * scale, a.reorder, rng[1])
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((a.address, a.port))
    sock.setblocking(False)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(1))
    faulthandler.register(signal.SIGUSR1, all_threads=True)  # a hung device says where
    out_q: list[tuple[float, int, bytes]] = []  # (send time, order, datagram), a heap
    in_q: list[tuple[float, int, bytes]] = []
    order = 0
    log = _Log() if a.log else None
    silence = (
        (a.silence_at, a.silence_at + a.silence_for) if a.silence_at >= 0 else (math.inf, math.inf)
    )
    s_lo, s_hi = (round(v / plant.dt) if math.isfinite(v) else None for v in silence)
    cnt = collections.Counter()
    window = 600_000  # statistics over the last 10 min at 1 kHz: bounded memory when forever
    lateness: collections.deque[float] = collections.deque(maxlen=window)  # step - deadline
    sent_at: dict[int, float] = {}  # sample -> monotonic s its state first went out
    rtt: collections.deque[float] = collections.deque(maxlen=window)  # state -> first answer
    first_safe_after_silence = None
    first_zero_after_silence = None
    silence_t0 = None

    def emit(now: float) -> None:
        nonlocal order, silence_t0
        data = core.state_datagram()
        if s_lo is not None and s_lo <= plant.sample < s_hi:
            cnt["states_silenced"] += 1
            silence_t0 = now if silence_t0 is None else silence_t0
            return
        t = link_out.schedule(now)
        if t is None:
            cnt["states_dropped"] += 1
            return
        order += 1
        heapq.heappush(out_q, (t, order, data, plant.sample))

    def pump(until: float) -> None:
        """Send, receive and deliver until ``until`` (monotonic s)."""
        nonlocal order
        while True:
            now = time.monotonic()
            while out_q and out_q[0][0] <= now:
                _, _, data, n = heapq.heappop(out_q)
                try:
                    sock.sendto(data, peer)
                    cnt["states_sent"] += 1
                    sent_at.setdefault(n, time.monotonic())
                    if len(sent_at) > 2000:  # unanswered samples: keep the last 1000
                        for k in [k for k in sent_at if k < n - 1000]:
                            del sent_at[k]
                except OSError:
                    cnt["send_errors"] += 1
            while in_q and in_q[0][0] <= now:
                _, _, data = heapq.heappop(in_q)
                verdict = core.on_command(data, now)
                cnt["rx_" + verdict.replace(" ", "_")] += 1
                c = core.cmd
                if verdict == "accepted" and not c.safe_stop and c.sample in sent_at:
                    rtt.append(now - sent_at.pop(c.sample))  # the first answer of a sample
            if now >= until or stop:
                return
            wake = min(until, out_q[0][0] if out_q else until, in_q[0][0] if in_q else until)
            ready, _, _ = select.select([sock], [], [], max(wake - now, 0.0))
            if not ready:
                continue
            while True:
                try:
                    data, addr = sock.recvfrom(proto.MAX_DATAGRAM)
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:
                    cnt["recv_errors"] += 1
                    break
                if tuple(addr[:2]) != peer:
                    cnt["rx_from_foreign_sender"] += 1
                    continue
                t = link_in.schedule(time.monotonic())
                if t is None:
                    cnt["rx_dropped_by_link"] += 1
                    continue
                order += 1
                heapq.heappush(in_q, (t, order, data))

    t_start = time.monotonic()
    emit(t_start)
    if a.start_on_command:  # hold sample 0 until a command answers it
        last = t_start
        while not stop and core.cmd is None:
            pump(min(last + a.resend_interval * scale, time.monotonic() + 0.01))
            if core.cmd is None and time.monotonic() - last >= a.resend_interval * scale:
                emit(time.monotonic())
                last = time.monotonic()
        core.cmd_time = time.monotonic()
    t0 = time.monotonic()
    deadline = t0  # the first step follows at once
    steps = overruns = 0
    while not stop and (max_samples is None or plant.sample < max_samples):
        pump(deadline)
        if stop:
            break
        now = time.monotonic()
        lateness.append(now - deadline)
        rec = core.step(now, timeout_wall)
        steps += 1
        if silence_t0 is not None:
            if first_safe_after_silence is None and rec.flags & proto.STATE_SAFE_STOP:
                first_safe_after_silence = (now - silence_t0) / scale
            if first_zero_after_silence is None and rec.flags & proto.STATE_TORQUE_OFF:
                first_zero_after_silence = (now - silence_t0) / scale
        if log is not None:
            log.add(rec, now - t0, plant)
        emit(now)
        deadline += dt_wall
        if now - deadline > 0.1 * scale:  # far behind: resynchronise, do not burst
            overruns += 1
            deadline = now + dt_wall
    pump(time.monotonic() + 5 * dt_wall)  # let the last datagrams out
    sock.close()
    wall = time.monotonic() - t0
    late = np.asarray(lateness) * 1e6 if lateness else np.zeros(1)
    rt = np.asarray(rtt) * 1e6 if rtt else np.zeros(1)
    ages = dict(sorted(core.ages.items()))
    n_age = sum(ages.values())
    summary = {
        "scenario": sc.name,
        "steps": steps,
        "sim_time_s": plant.time,
        "wall_s": wall,
        "steps_per_wall_s": steps / wall if wall > 0 else 0.0,
        "overruns": overruns,
        "step_lateness_us": {
            "p50": float(np.percentile(late, 50)),
            "p99": float(np.percentile(late, 99)),
            "max": float(late.max()),
        },
        "round_trip_us": {
            "p50": float(np.percentile(rt, 50)),
            "p90": float(np.percentile(rt, 90)),
            "p99": float(np.percentile(rt, 99)),
            "max": float(rt.max()),
        },
        "within_one_sample": float(np.mean(rt <= dt_wall * 1e6)) if rtt else 0.0,
        "commands_accepted": core.accepted,
        "command_rejects": dict(core.rejects),
        "zero_torque_steps": core.zero_torque_steps,
        "safe_stop_steps": core.safe_stop_steps,
        "timeout_steps": core.timeout_steps,
        "command_age_samples": {str(k): v for k, v in ages.items()},
        "command_age_p50": _age_percentile(ages, n_age, 0.5),
        "command_age_p99": _age_percentile(ages, n_age, 0.99),
        "link_out": {"passed": link_out.passed, "dropped": link_out.dropped},
        "link_in": {"passed": link_in.passed, "dropped": link_in.dropped},
        "silence_samples": [s_lo, s_hi] if s_lo is not None else None,
        "safe_stop_after_silence_s": first_safe_after_silence,
        "zero_torque_after_silence_s": first_zero_after_silence,
        **dict(cnt),
    }
    if log is not None:
        log.save(Path(a.log))
    return summary


def _age_percentile(ages: dict[int, int], n: int, q: float) -> int | None:
    if n == 0:
        return None
    acc = 0
    for age, c in ages.items():
        acc += c
        if acc >= q * n:
            return age
    return max(ages)


def parse_args(argv=None) -> argparse.Namespace:
    """Command-line options (see the module docstring)."""
    ap = argparse.ArgumentParser(
        prog="udp_device", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--scenario", default="free_motion", help="scenario name or YAML path")
    ap.add_argument("--address", default="127.0.0.1", help="local IPv4 address to bind")
    ap.add_argument("--port", type=int, default=DEFAULT_PORT, help="local UDP port")
    ap.add_argument("--peer-address", default="127.0.0.1", help="the host (hardware_bridge)")
    ap.add_argument("--peer-port", type=int, default=DEFAULT_PEER_PORT, help="the host's port")
    ap.add_argument(
        "--duration", type=float, default=-1.0, help="simulated s (-1: the scenario's, 0: forever)"
    )
    ap.add_argument(
        "--command-timeout", type=float, default=0.02, help="s without a command: zero torque"
    )
    ap.add_argument(
        "--max-command-age",
        type=int,
        default=20,
        help="samples: a command answering an older sample means zero torque",
    )
    ap.add_argument("--start-on-command", action="store_true", help="hold sample 0 until answered")
    ap.add_argument(
        "--resend-interval", type=float, default=0.1, help="s between re-sends while holding"
    )
    ap.add_argument("--drop", type=float, default=0.0, help="fraction of datagrams lost [0, 1)")
    ap.add_argument("--jitter", type=float, default=0.0, help="s: uniform 0..jitter delay")
    ap.add_argument("--reorder", action="store_true", help="jitter may reorder datagrams")
    ap.add_argument("--seed", type=int, default=0, help="seed of the network emulation")
    ap.add_argument(
        "--silence-at", type=float, default=-1.0, help="simulated s: stop sending states"
    )
    ap.add_argument("--silence-for", type=float, default=0.0, help="s of silence")
    ap.add_argument(
        "--time-scale", type=float, default=1.0, help="wall s per simulated s (>= 1: slower)"
    )
    ap.add_argument("--no-realism", dest="realism", action="store_false", help="ideal plant")
    ap.add_argument("--realism-seed", type=int, default=-1, help="-1: the scenario's seed")
    ap.add_argument("--no-fts", action="store_true", help="a target without force sensor")
    ap.add_argument("--log", default="", help="npz file for the per-sample truth")
    ap.add_argument("--summary", default="", help="JSON file for the summary")
    a = ap.parse_args(argv)
    problems = []
    if not 0.0 <= a.drop < 1.0:
        problems.append(f"--drop {a.drop} must be in [0, 1)")
    if a.jitter < 0 or a.time_scale <= 0 or a.command_timeout <= 0 or a.resend_interval <= 0:
        problems.append(
            "--jitter must be >= 0; --time-scale, --command-timeout, --resend-interval > 0"
        )
    for name in ("port", "peer_port"):
        if not 1 <= getattr(a, name) <= 65535:
            problems.append(f"--{name.replace('_', '-')} {getattr(a, name)} is not a UDP port")
    if problems:
        ap.error("; ".join(problems))
    return a


def main(argv=None) -> int:
    """Entry point of ``ros2 run prr_sim udp_device``."""
    a = parse_args(argv)
    try:
        summary = run_device(a)
    except (ScenarioError, FileNotFoundError) as exc:
        print(f"error: scenario: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"error: socket {a.address}:{a.port}: {exc}", file=sys.stderr)
        return 1
    text = json.dumps(summary)
    print(f"udp_device summary: {text}", flush=True)
    if a.summary:
        Path(a.summary).parent.mkdir(parents=True, exist_ok=True)
        Path(a.summary).write_text(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
