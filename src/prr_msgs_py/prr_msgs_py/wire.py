"""Serialized (CDR) fast paths for the graph's fixed-layout messages.

On the lockstep critical path rclpy's Python<->C message conversion costs more than the
algorithms: deserializing a message into Python objects, and building and converting one for
publishing (``bench/cores.py`` measures both). Every hot message of the graph has a fixed layout (fixed
names, frame and array sizes), so its serialized bytes differ from sample to sample only in the
stamp and the float64 values. A :class:`Layout` holds those bytes, serialized once by rclpy
from a message that ``convert`` built, with every float64 located:

- ``encode`` patches the stamp and the values into a copy and returns bytes, which
  ``Publisher.publish`` sends as they are (``publish_raw``);
- ``message`` (``view``) checks that received bytes (``raw=True`` subscriptions) equal the
  template everywhere except stamp, values and alignment padding (so names, frame, sizes and
  encapsulation), and returns a light object with the message's attributes; the ``convert``
  functions read it as they read a message, so validation and errors are the same code.

A message type whose layouts differ in a few integer fields (the set-point's mode, the
classification's class and chain) has one layout per value (:class:`Variants`). Anything
else (another layout, a differently padded writer) falls back to
``rclpy.serialization.deserialize_message`` and the same ``convert`` function: the fast path
changes speed, never a result. ``test/prr_msgs_py/test_wire.py`` holds encode to
``serialize_message`` byte for byte and decode to ``convert``.
"""

from __future__ import annotations

import math
import struct
from array import array
from types import SimpleNamespace

import numpy as np
from numpy.typing import ArrayLike
from rclpy.serialization import deserialize_message, serialize_message

from prr_msgs_py import convert, topics
from prr_msgs_py.names import CONTROLLER_MODES, FRAME_PLATFORM_ALIGNED, FRAME_WORLD
from prr_msgs_py.stamps import NS_PER_S, split_ns

_STAMP = struct.Struct("<iI")
_SENTINEL_SEC, _SENTINEL_NSEC = 0x5A17C0DE, 0x3B9AC9FF - 0x1234


def _sentinel(i: int) -> float:
    """A float64 whose 8 bytes are unlikely anywhere else in a serialized message."""
    return struct.unpack("<d", struct.pack("<Q", 0x7FE5A5A500000000 | (i * 2654435761 % 2**32)))[0]


_PRIMITIVE_SIZES = {
    **dict.fromkeys(("boolean", "octet", "byte", "char", "int8", "uint8"), 1),
    **dict.fromkeys(("int16", "uint16"), 2),
    **dict.fromkeys(("int32", "uint32", "float"), 4),
    **dict.fromkeys(("int64", "uint64", "double"), 8),
}


def _cdr_padding(msg) -> tuple[int, list[tuple[int, int]]]:
    """End offset and alignment gaps of ``msg`` in little-endian CDR (XCDR1) as ROS 2 writes it.

    Offsets count from the start of the bytes, alignment from the end of the 4-byte
    encapsulation header.
    """
    gaps: list[tuple[int, int]] = []
    pos = 4

    def align(n: int) -> None:
        nonlocal pos
        pad = -(pos - 4) % n
        if pad:
            gaps.append((pos, pos + pad))
            pos += pad

    def element(kind: str, value) -> None:
        nonlocal pos
        if kind in _PRIMITIVE_SIZES:
            size = _PRIMITIVE_SIZES[kind]
            align(size)
            pos += size
        elif kind == "string" or kind.startswith("string<"):
            align(4)
            pos += 4 + len(value.encode()) + 1
        else:
            message(value)

    def message(m) -> None:
        nonlocal pos
        for field, kind in m.get_fields_and_field_types().items():
            value = getattr(m, field)
            if kind.startswith("sequence<"):
                align(4)
                pos += 4  # the element count
                inner = kind[len("sequence<") :].rstrip(">").split(",")[0]
                for item in value:
                    element(inner, item)
            elif kind.endswith("]"):
                inner = kind[: kind.index("[")]
                for item in value:
                    element(inner, item)
            else:
                element(kind, value)

    message(msg)
    return pos, gaps


_PLANS: dict[type, list[tuple]] = {}


