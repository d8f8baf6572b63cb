"""ROS node ``hardware_bridge``: a real-time target over UDP on the plant's topics.

It takes the place of ``mujoco_plant``, so no other node changes: it publishes
``JOINT_STATES`` (every joint, ``JOINT_NAMES`` order) and ``GT_CONTACT_WRENCH`` (the
force-torque sensor, frame ``fts``) for every fresh sample the target sends, consumes
``JOINT_COMMAND`` and forwards it to the target with the sample counter it answers, and
publishes its counters on ``/diagnostics``. There is no ``/clock``: the graph runs on wall
time (nodes with ``use_sim_time: false``). A real target has no ground truth of the
platform, so ``GT_PLATFORM_POSE`` and ``GT_PLATFORM_TWIST`` are not published (the observer
estimates them); the wrench is the bench's FTS.

Datagrams: ``prr_hardware.udp_protocol`` (``docs/protocol.md``). The node binds to
``address:port`` (loopback by default), sends to ``peer_address:peer_port`` and looks at
datagrams from that peer only. Validation, sequencing, stamps (``epoch + sample *
sample_time``, on the sample grid), freshness and the watchdog are the pure
``prr_hardware.bridge.BridgeCore``; every reject is counted per reason and logged once.

Threads: a reader thread waits on the socket (``select``, GIL released), drains what
arrived, validates it and publishes at once; the executor thread (the graph's executor,
``node_tools.spin_node``) runs the command subscription, which encodes and sends the
command. One lock guards the core. The
watchdog runs in the reader thread: no valid datagram for ``timeout`` -> nothing is
published, every command is dropped and ``CMD_SAFE_STOP`` goes out at once and every
``safe_period``. With ``latch`` (default) the safe stop stays after the target is back
until the service ``REARM_SERVICE`` (std_srvs/Trigger) is called. On shutdown the node
sends a safe stop.
"""

from __future__ import annotations

import select
import socket
import sys
import threading
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_srvs.srv import Trigger

from prr_hardware import udp_protocol as proto
from prr_hardware.bridge import BridgeConfig, BridgeCore, Event, LatencyHistogram, Sample
from prr_model.params import load_params
from prr_msgs_py import convert, stamps, topics, wire
from prr_runtime.node_tools import (
    FaultCounter,
    ParameterError,
    declare,
    hardware_id,
    publisher,
    run_node,
    source_guard,
    status_name,
    subscription,
)

GIL_SWITCH_INTERVAL = 1e-4
"""s a thread holding the GIL keeps it while another waits (Python's default: 5 ms): the
reader thread, woken by a datagram, must get it within a fraction of a sample even while
the executor thread runs the controller beside it (``prr_loop`` with ``--hardware``)."""
REARM_SERVICE = topics.REARM_SERVICE
"""std_srvs/Trigger: release the safe stop latched by a watchdog trip."""
DIAGNOSTICS_NAME = "prr_hardware/hardware_bridge"
_RING = 4096  # samples whose receive time is kept, for the round-trip statistics


