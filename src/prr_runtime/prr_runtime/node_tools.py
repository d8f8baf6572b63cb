"""Plumbing every prr node shares: ranged parameters, a counted-and-logged-once error
tally, and a Jazzy-style main() that shuts down cleanly."""

from __future__ import annotations

import dataclasses
import faulthandler
import gc
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable

import rclpy
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from prr_runtime.gate import Admit
from prr_runtime.liveness import Liveliness
from prr_runtime.parent import follow_parent
from prr_runtime.sources import SourceGuard

EXECUTOR_ENV = "PRR_EXECUTOR"
"""Environment variable choosing the executor of every prr node: ``events`` (default) or
``single`` (rclpy's stock SingleThreadedExecutor, for comparison)."""


UP_LINE = "prr: nodes up:"
"""Printed (stdout) by every prr process once all its nodes are built, before it spins:
starters wait for it to order processes (e.g. the recorder after the graph, see
``prr_experiments.demo.run_demo``)."""


END_LINE = "prr: run over:"
"""Printed (stdout) by the node that drives the run (the plant) when it has simulated its
duration: the starter then stops the other processes at once (``prr_bringup.bringup``), before
they take the missing samples for a lost neighbour."""


class NodeGaveUpError(RuntimeError):
    """A node's own loop cannot go on (it has logged why): the process exits with 1."""


class ParameterError(ValueError):
    """A parameter value the node refuses to start with."""


@dataclasses.dataclass(frozen=True)
class _Rule:
    """How one declared parameter is checked, and applied while the node runs."""

    default: object
    description: str
    lo: float | None
    hi: float | None
    choices: tuple[str, ...] | None
    apply: Callable | None


def _check(name: str, rule: _Rule, value):
    """``value`` if it is valid for ``rule`` (length, range, choices); else ParameterError.

    Arrays come as lists from an override and as ``array.array`` from a service call."""
    if not isinstance(value, str | bytes) and hasattr(value, "__len__"):
        value = list(value)
    if isinstance(rule.default, list | tuple) and len(value) != len(rule.default):
        raise ParameterError(
            f"parameter '{name}' = {list(value)} must have {len(rule.default)} entries: "
            f"{rule.description}"
        )
    if rule.lo is not None and rule.hi is not None and not isinstance(value, bool | str):
        vals = value if isinstance(value, list | tuple) else [value]
        for v in vals:
            if not rule.lo <= v <= rule.hi:
                raise ParameterError(
                    f"parameter '{name}' = {value} is outside [{rule.lo}, {rule.hi}]: "
                    f"{rule.description}"
                )
    if rule.choices and value not in rule.choices:
        raise ParameterError(f"parameter '{name}' = {value!r} must be one of {rule.choices}")
    return value


def declare(
    node: Node,
    name: str,
    default,
    description: str,
    lo: float | None = None,
    hi: float | None = None,
    choices: tuple[str, ...] | None = None,
    apply: Callable | None = None,
):
    """Declare a parameter with a descriptor (and range) and return its checked value.

    Raises :class:`ParameterError` naming the parameter when the value (from YAML or
    ``--ros-args -p``) has the wrong length, is outside ``[lo, hi]`` or not one of
    ``choices``. Without ``apply`` the parameter is read-only, and ``ros2 param set``
    says so. With it, a new value gets the same checks while the node runs, and then
    ``apply(value)``, which may refuse it with a ValueError (see :func:`_on_set`).
    """
    desc = ParameterDescriptor(name=name, description=description, read_only=apply is None)
    constraints = []
    if lo is not None and hi is not None:
        if isinstance(default, bool):
            pass
        elif isinstance(default, int):
            desc.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
        elif isinstance(default, float):
            desc.floating_point_range = [
                FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)
            ]
        elif isinstance(default, list | tuple):
            constraints.append(f"{len(default)} values, each in [{lo:g}, {hi:g}]")
    if choices:
        constraints.append("one of: " + ", ".join(choices))
    constraints.append("applies live" if apply is not None else "read-only: set at start-up")
    desc.additional_constraints = "; ".join(constraints)
    _widen_override(node, name, default)
    try:
        value = node.declare_parameter(name, default, desc).value
    except Exception as exc:  # rclpy raises several types for a bad override
        raise ParameterError(f"parameter '{name}': {exc}") from exc
    rule = _Rule(default, description, lo, hi, choices, apply)
    value = _check(name, rule, value)
    rules = getattr(node, "_prr_rules", None)
    if rules is None:
        rules = {}
        node._prr_rules = rules
        node.add_on_set_parameters_callback(lambda params: _on_set(node, rules, params))
    rules[name] = rule
    return value