def _plan(cls: type) -> list[tuple]:
    """Per field of a message class: (name, sequence?, primitive size or 0, kind)."""
    plan = _PLANS.get(cls)
    if plan is None:
        plan = []
        for field, kind in cls.get_fields_and_field_types().items():
            seq = kind.startswith("sequence<")
            if seq:
                inner = kind[len("sequence<") :].rstrip(">").split(",")[0]
            elif kind.endswith("]"):
                inner = kind[: kind.index("[")]
            else:
                inner = kind
            many = seq or kind.endswith("]")
            size = _PRIMITIVE_SIZES.get(inner, 0)
            text = inner == "string" or inner.startswith("string<")
            plan.append((field, seq, many, size, text))
        _PLANS[cls] = plan
    return plan


def cdr_end(msg, pos: int = 4) -> int:
    """End offset of ``msg`` in little-endian CDR (XCDR1) after a 4-byte header: the same
    as ``_cdr_padding(msg)[0]``, with the field walk cached per message class."""
    for field, seq, many, size, text in _plan(type(msg)):
        value = getattr(msg, field)
        if seq:
            pos += -(pos - 4) % 4 + 4
        items = value if many else (value,)
        if size:
            if len(items):
                pos += -(pos - 4) % size + size * len(items)
        elif text:
            for item in items:
                pos += -(pos - 4) % 4 + 5 + len(item.encode())
        else:
            for item in items:
                pos = cdr_end(item, pos)
    return pos


def serialize(msg) -> bytes:
    """``msg`` in CDR exactly as DDS sends it (rclpy's ``serialize_message`` can leave spare
    bytes at the end, which rosbags refuses)."""
    return serialize_message(msg)[: cdr_end(msg)]