class BridgeNode(Node):
    """Thin adapter around :class:`BridgeCore`: a UDP socket, a reader thread, topics."""

    def __init__(self, **kwargs):
        super().__init__("hardware_bridge", **kwargs)
        self.address = declare(self, "address", "127.0.0.1", "local IPv4 address to bind")
        self.port = declare(self, "port", 47111, "local UDP port", 1, 65535)
        self.peer_address = declare(
            self, "peer_address", "127.0.0.1", "IPv4 address of the real-time target"
        )
        self.peer_port = declare(self, "peer_port", 47110, "UDP port of the target", 1, 65535)
        dt_ns = declare(
            self, "sample_time_ns", 1_000_000, "the target's sample time (ns)", 1, 1_000_000_000
        )
        timeout = declare(
            self,
            "timeout",
            0.02,
            "wall s without a valid datagram before the watchdog trips",
            1e-3,
            10.0,
        )
        max_age = declare(
            self,
            "max_age",
            0.02,
            "wall s: later datagrams and older commands are dropped (0: no age check)",
            0.0,
            10.0,
        )
        safe_period = declare(
            self, "safe_period", 0.01, "wall s between safe stops while tripped", 1e-3, 1.0
        )
        latch = declare(self, "latch", True, "keep the safe stop after a trip until rearmed")
        origin = declare(
            self,
            "stamp_origin",
            "wall",
            "stamp epoch: wall time of the first sample, or zero",
            choices=("wall", "zero"),
        )
        limit = declare(
            self,
            "torque_limit",
            load_params().torque_limit,
            "N m per active joint; commands are clipped to it",
            1e-3,
            1000.0,
        )
        scale = declare(
            self,
            "time_scale",
            1.0,
            "wall s per target s: 1 for a real target, > 1 for a slowed-down simulated one",
            1e-3,
            1000.0,
        )
        self.min_subscribers = declare(
            self,
            "min_subscribers",
            0,
            "joint-state subscribers to wait for before the first sample is published",
            0,
            100,
        )
        self.diag_period = declare(
            self, "diagnostics_period", 1.0, "wall s between /diagnostics", 0.01, 60.0
        )
        try:
            cfg = BridgeConfig(dt_ns, timeout, max_age, safe_period, latch, origin, limit, scale)
        except ValueError as exc:
            raise ParameterError(f"bridge parameters: {exc}") from exc
        try:
            peer_ip = socket.getaddrinfo(
                self.peer_address, self.peer_port, socket.AF_INET, socket.SOCK_DGRAM
            )[0][4][0]
        except (socket.gaierror, IndexError) as exc:
            raise ParameterError(
                f"parameter 'peer_address' = {self.peer_address!r}: {exc}"
            ) from exc
        self.peer = (peer_ip, self.peer_port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((self.address, self.port))
        except OSError as exc:
            self.sock.close()
            raise ParameterError(
                f"parameter 'address'/'port': cannot bind {self.address}:{self.port}: {exc}"
            ) from exc
        self.sock.setblocking(False)

        self.faults = FaultCounter(self.get_logger())
        self.lock = threading.Lock()
        self.core = BridgeCore(cfg, self.peer, self.faults)
        self.pub_js = publisher(self, topics.JOINT_STATES)
        self.pub_wrench = publisher(self, topics.GT_CONTACT_WRENCH)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.cmd_guard = source_guard(
            self, topics.JOINT_COMMAND, "expected_command_publisher", "impedance_controller"
        )
        subscription(self, topics.JOINT_COMMAND, self.on_command, raw=True, guard=self.cmd_guard)
        self.create_service(Trigger, REARM_SERVICE, self.on_rearm)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.diag_period, self.publish_diagnostics, clock=steady)
        self._rx_time = np.full(_RING, np.nan)  # monotonic receive time per sample % _RING
        # streaming statistics: a report over 20000 kept samples took 7-27 ms of the GIL
        self.publish_latency = LatencyHistogram()
        self.command_latency = LatencyHistogram()
        self.round_trip = LatencyHistogram()
        self.wake_delay_max = 0.0  # s the reader woke after its select timeout, worst
        self._subscribed = self.min_subscribers == 0
        self.held_back = 0  # samples not published while waiting for subscribers
        self._stop = threading.Event()
        sys.setswitchinterval(min(sys.getswitchinterval(), GIL_SWITCH_INTERVAL))
        self._reader = threading.Thread(target=self._read_loop, name="udp_reader", daemon=True)
        self._reader.start()
        self.get_logger().info(
            f"bound {self.address}:{self.port}, target {self.peer[0]}:{self.peer[1]}; "
            f"sample time {dt_ns} ns, watchdog {timeout * 1e3:.1f} ms, max age "
            f"{max_age * 1e3:.1f} ms, latch {latch}, stamps from {origin}; waiting for the target"
        )

    # ------------------------------------------------------------------ target -> graph
    def _read_loop(self) -> None:
        """The reader thread: wait for the socket (or the watchdog's next deadline), then
        handle what arrived right here (the GIL is released while it waits)."""
        sock = self.sock
        while not self._stop.is_set():
            t_call = time.monotonic()
            with self.lock:
                wait = self.core.next_wakeup(t_call)
            try:
                ready, _, _ = select.select([sock], [], [], wait)
            except (OSError, ValueError):
                break  # socket closed at shutdown
            if not ready:  # woke by the timeout: how late (the host's scheduling)
                late = time.monotonic() - t_call - wait
                self.wake_delay_max = max(self.wake_delay_max, late)
            self._service()

    def _service(self) -> None:
        """Drain the socket, run the watchdog, publish the fresh samples."""
        sock = self.sock
        batch = []
        wall_ns = time.time_ns()
        now = time.monotonic()
        while True:
            try:
                data, addr = sock.recvfrom(proto.MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as exc:
                if self._stop.is_set():
                    return
                with self.lock:
                    self.faults("socket error", str(exc))
                break
            batch.append((data, addr))
        with self.lock:
            safe, events = self.core.poll(now)
            samples, more = self.core.on_datagrams(batch, now, wall_ns)
        if safe is not None:
            self._send(safe)
        for ev in events + more:
            self._log(ev)
        if samples and not self._subscribed:
            self._subscribed = self.pub_js.get_subscription_count() >= self.min_subscribers
            if not self._subscribed:
                if self.held_back == 0:
                    self.get_logger().info(
                        f"holding samples back until {self.min_subscribers} joint-state "
                        f"subscribers match (min_subscribers; "
                        f"{self.pub_js.get_subscription_count()} now)"
                    )
                self.held_back += len(samples)
                return
            self.get_logger().info(
                f"{self.min_subscribers} joint-state subscribers matched: publishing "
                f"from sample {samples[0].sample} ({self.held_back} held back)"
            )
        for s in samples:
            self._publish(s, now)

    def _publish(self, s: Sample, t_rx: float) -> None:
        self.pub_js.publish(wire.joint_state_to_raw(s.stamp_ns, s.q, s.qd, s.tau))
        if s.wrench is not None:
            self.pub_wrench.publish(wire.wrench6_to_raw(s.stamp_ns, s.wrench))
        self._rx_time[s.sample % _RING] = t_rx
        self.publish_latency.add(time.monotonic() - t_rx)

    def _log(self, ev: Event) -> None:
        log = self.get_logger()  # rclpy: one severity per call site
        if ev.level == "error":
            log.error(ev.text)
        elif ev.level == "warning":
            log.warning(ev.text)
        else:
            log.info(ev.text)

    def _send(self, data: bytes) -> None:
        try:
            self.sock.sendto(data, self.peer)
        except OSError as exc:  # e.g. no route; the watchdog of the target covers it
            with self.lock:
                self.faults("send failed", str(exc))

    # ------------------------------------------------------------------ graph -> target
    def on_command(self, data: bytes) -> None:
        """Forward one (serialized) torque command of the graph to the target."""
        t0 = time.monotonic()
        try:
            stamp, tau = convert.torque_command_from_msg(wire.TORQUE_COMMAND.message(data))
        except convert.MessageError as exc:
            with self.lock:
                self.faults("rejected torque command", str(exc))
            return
        if self.cmd_guard.present:  # none forwarded: the target's watchdog stops it safely
            with self.lock:
                self.faults("torque command dropped: a stranger publishes commands", f"{stamp} ns")
            return
        with self.lock:
            data = self.core.on_command(stamp, tau, t0)
            epoch = self.core.epoch_ns
        if data is None:
            return
        self._send(data)
        t1 = time.monotonic()
        self.command_latency.add(t1 - t0)
        if epoch is not None:
            t_rx = self._rx_time[((stamp - epoch) // self.core.dt_ns) % _RING]
            if np.isfinite(t_rx) and t1 - t_rx < 1.0:
                self.round_trip.add(t1 - t_rx)

    def on_rearm(self, request, response):
        """std_srvs/Trigger: release a latched safe stop."""
        with self.lock:
            ok, text = self.core.rearm()
        response.success, response.message = ok, text
        if ok:
            self.get_logger().info(f"rearm: {text}")
        else:
            self.get_logger().warning(f"rearm refused: {text}")
        return response

    # ------------------------------------------------------------------ diagnostics
    def latency_stats(self) -> dict[str, float]:
        """p50/p99/max (us) of: receive -> published, command callback -> sent, and
        receive of a sample -> its command sent (the graph's round trip seen here)."""
        out = {}
        for name, hist in (
            ("publish_latency", self.publish_latency),
            ("command_latency", self.command_latency),
            ("round_trip", self.round_trip),
        ):
            p50, p99, mx = hist.summary_us()
            out |= {f"{name}_p50_us": p50, f"{name}_p99_us": p99, f"{name}_max_us": mx}
        return out

    def publish_diagnostics(self) -> None:
        """Counters, rejects per reason and latencies on /diagnostics."""
        with self.lock:
            values = {**self.core.stats(), **self.faults.counts}
            trip_delays = list(self.core.trip_delays)
        values |= {k: f"{v:.1f}" for k, v in self.latency_stats().items()}
        values["reader_wake_delay_max_us"] = f"{self.wake_delay_max * 1e6:.0f}"
        values["held_back_for_subscribers"] = self.held_back
        if trip_delays:
            values["last_trip_after_ms"] = f"{trip_delays[-1] * 1e3:.2f}"
        link = values["link"]
        if link == "tripped" or values["latched"]:
            level = DiagnosticStatus.ERROR
        elif self.faults.total or link == "waiting":
            level = DiagnosticStatus.WARN
        else:
            level = DiagnosticStatus.OK
        st = DiagnosticStatus(
            level=level,
            name=status_name(self, DIAGNOSTICS_NAME),
            hardware_id=hardware_id(self),
            message=f"link {link}" + (", safe stop latched" if values["latched"] else ""),
            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
        )
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = stamps.ns_to_stamp(time.time_ns())
        self.pub_diag.publish(arr)

    def summary(self) -> str:
        """One line of counters for the log."""
        with self.lock:
            s = self.core.stats()
            faults = dict(self.faults.counts)
        lat = self.latency_stats()
        return (
            f"epoch {s['epoch_ns']} ns; published {s['published']} samples (last {s['last_sample']}), forwarded "
            f"{s['forwarded_commands']} commands, safe stops {s['safe_stops_sent']}, trips "
            f"{s['trips']}; rx gaps {s['rx_gaps']} (lost {s['rx_lost']}), duplicates "
            f"{s['rx_duplicates']}, old {s['rx_old']}; rejected {faults or 0}; latency us "
            f"publish p50 {lat['publish_latency_p50_us']:.0f} p99 {lat['publish_latency_p99_us']:.0f}, "
            f"command p50 {lat['command_latency_p50_us']:.0f} p99 {lat['command_latency_p99_us']:.0f}, "
            f"round trip p50 {lat['round_trip_p50_us']:.0f} p99 {lat['round_trip_p99_us']:.0f}, "
            f"reader wake delay max {self.wake_delay_max * 1e6:.0f}"
        )

    def close(self) -> None:
        """Stop the reader, command the safe stop, close the socket (idempotent)."""
        if self._stop.is_set():
            return
        self._stop.set()
        self._reader.join(timeout=1.0)
        with self.lock:
            safe = self.core.safe_stop(time.monotonic()) if self.core.armed else None
        if safe is not None:
            self._send(safe)
        print(f"hardware_bridge: {self.summary()}", flush=True)
        self.sock.close()

    def destroy_node(self):
        """Close the socket and the reader thread too (a node built in a test)."""
        self.close()
        return super().destroy_node()


def main(args=None) -> int:
    """Entry point of ``ros2 run prr_hardware hardware_bridge``."""
    return run_node(BridgeNode, args=args)


if __name__ == "__main__":
    raise SystemExit(main())