def declare_flat(node: Node, name: str, per: int, description: str) -> list[float]:
    """Declare a read-only double array of any length that is a multiple of ``per`` (a
    list of ``per``-tuples, flat), empty by default; return it checked.

    Raises :class:`ParameterError` naming the parameter for a wrong length or a value
    that is not finite."""
    desc = ParameterDescriptor(
        name=name,
        description=description,
        read_only=True,
        type=ParameterType.PARAMETER_DOUBLE_ARRAY,
        additional_constraints=f"a multiple of {per} values; read-only: set at start-up",
    )
    try:
        value = node.declare_parameter(name, Parameter.Type.DOUBLE_ARRAY, desc).value
    except Exception as exc:  # rclpy raises several types for a bad override
        raise ParameterError(f"parameter '{name}': {exc}") from exc
    value = [] if value is None else [float(v) for v in value]
    if len(value) % per or not all(math.isfinite(v) for v in value):
        raise ParameterError(
            f"parameter '{name}' = {value} must be finite numbers, a multiple of {per}: "
            f"{description}"
        )
    return value


def _widen_override(node: Node, name: str, default) -> None:
    """Take an integer override of a double parameter (``-p duration:=0``, a YAML ``0``) as
    the double it means (rclpy would refuse it for its type); an integer array for a double
    array likewise. rclpy keeps the overrides in ``Node._parameter_overrides``."""
    from rclpy.parameter import Parameter

    overrides = getattr(node, "_parameter_overrides", None)
    p = overrides.get(name) if isinstance(overrides, dict) else None
    if p is None:
        return
    floats = (
        isinstance(default, list | tuple) and default and all(isinstance(v, float) for v in default)
    )
    if isinstance(default, float) and p.type_ == Parameter.Type.INTEGER:
        overrides[name] = Parameter(name, Parameter.Type.DOUBLE, float(p.value))
    elif floats and p.type_ == Parameter.Type.INTEGER_ARRAY:
        overrides[name] = Parameter(name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in p.value])


def _on_set(node: Node, rules: dict, params) -> SetParametersResult:
    """Check every live parameter of a ``set`` like at start-up, then apply them.

    A node whose parameters depend on each other stages them in ``apply`` and checks and
    takes them together in ``node._prr_commit()``, so that a refused set changes nothing.
    """
    staged = []
    for p in params:
        rule = rules.get(p.name)
        if rule is None or rule.apply is None:  # rclpy's own, or read-only (rclpy refuses)
            continue
        try:
            staged.append((rule.apply, _check(p.name, rule, p.value)))
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
    commit = getattr(node, "_prr_commit", None)
    try:
        for apply, value in staged:
            apply(value)
        if commit is not None and staged:
            commit()
    except ValueError as exc:
        return SetParametersResult(successful=False, reason=str(exc))
    return SetParametersResult(successful=True)


def log_sink(node: Node) -> Callable[[str, str], None]:
    """``log(level, text)`` for the pure cores: level "info" or "warning" to the node's
    logger (one call site per level: rclpy ties a call site to one severity)."""
    logger = node.get_logger()

    def log(level: str, text: str) -> None:
        if level == "warning":
            logger.warning(text)
        else:
            logger.info(text)

    return log