class Layout:
    """The serialized form of one message shape, with its stamp and float64 slots located.

    ``msg`` is a message of the shape (its strings, sequence sizes and non-float fields are the
    template); it must start with a ``std_msgs/Header``. Slots are numbered in serialization
    order: every ``double`` field and every element of a ``double`` sequence or array.
    """

    def __init__(self, msg) -> None:
        self.msg_type = type(msg)
        leaves: list[tuple[object, str, int]] = []  # (object, attribute, n values; -1: scalar)
        self.view_root = self._walk(msg, leaves)
        probe = deserialize_message(serialize_message(msg), self.msg_type)
        values = [_sentinel(i) for i in range(sum(1 if n < 0 else n for _, _, n in leaves))]
        self._set_values(probe, values)
        probe.header.stamp.sec, probe.header.stamp.nanosec = _SENTINEL_SEC, _SENTINEL_NSEC
        data = serialize_message(probe)
        self.stamp_offset = data.find(_STAMP.pack(_SENTINEL_SEC, _SENTINEL_NSEC))
        offsets = [data.find(struct.pack("<d", v)) for v in values]
        if self.stamp_offset < 0 or min(offsets, default=0) < 0:
            raise ValueError(f"cannot locate the fields of {self.msg_type.__name__}")
        if any((o - 4) % 8 for o in offsets) or offsets != sorted(offsets):
            raise ValueError(f"unexpected float64 alignment in {self.msg_type.__name__}")
        # serialize_message() may reserve bytes beyond the data; DDS sends (and rosbags
        # reads) the data alone, so the template is cut to the CDR end of the message
        end, padding = _cdr_padding(msg)
        template = serialize_message(msg)
        if len(template) != len(data) or end > len(data) or max(offsets) + 8 > end:
            raise ValueError(f"{self.msg_type.__name__}: the layout depends on the values")
        self.size = end
        self.template = template[:end]
        self.count = len(offsets)  # float64 slots
        self._start = offsets[0] if offsets else 4
        fmt, at = "<", self._start
        for o in offsets:  # the slots in place, the bytes between them skipped
            fmt += f"{o - at}xd" if o > at else "d"
            at = o + 8
        self._slots = struct.Struct(fmt)  # to read: the bytes between slots skipped
        self._runs = []  # to write: (offset, struct, first slot, end slot) of each run
        i = 0
        while i < len(offsets):
            j = i + 1
            while j < len(offsets) and offsets[j] == offsets[j - 1] + 8:
                j += 1
            self._runs.append((offsets[i], struct.Struct(f"<{j - i}d"), i, j))
            i = j
        variable = np.zeros(self.size, dtype=bool)
        for a, b in padding:  # alignment bytes are not initialised by the serializer
            variable[a:b] = True
        variable[self.stamp_offset : self.stamp_offset + 8] = True
        for o in offsets:
            variable[o : o + 8] = True
        step = np.diff(np.concatenate(([0], (~variable).astype(np.int8), [0])))
        self._fixed = [
            (int(a), int(b), self.template[a:b])
            for a, b in zip(np.flatnonzero(step == 1), np.flatnonzero(step == -1), strict=True)
        ]
        self._leaves = leaves
        self._stamp = self.view_root.header.stamp
        self.fast = 0
        self.slow = 0

    def _walk(self, msg, leaves: list) -> SimpleNamespace:
        """A namespace tree mirroring ``msg``; float64 fields are registered in ``leaves``."""
        node = SimpleNamespace()
        for field, kind in msg.get_fields_and_field_types().items():
            value = getattr(msg, field)
            if kind == "double":
                leaves.append((node, field, -1))
                setattr(node, field, value)
            elif kind.startswith("sequence<double") or kind.startswith("double["):
                leaves.append((node, field, len(value)))
                setattr(node, field, np.asarray(value, dtype=np.float64))
            elif kind.startswith("sequence<") and "/" in kind:
                setattr(node, field, [self._walk(item, leaves) for item in value])
            elif "/" in kind:
                setattr(node, field, self._walk(value, leaves))
            else:
                setattr(node, field, list(value) if kind.startswith("sequence<") else value)
        return node

    @staticmethod
    def _set_values(msg, values: list[float]) -> None:
        """Write ``values`` in slot order into the float64 fields of the real message ``msg``."""
        it = iter(values)

        def fill(m) -> None:
            for field, kind in m.get_fields_and_field_types().items():
                value = getattr(m, field)
                if kind == "double":
                    setattr(m, field, next(it))
                elif kind.startswith("sequence<double") or kind.startswith("double["):
                    setattr(m, field, array("d", [next(it) for _ in range(len(value))]))
                elif kind.startswith("sequence<") and "/" in kind:
                    for item in value:
                        fill(item)
                elif "/" in kind:
                    fill(value)

        fill(msg)

    def encode(self, stamp_ns: int, values: ArrayLike) -> bytes:
        """The template with ``stamp_ns`` [ns] and the slot ``values`` (already validated)."""
        if len(values) != self.count:
            raise ValueError(f"{self.msg_type.__name__}: {self.count} values, got {len(values)}")
        buf = bytearray(self.template)
        for at, run, i, j in self._runs:
            run.pack_into(buf, at, *values[i:j])
        _STAMP.pack_into(buf, self.stamp_offset, *split_ns(stamp_ns))
        return bytes(buf)

    def message(self, data):
        """The message in ``data`` (serialized bytes from a ``raw=True`` subscription).

        Bytes of this layout come back as :meth:`view` (counted in ``fast``); anything else is
        deserialized by rclpy (``slow``); a message object is passed through. Raises
        ``convert.MessageError`` for bytes that do not deserialize.
        """
        if not isinstance(data, bytes):
            return data
        view = self.view(data)
        if view is not None:
            self.fast += 1
            return view
        self.slow += 1
        try:
            return deserialize_message(data, self.msg_type)
        except Exception as exc:  # rclpy raises several types for undecodable bytes
            raise convert.MessageError(
                "serialized message", f"not a {self.msg_type.__name__} ({exc})"
            ) from None

    def view(self, data: bytes) -> SimpleNamespace | None:
        """The message of ``data`` as attributes, or None if its layout is not this one.

        The view is reused by the next call; read it before decoding again (one thread per
        layout: each node decodes in its executor's thread). ``encode`` is thread-safe.
        """
        vals = self._values(data)
        if vals is None:
            return None
        scalars = vals.tolist()
        i = 0
        for obj, attr, n in self._leaves:
            if n < 0:
                setattr(obj, attr, scalars[i])
                i += 1
            elif n:
                setattr(obj, attr, vals[i : i + n])
                i += n
        self._stamp.sec, self._stamp.nanosec = _STAMP.unpack_from(data, self.stamp_offset)
        return self.view_root

    def _matches(self, data: bytes) -> bool:
        """Are ``data`` bytes of this layout (its size and fixed bytes)?"""
        if not self.size <= len(data) <= self.size + 8:  # + what serialize_message reserves
            return False
        for a, b, fixed in self._fixed:
            if data[a:b] != fixed:
                return False
        return True

    def _values(self, data: bytes) -> np.ndarray | None:
        """The slot values of ``data`` in slot order, or None if its layout is not this one."""
        if not self._matches(data):
            return None
        return np.array(self._slots.unpack_from(data, self._start))

    def slots(self, data: bytes, count: bool = True) -> tuple[int, int, list[float]] | None:
        """``(sec, nanosec, slot values as floats)`` of bytes of this layout (counted in
        ``fast`` with ``count``), or None: what :meth:`view` holds, without filling the
        view."""
        if not self._matches(data):
            return None
        self.fast += count
        sec, nanosec = _STAMP.unpack_from(data, self.stamp_offset)
        return sec, nanosec, list(self._slots.unpack_from(data, self._start))


class Variants:
    """The layouts of one message type that differ in a few integer fields (an enumerated
    mode, a class): one :class:`Layout` per key, ``message`` as :meth:`Layout.message`."""

    def __init__(self, layouts: dict) -> None:
        self.layouts = layouts
        self._order = list(layouts.values())
        self.msg_type = self._order[0].msg_type
        if len({layout.size for layout in self._order}) != 1:
            raise ValueError(f"the variants of {self.msg_type.__name__} differ in size")

    def __getitem__(self, key) -> Layout:
        return self.layouts[key]

    @property
    def fast(self) -> int:
        return sum(layout.fast for layout in self._order)

    @property
    def slow(self) -> int:
        return self._order[0].slow

    @property
    def size(self) -> int:
        """The serialized size, the same in every variant."""
        return self._order[0].size

    def slots(self, data) -> tuple | None:
        """``(key, layout, stamp_ns, slot values as floats)`` of bytes of one of the variants
        with a valid stamp (nanosec < 1e9), or None; not counted (the caller counts what it
        accepts in ``layout.fast``)."""
        if type(data) is not bytes:
            return None
        for key, layout in self.layouts.items():
            got = layout.slots(data, count=False)
            if got is not None:
                sec, nanosec, values = got
                return (
                    None if nanosec >= NS_PER_S else (key, layout, sec * NS_PER_S + nanosec, values)
                )
        return None

    def view(self, data: bytes) -> SimpleNamespace | None:
        """The view of the variant ``data`` has, or None (as :meth:`Layout.view`)."""
        for layout in self._order:
            view = layout.view(data)
            if view is not None:
                return view
        return None

    def message(self, data):
        """The message in ``data``: the view of the layout it has, else rclpy's message."""
        if not isinstance(data, bytes):
            return data
        for layout in self._order:
            view = layout.view(data)
            if view is not None:
                layout.fast += 1
                return view
        return self._order[0].message(data)  # no layout matches: rclpy, counted as slow


_Z3 = np.zeros(3)
_Z6 = np.zeros(6)

JOINT_STATE = Layout(convert.joint_state_to_msg(0, _Z6, _Z6, _Z6))
TORQUE_COMMAND = Layout(convert.torque_command_to_msg(0, _Z3))
POSE = Layout(convert.pose_to_msg(0, _Z3))
TWIST = Layout(convert.twist_to_msg(0, _Z3))
WRENCH = Layout(convert.wrench_to_msg(0, _Z3))
WRENCH6 = Layout(convert.wrench6_to_msg(0, _Z6))
ESTIMATE = Layout(convert.estimate_to_msg(0, _Z3, _Z3, _Z3, _Z3, _Z3, (0.0,) * 6))
SETPOINT = Variants(
    {
        mode: Layout(convert.setpoint_to_msg(0, _Z3, _Z3, _Z3, (mode, _Z3, _Z3)))
        for mode in CONTROLLER_MODES
    }
)
"""``prr_msgs/ImpedanceSetpoint`` by controller mode."""
CLASSIFICATION = Variants(
    {
        (clamping, chain): Layout(
            convert.classification_to_msg(0, clamping, 0.0, chain, _Z3, _Z3, _Z3, _Z3)
        )
        for clamping, chain in ((False, 0), (True, 0), (True, 1), (True, 2))
    }
)
"""``prr_msgs/Classification`` by (clamping, chain 0-2); a collision's chain is not sent."""