class FaultCounter:
    """Counts rejected inputs per reason and logs each reason once (then every 1000th)."""

    def __init__(self, logger):
        self._logger = logger
        self.counts: dict[str, int] = {}

    def __call__(self, reason: str, detail: str = "") -> None:
        n = self.counts.get(reason, 0) + 1
        self.counts[reason] = n
        if n == 1 or n % 1000 == 0:
            self._logger.warning(f"{reason} (#{n}){': ' + detail if detail else ''}")

    @property
    def total(self) -> int:
        """All faults counted so far."""
        return sum(self.counts.values())


DIAGNOSTICS = "/diagnostics"
"""The aggregator's topic (diagnostic_msgs/DiagnosticArray), absolute as ROS tools expect:
graphs in several namespaces share it, and their statuses differ by :func:`status_name` and
:func:`hardware_id`."""


def status_name(node: Node, task: str) -> str:
    """A DiagnosticStatus name as diagnostic_updater writes it, ``"<node>: <task>"``, with the
    node's fully qualified name (``/left/mujoco_plant: prr_sim/mujoco_plant``): unique per
    graph on the shared ``/diagnostics``."""
    return f"{node.get_fully_qualified_name()}: {task}"


def hardware_id(node: Node) -> str:
    """The robot a node's status is about: ``prr`` at the root, ``prr/left`` for the graph of
    namespace ``/left``."""
    ns = node.get_namespace().strip("/")
    return f"prr/{ns}" if ns else "prr"


def diagnostics(
    node: Node,
    name: str,
    faults: FaultCounter,
    state: Callable[[], dict],
    period: float = 1.0,
):
    """Publish ``name``'s state and fault counts on /diagnostics every ``period`` wall s.

    The status is named ``"<node's full name>: name"`` (:func:`status_name`), its
    hardware_id is :func:`hardware_id`. ``state()`` gives the node's counters and state as
    a mapping (values shown as text); the level is OK without faults, WARN with any. Off
    the sample path: a steady timer.
    """
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS, 10)

    def tick() -> None:
        values = {**state(), **faults.counts}
        level = DiagnosticStatus.OK if faults.total == 0 else DiagnosticStatus.WARN
        message = "running" if faults.total == 0 else f"{faults.total} inputs rejected"
        bad = strangers(node)
        for g in bad:
            values[f"stranger on {g.topic}"] = g.describe()
        if bad:
            level = DiagnosticStatus.ERROR
            message = "a second publisher on " + ", ".join(g.topic for g in bad)
        st = DiagnosticStatus(
            level=level,
            name=status_name(node, name),
            message=message,
            hardware_id=hardware_id(node),
            values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()],
        )
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = node.get_clock().now().to_msg()
        pub.publish(arr)

    return node.create_timer(period, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))


class InputWatch:
    """Says once when an input stops (a dead neighbour node) and once when it is back.

    ``seen(stamp)`` on every valid message; ``check()`` from a steady timer: silent for
    more than ``timeout`` wall s after the first message -> one warning naming what was
    lost and the last sample received; :attr:`lost` stays True until the next message.
    """

    def __init__(self, logger, what: str, timeout: float, consequence: str = ""):
        self._logger, self.what, self.timeout = logger, what, float(timeout)
        self.consequence = consequence
        self.last_wall: float | None = None
        self.last_stamp = -1
        self.lost = False
        self.times_lost = 0

    def seen(self, stamp: int) -> None:
        """A valid message of sample ``stamp`` (ns) arrived now."""
        self.last_wall, self.last_stamp = time.monotonic(), stamp
        if self.lost:
            self.lost = False
            self._logger.info(f"{self.what} back at sample stamp {stamp} ns")

    def check(self) -> bool:
        """True (and one warning) when the input has just been declared lost."""
        if self.lost or self.last_wall is None:
            return False
        silent = time.monotonic() - self.last_wall
        if silent <= self.timeout:
            return False
        self.lost = True
        self.times_lost += 1
        self._logger.warning(
            f"lost {self.what}: nothing for {silent:.3f} s since sample stamp "
            f"{self.last_stamp} ns{'; ' + self.consequence if self.consequence else ''}"
        )
        return True


def input_watch(node: Node, what: str, consequence: str = "") -> InputWatch:
    """An :class:`InputWatch` with the node's ``input_timeout`` parameter (wall s)."""
    timeout = declare(
        node, "input_timeout", 0.5, f"wall s without {what} before saying so", 1e-3, 60.0
    )
    return InputWatch(node.get_logger(), what, timeout, consequence)


_FUTURE, _STALE = Admit.FUTURE, Admit.STALE


class NodeGate:
    """A :class:`~prr_runtime.gate.SampleGate` read against the node's own clock.

    ``admit(stamp, what)`` returns the verdict and counts a future or stale sample in
    ``faults`` (logged once per kind); ``accept(stamp)`` advances the gate.
    """

    def __init__(self, node: Node, faults: FaultCounter, tolerance: float):
        from prr_runtime.gate import SampleGate

        self.gate = SampleGate(round(tolerance * 1e9))
        self.faults = faults
        self._now = node.get_clock().handle.get_now
        self._peak = 0

    @property
    def last(self) -> int:
        """The last accepted stamp (ns), -1 before the first."""
        return self.gate.last

    def now_ns(self) -> int:
        """The latest time (ns) the node's clock has read: sim time on use_sim_time, else
        the wall clock. A clock that jumps back (a second ``/clock`` publisher, a replay)
        does not make the real samples look future."""
        self._peak = max(self._peak, self._now().nanoseconds)
        return self._peak

    def admit(self, stamp: int, what: str, count_stale: bool = True):
        """The gate's verdict on ``stamp`` [ns]; future (and ``count_stale``) ones counted."""
        now = self.now_ns()
        verdict = self.gate.check(stamp, now)
        if verdict is _FUTURE or (verdict is _STALE and count_stale):
            self.faults(
                f"{verdict.value} {what} ignored",
                self.gate.describe(verdict, stamp, self.gate.last, now),
            )
        return verdict

    def accept(self, stamp: int) -> None:
        """The node acted on sample ``stamp`` [ns]."""
        self.gate.accept(stamp)


def sample_gate(node: Node, faults: FaultCounter) -> NodeGate:
    """A :class:`NodeGate` with the node's ``future_tolerance`` parameter (s)."""
    from prr_runtime.gate import DEFAULT_TOLERANCE

    if node.has_parameter("future_tolerance"):
        tol = node.get_parameter("future_tolerance").value
    else:
        tol = declare(
            node,
            "future_tolerance",
            DEFAULT_TOLERANCE,
            "s a sample's stamp may lead the node's clock (must exceed the /clock period)",
            1e-3,
            3600.0,
        )
    return NodeGate(node, faults, tol)


def make_executor(context=None) -> Executor:
    """The executor every prr node spins: rclpy's C++ EventsExecutor by default.

    The stock SingleThreadedExecutor rebuilds its wait set in Python on every wake; the
    EventsExecutor dispatches from rmw callbacks and closes a 4-process ring faster
    (``bench/ring.py``, ``docs/bench``). ``PRR_EXECUTOR=single``
    selects the stock one.
    """
    kind = os.environ.get(EXECUTOR_ENV, "events")
    if kind == "single":
        return SingleThreadedExecutor(context=context)
    if kind != "events":
        raise ParameterError(f"{EXECUTOR_ENV}={kind!r} must be 'events' or 'single'")
    from rclpy.experimental import EventsExecutor

    return EventsExecutor(context=context)


def spin_nodes(nodes: list[Node], executor: Executor | None = None) -> None:
    """Spin ``nodes`` on one executor until shutdown.

    Waits on a future that only a stop signal completes (:func:`take_signals`), in bounded
    slices: the EventsExecutor's ``spin()`` does not dispatch at all in rclpy 7.1, and its
    ``spin_once`` returns after every callback (a Python loop turn per message).
    """
    from rclpy.task import Future

    from prr_runtime import intra

    ex = executor or make_executor(nodes[0].context)
    for node in nodes:
        ex.add_node(node)
    bus = intra.bus_of(nodes[0].context)
    if bus is not None:
        bus.attach(ex)
    stopped = Future()  # done after a stop signal
    _SPINNING.append(stopped)
    try:
        while ok(nodes[0].context):
            ex.spin_until_future_complete(stopped, timeout_sec=0.2)
    finally:
        _SPINNING.remove(stopped)
        # release the nodes' handles: destroy_node() otherwise busy-waits for ever on a
        # node the EventsExecutor still uses (seen once after SIGINT mid-callback)
        for node in nodes:
            ex.remove_node(node)
        ex.shutdown()