def joint_state_to_raw(stamp_ns: int, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> bytes:
    """``convert.joint_state_to_msg`` serialized: q [rad], qd [rad/s], tau [N m], (6,) each."""
    names = convert.JOINT_NAMES
    values = (
        convert._vector(q, 6, "q", names)
        + convert._vector(qd, 6, "qd", names)
        + convert._vector(tau, 6, "tau", names)
    )
    return JOINT_STATE.encode(stamp_ns, values)


def torque_command_to_raw(stamp_ns: int, tau_a: ArrayLike) -> bytes:
    """``convert.torque_command_to_msg`` serialized: tau_a [N m], (3,)."""
    return TORQUE_COMMAND.encode(
        stamp_ns, convert._vector(tau_a, 3, "tau_a", convert.ACTIVE_JOINT_NAMES)
    )


def pose_to_raw(stamp_ns: int, x: ArrayLike) -> bytes:
    """``convert.pose_to_msg`` (world frame) serialized: x = (x [m], y [m], yaw [rad])."""
    return POSE.encode(stamp_ns, convert.planar_pose_values(*convert._vector(x, 3, "x")))


def twist_to_raw(stamp_ns: int, xd: ArrayLike) -> bytes:
    """``convert.twist_to_msg`` (world frame) serialized: xd = (v_x, v_y [m/s], w_z [rad/s])."""
    return TWIST.encode(stamp_ns, convert.planar_twist_values(*convert._vector(xd, 3, "xd")))


def wrench_to_raw(stamp_ns: int, F: ArrayLike) -> bytes:
    """``convert.wrench_to_msg`` (platform_aligned) serialized: F = (f_x, f_y [N], m_z [N m])."""
    return WRENCH.encode(stamp_ns, convert.planar_wrench_values(*convert._vector(F, 3, "F")))


def wrench6_to_raw(stamp_ns: int, w: ArrayLike) -> bytes:
    """``convert.wrench6_to_msg`` (fts frame) serialized: w = (f [N], t [N m]), (6,)."""
    return WRENCH6.encode(stamp_ns, convert._vector(w, 6, "w"))


def estimate_to_raw(
    stamp_ns: int,
    x: ArrayLike,
    xd: ArrayLike,
    F: ArrayLike,
    F_fast: ArrayLike,
    tau_fast: ArrayLike,
    qd: ArrayLike,
) -> bytes:
    """``convert.estimate_to_msg`` serialized (units and frames at ``convert.EstimateData``)."""
    return ESTIMATE.encode(stamp_ns, convert.estimate_values(x, xd, F, F_fast, tau_fast, qd))


def setpoint_to_raw(stamp_ns: int, x: ArrayLike, xd: ArrayLike, xdd: ArrayLike, impedance) -> bytes:
    """``convert.setpoint_to_msg`` serialized (units there)."""
    mode, values = convert.setpoint_values(x, xd, xdd, impedance)
    return SETPOINT[mode].encode(stamp_ns, values)


def classification_to_raw(
    stamp_ns: int,
    clamping: bool,
    p_clamping: float,
    chain: int,
    p_chain: ArrayLike,
    d: ArrayLike,
    d_base: ArrayLike,
    d_elbow: ArrayLike,
) -> bytes:
    """``convert.classification_to_msg`` serialized (arguments there; ``chain`` 0-2)."""
    values = convert.classification_values(p_clamping, p_chain, d, d_base, d_elbow)
    if isinstance(chain, bool) or chain not in (0, 1, 2):
        raise convert.MessageError("chain", f"chain must be 0, 1 or 2, got {chain!r}")
    key = (True, int(chain)) if clamping else (False, 0)
    return CLASSIFICATION[key].encode(stamp_ns, values)


def reader(layout: Layout, from_msg, **kwargs):
    """``data -> from_msg(layout.message(data), **kwargs)``: a ``convert`` decoder of bytes."""

    def read(data):
        return from_msg(layout.message(data), **kwargs)

    return read


ESTIMATES = {
    "pose": (topics.EST_PLATFORM_POSE, reader(POSE, convert.pose_from_msg, frame_id=FRAME_WORLD)),
    "twist": (
        topics.EST_PLATFORM_TWIST,
        reader(TWIST, convert.twist_from_msg, frame_id=FRAME_WORLD),
    ),
    "wrench": (
        topics.EST_EXTERNAL_WRENCH,
        reader(WRENCH, convert.wrench_from_msg, frame_id=FRAME_PLATFORM_ALIGNED),
    ),
    "wrench_fast": (
        topics.EST_DETECTION_WRENCH,
        reader(WRENCH, convert.wrench_from_msg, frame_id=FRAME_PLATFORM_ALIGNED),
    ),
    "tau_fast": (
        topics.EST_DETECTION_JOINT_TORQUE,
        reader(TORQUE_COMMAND, convert.torque_command_from_msg),
    ),
}
"""The observer's outputs by kind: (topic, bytes -> (stamp_ns, value)) with their frames."""


def read_setpoint(data) -> tuple | None:
    """Bytes of ``prr_msgs/ImpedanceSetpoint`` in ``FRAME_WORLD`` with finite numbers ->
    ``(stamp_ns, x, xd, xdd, (mode, stiffness, damping_ratio))`` as
    ``convert.setpoint_from_msg`` gives them, from the slots of the mode's layout; None for
    anything else (read that with ``SETPOINT.message`` and ``convert.setpoint_from_msg``,
    which say what is wrong)."""
    got = SETPOINT.slots(data)
    if got is None or not all(map(math.isfinite, got[3])):
        return None
    mode, layout, stamp_ns, v = got
    layout.fast += 1
    x, xd, xdd, k, zeta = (np.array(v[i : i + 3]) for i in range(0, 15, 3))
    return stamp_ns, x, xd, xdd, (mode, k, zeta)


def read_classification(data) -> tuple | None:
    """Bytes of ``prr_msgs/Classification`` -> ``(stamp_ns, clamping, p_clamping, chain 0-2,
    p_chain)`` as ``convert.classification_from_msg`` gives them, from the slots of the
    class's layout; None for anything else (read that with ``CLASSIFICATION.message`` and
    ``convert.classification_from_msg``, which say what is wrong)."""
    got = CLASSIFICATION.slots(data)
    if got is None:
        return None
    (clamping, chain), layout, stamp_ns, v = got
    p = v[0:4]
    if not all(math.isfinite(a) and 0.0 <= a <= 1.0 for a in p):
        return None
    layout.fast += 1
    index = chain if clamping else int(np.argmax(p[1:]))
    return stamp_ns, clamping, p[0], index, (p[1], p[2], p[3])


_read_estimate_msg = reader(ESTIMATE, convert.estimate_from_msg)
_last_estimate: list = [None, None]  # the bytes last read and their EstimateData


def read_estimate(data) -> convert.EstimateData:
    """Bytes (or a message) of ``prr_msgs/Estimate`` -> ``convert.EstimateData``.

    Bytes of the layout with finite numbers go from their slots to
    ``convert.estimate_from_values`` (its checks and numbers, without a view); anything
    else through ``convert.estimate_from_msg`` and its errors. The same bytes object read
    again (the classifier's and the planner's copy of one intra-process delivery) is not
    decoded again; every call gets arrays of its own.
    """
    if type(data) is bytes:
        last, est = _last_estimate
        if data is not last:
            est = None
            slots = ESTIMATE.slots(data, count=False)
            if slots is not None and slots[1] < NS_PER_S and all(map(math.isfinite, slots[2])):
                ESTIMATE.fast += 1
                sec, nanosec, values = slots
                est = convert.estimate_from_values(sec * NS_PER_S + nanosec, values)
                _last_estimate[:] = data, est
        if est is not None:
            return convert.EstimateData(
                est.stamp_ns,
                est.x.copy(),
                est.xd.copy(),
                est.F.copy(),
                est.F_fast.copy(),
                est.tau_fast.copy(),
                est.qd.copy(),
            )
    return _read_estimate_msg(data)