def drive(driver: Node, nodes: list[Node]) -> None:
    """Run ``driver.spin()`` (a node with its own loop on its own ``executor_``, the plant)
    with every other node of ``nodes`` on that executor, until it returns."""
    from prr_runtime import intra

    ex = driver.executor_
    others = [n for n in nodes if n is not driver]
    for node in others:
        ex.add_node(node)
    bus = intra.bus_of(driver.context)
    if bus is not None:
        bus.attach(ex)
    try:
        driver.spin()
    finally:
        for node in others:
            ex.remove_node(node)


def spin_node(node: Node, executor: Executor | None = None) -> None:
    """Spin one node until shutdown (see :func:`spin_nodes`)."""
    spin_nodes([node], executor)


def run_node(
    factory: Callable[[], Node], spin: Callable[[Node], None] | None = None, args=None
) -> int:
    """Init rclpy, build the node, spin it, and shut down the Jazzy way.

    ``spin`` replaces :func:`spin_node` for nodes with their own loop. Returns the exit code:
    1 (with one clear line on stderr) when the node refuses its parameters.
    """
    return run_nodes([factory], (lambda nodes: spin(nodes[0])) if spin else None, args)


_STOP: list[int] = []
"""The SIGINT / SIGTERM that asked this process to stop (see :func:`take_signals`)."""
_SPINNING: list = []
"""The futures :func:`spin_nodes` spins on; a stop signal completes them."""
_WAKE = threading.Event()


def _on_stop_signal(signum: int, _frame) -> None:
    # no lock the main thread may hold here (a Future's is held while it adds a callback)
    _STOP.append(signum)
    _WAKE.set()


def _complete_spins() -> None:
    _WAKE.wait()
    for future in list(_SPINNING):
        if not future.done():
            future.set_result(_STOP[0])  # a busy EventsExecutor returns after its callback


def take_signals() -> None:
    """Make SIGINT and SIGTERM end the spin loops between callbacks (main thread only).

    rclpy's own handlers shut the context down at once, from another thread, while a
    callback may still be publishing ("publisher's context is invalid"), and Python's
    SIGINT handler then raises KeyboardInterrupt wherever the main thread is. Either way an
    ordinary Ctrl-C logged a FATAL "Exception in ... callback". Here a signal is only
    noted; :func:`ok` turns false, the loops return, and the nodes are destroyed before
    the context is shut down. A second signal changes nothing; SIGKILL still stops a node
    that hangs, and SIGUSR1 first prints every thread's Python stack to stderr.
    """
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _on_stop_signal)
    faulthandler.register(signal.SIGUSR1, all_threads=True)  # a hung node says where
    follow_parent()
    threading.Thread(target=_complete_spins, name="prr_stop", daemon=True).start()


def ok(context) -> bool:
    """True while the process should go on: ``context`` is up and no stop signal came."""
    return context.ok() and not _STOP


def run_nodes(
    factories: list[Callable[[], Node]],
    spin: Callable[[list[Node]], None] | None = None,
    args=None,
    intra_process: bool = False,
) -> int:
    """Init rclpy, build every node, spin them on one executor, and shut down.

    ``intra_process``: messages between these nodes are delivered by a direct call
    (:mod:`prr_runtime.intra`) instead of through DDS. A node with a ``spin()`` method of its
    own (the plant) drives the others (:func:`drive`); the process ends when it returns.
    Returns 1 when a node refuses its parameters (with one clear line on stderr), or when
    its own loop gives up (:class:`NodeGaveUpError`, logged by the node).
    """
    from prr_runtime import intra

    if intra_process:
        intra.ignore_local_endpoints()  # before the participant: see prr_runtime.intra
    rclpy.init(
        args=args if args is not None else sys.argv,
        signal_handler_options=SignalHandlerOptions.NO,
    )
    take_signals()
    context = rclpy.get_default_context()
    bus = intra.enable(context) if intra_process else None
    nodes: list[Node] = []
    code = 0
    try:
        for factory in factories:
            nodes.append(factory())
        if bus is not None:
            bus.link(nodes)
            if not bus.dds_readers:  # then a second publisher there is not heard: say so
                nodes[0].create_timer(
                    1.0, bus.check_publishers, clock=Clock(clock_type=ClockType.STEADY_TIME)
                )
        print(f"{UP_LINE} {', '.join(n.get_name() for n in nodes)}", flush=True)
        drivers = [n for n in nodes if callable(getattr(n, "spin", None))]
        if spin is None and len(nodes) > 1 and drivers:
            spin = lambda nodes: drive(drivers[0], nodes)  # noqa: E731
        (spin or spin_nodes)(nodes)
    except (ParameterError, ParameterException) as exc:
        print(f"error: {exc}".replace("\n", " "), file=sys.stderr)
        code = 1
    except NodeGaveUpError:
        code = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        shut_down(nodes, context)
    return code


def shut_down(nodes: list[Node], context) -> None:
    """Close and destroy ``nodes`` (last built first), end the process's intra-process bus
    and shut ``context`` down; ``nodes`` is emptied."""
    from prr_runtime import intra

    for node in reversed(nodes):
        close = getattr(node, "close", None)
        if close is not None:
            close()
        node.destroy_node()
    intra.disable(context)
    if context is rclpy.get_default_context():
        rclpy.try_shutdown()  # also replaces the default context, so rclpy.init works again
    else:
        rclpy.try_shutdown(context=context)
    # free the nodes (and the extension objects they hold, e.g. ruckig trajectories) now:
    # left to interpreter exit, nanobind reports them as leaked
    nodes.clear()
    gc.collect()


def publisher(node: Node, topic: str, asserted: bool = False):
    """A publisher on one of the graph's topics, with its message type and QoS.

    ``asserted``: its liveliness is MANUAL_BY_TOPIC (:func:`prr_msgs_py.qos.asserted`); the
    node keeps it alive with :func:`assert_while`.
    """
    from prr_msgs_py.qos import asserted as manual
    from prr_msgs_py.topics import TOPIC_QOS, TOPIC_TYPES
    from prr_runtime import intra

    q = manual(TOPIC_QOS[topic]) if asserted else TOPIC_QOS[topic]
    bus = intra.bus_of(node.context)
    if bus is not None:
        return bus.publisher(node, TOPIC_TYPES[topic], topic, q)
    return node.create_publisher(TOPIC_TYPES[topic], topic, q)


def subscription(
    node: Node,
    topic: str,
    callback,
    raw: bool = False,
    depth: int | None = None,
    liveliness: Liveliness | None = None,
    guard: SourceGuard | None = None,
):
    """A subscription to one of the graph's topics, with its message type and QoS.

    ``raw``: the callback gets the serialized bytes (read them with ``wire.Layout.message``).
    ``depth``: keep only this many unread samples (e.g. 1: always the newest) instead of the
    topic's depth. In a process with intra-process delivery (:mod:`prr_runtime.intra`) a
    message of a publisher in the process reaches ``callback`` by a direct call instead
    (and once); other processes' messages come through DDS as ever.
    ``liveliness``: told the topic's DDS liveliness events (and when it is delivered
    inside the process). ``guard`` (from :func:`source_guard`): told the matched writers,
    those of the process included.
    """
    import copy

    from rclpy.event_handler import SubscriptionEventCallbacks

    from prr_msgs_py.topics import TOPIC_QOS, TOPIC_TYPES
    from prr_runtime import intra

    q = TOPIC_QOS[topic]
    if depth is not None:
        q = copy.copy(q)
        q.depth = depth
    events = None
    if liveliness is not None or guard is not None:
        events = SubscriptionEventCallbacks(
            liveliness=None
            if liveliness is None
            else lambda info: liveliness.changed(topic, info.alive_count, time.monotonic()),
            matched=None if guard is None else lambda info: _matched(node, guard, info),
            incompatible_qos=None if guard is None else lambda info: _incompatible(node, topic),
        )
    bus = intra.bus_of(node.context)
    if bus is not None:

        def local(n_publishers: int) -> None:
            if liveliness is not None:
                liveliness.delivered_locally(topic, time.monotonic())
            if guard is not None:  # the process's own writers match no reader of it
                _refresh(node, guard, local=n_publishers)

        return bus.subscription(node, TOPIC_TYPES[topic], topic, callback, q, raw, events, local)
    return node.create_subscription(
        TOPIC_TYPES[topic], topic, callback, q, raw=raw, event_callbacks=events
    )


def source_guard(node: Node, topic: str, parameter: str, default: str = "") -> SourceGuard:
    """A :class:`~prr_runtime.sources.SourceGuard` of ``topic`` expecting the node named by
    the read-only parameter ``parameter`` (default ``default``; ``""``: any one publisher).

    Pass it to :func:`subscription`. It is refreshed from the graph when the matched
    writers change and every wall second; /diagnostics turns ERROR while it sees a
    stranger, and the log says when one comes and goes.
    """
    if node.has_parameter(parameter):  # one parameter for several topics of one node
        expected = node.get_parameter(parameter).value
    else:
        expected = declare(
            node,
            parameter,
            default,
            f"the only node that may publish on {topic} (node name or /namespace/name; "
            "empty: any one publisher)",
        )
    guard = SourceGuard(node.resolve_topic_name(topic), expected)  # as the graph names it
    guards = getattr(node, "_prr_guards", None)
    if guards is None:
        guards = node._prr_guards = []
        node.create_timer(
            1.0,
            lambda: [_refresh(node, g) for g in guards if g.matched > 0],
            clock=Clock(clock_type=ClockType.STEADY_TIME),
        )
    guards.append(guard)
    return guard


def _refresh(
    node: Node, guard: SourceGuard, matched: int | None = None, local: int | None = None
) -> None:
    """Names of the topic's publishers from the graph (and the matched count of a DDS
    event, or the count of publishers in the process); says when a stranger comes or
    goes."""
    before = guard.present
    if matched is not None:
        guard.matched_changed(matched)
    if local is not None:
        guard.local_changed(local)
    infos = node.get_publishers_info_by_topic(guard.topic)
    guard.graph([f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos])
    if guard.present != before:
        _say(node, guard)


def _matched(node: Node, guard: SourceGuard, info) -> None:
    _refresh(node, guard, info.current_count)


def _say(node: Node, guard: SourceGuard) -> None:
    if guard.present:
        node.get_logger().error(f"a stranger publishes: {guard.describe()}")
    else:
        node.get_logger().info(f"one publisher again on {guard.topic}: {guard.describe()}")


def _incompatible(node: Node, topic: str) -> None:
    said = getattr(node, "_prr_incompatible", None)
    if said is None:
        said = node._prr_incompatible = set()
    if topic not in said:
        said.add(topic)
        node.get_logger().warning(
            f"a publisher on {topic} offers QoS this graph does not match (it needs a "
            "liveliness lease, see prr_msgs_py.qos): its messages are not received"
        )


def strangers(node: Node) -> list[SourceGuard]:
    """The node's guarded topics on which a stranger publishes now."""
    return [g for g in getattr(node, "_prr_guards", []) if g.present]


def assert_while(node: Node, publishers: list, alive: Callable[[], bool]):
    """Assert the liveliness of ``publishers`` (made with ``asserted=True``) on a steady
    timer, at a fifth of the lease, whenever ``alive()`` says the node's awaited
    neighbours are alive. A node that waits on a gone neighbour so looks gone too, and
    the node waiting on it gives up in turn."""
    from prr_msgs_py.qos import LEASE

    def tick() -> None:
        if alive():
            for p in publishers:
                p.assert_liveliness()

    tick()
    return node.create_timer(LEASE / 5, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
