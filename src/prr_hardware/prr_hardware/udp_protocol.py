"""The binary UDP protocol between the ``hardware_bridge`` node and a real-time target.

Pure Python (struct, zlib, math; no rclpy, no numpy): the bridge, the ``udp_device``
stand-in and the tests share it. The byte layout is documented in ``docs/protocol.md``;
this docstring is the summary.

Two datagram types, each one UDP datagram, every field little-endian, no padding:

- ``STATE`` (target -> host, 228 bytes), once per sample: header, sequence number, sample
  counter, status flags, the target's sample time, then the 6 joint positions [rad],
  velocities [rad/s] and measured torques [N m] in ``prr_msgs_py.names.JOINT_NAMES``
  order (active joints, then elbows; the elbows' torque is 0, as on ``JOINT_STATES``),
  the force-torque sensor wrench ``(f_x, f_y, f_z [N], t_x, t_y, t_z [N m])`` in the
  sensor frame ``fts`` (the force the robot exerts on the contact partner), and a CRC-32.
- ``COMMAND`` (host -> target, 60 bytes), once per answered sample: header, sequence
  number, the sample counter the command answers, flags (``CMD_SAFE_STOP``), a reserved
  word (0), the 3 active-joint torques [N m] in ``ACTIVE_JOINT_NAMES`` order, a CRC-32.

Header (8 bytes): magic ``b"PRRB"``, version (1), message type (1 state, 2 command), total
length in bytes. Then ``sequence`` (uint64, +1 per datagram a sender sends, each direction
counted on its own) and ``sample`` (uint64, the target's sample counter since its start).
The CRC is ``zlib.crc32`` (IEEE 802.3, the one of Ethernet, PNG, gzip) of every byte
before it.

The parsers validate everything and raise :class:`ProtocolError` (a ``ValueError``) whose
``reason`` is one of :data:`REASONS`; they never return a corrupt value. A datagram they
accept re-encodes to exactly the same bytes (the encoding is canonical: reserved bits and
words must be zero, every float finite). The encoders validate their inputs the same way,
so nothing invalid is ever put on the wire.
"""

from __future__ import annotations

import dataclasses
import math
import struct
import zlib
from collections.abc import Iterable, Sequence

MAGIC = b"PRRB"
"""First 4 bytes of every datagram."""
VERSION = 1
"""Protocol version this module speaks; any other is rejected."""
TYPE_STATE = 1
"""Message type of a state datagram (target -> host)."""
TYPE_COMMAND = 2
"""Message type of a command datagram (host -> target)."""

N_JOINTS = 6
"""Joints in a state datagram (``JOINT_NAMES`` order)."""
N_ACTIVE = 3
"""Active joints in a command datagram (``ACTIVE_JOINT_NAMES`` order)."""

# state status flags (target -> host)
STATE_FTS_VALID = 1 << 0
"""The wrench field holds a force-torque sensor reading of this sample."""
STATE_TORQUE_OFF = 1 << 1
"""The target applied zero torque in the step before this sample (any reason)."""
STATE_SAFE_STOP = 1 << 2
"""The target is in the safe state because the host asked for it (``CMD_SAFE_STOP``)."""
STATE_COMMAND_TIMEOUT = 1 << 3
"""The target's own watchdog: no valid, fresh command; it applies zero torque."""
STATE_DEVICE_FAULT = 1 << 4
"""A fault inside the target (e.g. a drive); the values are still measurements."""
STATE_FLAGS = (
    STATE_FTS_VALID
    | STATE_TORQUE_OFF
    | STATE_SAFE_STOP
    | STATE_COMMAND_TIMEOUT
    | STATE_DEVICE_FAULT
)
"""Every defined state flag; any other bit set is rejected."""

# command flags (host -> target)
CMD_SAFE_STOP = 1 << 0
"""Go to (or stay in) the safe state: zero torque for the horizontal robot; tau ignored."""
CMD_FLAGS = CMD_SAFE_STOP
"""Every defined command flag; any other bit set is rejected."""

MAX_DATAGRAM = 1500
"""Receive buffer size that holds any datagram of this protocol with room to spare (bytes)."""

# ProtocolError reasons
SIZE = "size"
MAGIC_MISMATCH = "magic"
VERSION_MISMATCH = "version"
TYPE_MISMATCH = "type"
LENGTH_FIELD = "length"
CRC_MISMATCH = "crc"
FLAGS_UNKNOWN = "flags"
RESERVED_NONZERO = "reserved"
SAMPLE_TIME_INVALID = "sample_time"
NON_FINITE = "non_finite"
RANGE = "range"
REASONS: tuple[str, ...] = (
    SIZE,
    MAGIC_MISMATCH,
    VERSION_MISMATCH,
    TYPE_MISMATCH,
    LENGTH_FIELD,
    CRC_MISMATCH,
    FLAGS_UNKNOWN,
    RESERVED_NONZERO,
    SAMPLE_TIME_INVALID,
    NON_FINITE,
    RANGE,
)
"""Every reason a datagram (or an encoder input) is rejected for, in the order checked."""

_HEADER = struct.Struct("<4sBBHQQII")  # magic, version, type, length, seq, sample, word0, word1
_STATE_BODY = struct.Struct(f"<4sBBHQQII{4 * N_JOINTS}d")
_COMMAND_BODY = struct.Struct(f"<4sBBHQQII{N_ACTIVE}d")
_CRC = struct.Struct("<I")
HEADER_SIZE = _HEADER.size
"""Bytes of the common part: header, sequence, sample counter and two 32-bit words (32)."""
STATE_SIZE = _STATE_BODY.size + _CRC.size
"""Bytes of a state datagram (228)."""
COMMAND_SIZE = _COMMAND_BODY.size + _CRC.size
"""Bytes of a command datagram (60)."""
_SIZES = {TYPE_STATE: STATE_SIZE, TYPE_COMMAND: COMMAND_SIZE}
_U64 = 2**64 - 1
_U32 = 2**32 - 1
_STATE_FIELDS = ("q", "qd", "tau", "wrench")


class ProtocolError(ValueError):
    """A datagram (or encoder input) that violates the protocol.

    ``reason`` is one of :data:`REASONS` (for counting), ``detail`` says what exactly.
    """

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail

    def __reduce__(self):
        return type(self), (self.reason, self.detail)


@dataclasses.dataclass(frozen=True)
class StateDatagram:
    """One sample of the target (SI units, joint order ``JOINT_NAMES``).

    ``q`` [rad], ``qd`` [rad/s], ``tau`` [N m] (measured motor torque of the active joints,
    0 for the elbows), ``wrench`` = (f_x, f_y, f_z [N], t_x, t_y, t_z [N m]) in the sensor
    frame ``fts`` (meaningful only with ``STATE_FTS_VALID``), ``flags`` the ``STATE_*``
    bits, ``sample_time_ns`` the target's sample time [ns].
    """

    seq: int
    sample: int
    flags: int
    sample_time_ns: int
    q: tuple[float, ...]
    qd: tuple[float, ...]
    tau: tuple[float, ...]
    wrench: tuple[float, ...]

    @property
    def fts_valid(self) -> bool:
        """The wrench is a sensor reading of this sample."""
        return bool(self.flags & STATE_FTS_VALID)


@dataclasses.dataclass(frozen=True)
class CommandDatagram:
    """The host's answer to one sample: ``tau`` (3,) [N m] for the active joints.

    ``sample`` is the sample counter of the state the command was computed from;
    ``flags`` the ``CMD_*`` bits (``CMD_SAFE_STOP``: the target ignores ``tau``).
    """

    seq: int
    sample: int
    flags: int
    tau: tuple[float, ...]

    @property
    def safe_stop(self) -> bool:
        """The host asks for the safe state."""
        return bool(self.flags & CMD_SAFE_STOP)


# ---------------------------------------------------------------------- encoding
def _uint(value: int, bits_max: int, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ProtocolError(RANGE, f"{name} must be an int, got {type(value).__name__}")
    if not 0 <= value <= bits_max:
        raise ProtocolError(RANGE, f"{name} = {value} is outside [0, {bits_max}]")
    return value


def _floats(values: Iterable[float], n: int, name: str) -> list[float]:
    try:
        out = [float(v) for v in values]
    except (TypeError, ValueError) as exc:
        raise ProtocolError(RANGE, f"{name}: not {n} numbers ({exc})") from None
    if len(out) != n:
        raise ProtocolError(SIZE, f"{name}: expected {n} values, got {len(out)}")
    for i, v in enumerate(out):
        if not math.isfinite(v):
            raise ProtocolError(NON_FINITE, f"{name}[{i}] = {v} is not finite")
    return out


def _seal(body: bytes) -> bytes:
    return body + _CRC.pack(zlib.crc32(body))


def encode_state(
    seq: int,
    sample: int,
    q: Sequence[float],
    qd: Sequence[float],
    tau: Sequence[float],
    wrench: Sequence[float] = (0.0,) * 6,
    flags: int = STATE_FTS_VALID,
    sample_time_ns: int = 1_000_000,
) -> bytes:
    """The 228-byte state datagram of one sample (units and order as in :class:`StateDatagram`).

    Raises :class:`ProtocolError` for a value the protocol cannot carry (negative or too
    large counters, unknown flags, a zero sample time, NaN/Inf, wrong sizes).
    """
    _uint(seq, _U64, "seq")
    _uint(sample, _U64, "sample")
    if _uint(flags, _U32, "flags") & ~STATE_FLAGS:
        raise ProtocolError(FLAGS_UNKNOWN, f"flags 0x{flags:08x} has undefined bits")
    if _uint(sample_time_ns, _U32, "sample_time_ns") == 0:
        raise ProtocolError(SAMPLE_TIME_INVALID, "sample_time_ns must be > 0")
    values = (
        _floats(q, N_JOINTS, "q")
        + _floats(qd, N_JOINTS, "qd")
        + _floats(tau, N_JOINTS, "tau")
        + _floats(wrench, 6, "wrench")
    )
    body = _STATE_BODY.pack(
        MAGIC, VERSION, TYPE_STATE, STATE_SIZE, seq, sample, flags, sample_time_ns, *values
    )
    return _seal(body)


def encode_command(seq: int, sample: int, tau: Sequence[float], flags: int = 0) -> bytes:
    """The 60-byte command datagram answering ``sample`` with ``tau`` (3,) [N m].

    With ``flags = CMD_SAFE_STOP`` the target goes to its safe state and ignores ``tau``
    (send zeros). Raises :class:`ProtocolError` for a value the protocol cannot carry.
    """
    _uint(seq, _U64, "seq")
    _uint(sample, _U64, "sample")
    if _uint(flags, _U32, "flags") & ~CMD_FLAGS:
        raise ProtocolError(FLAGS_UNKNOWN, f"flags 0x{flags:08x} has undefined bits")
    values = _floats(tau, N_ACTIVE, "tau")
    body = _COMMAND_BODY.pack(
        MAGIC, VERSION, TYPE_COMMAND, COMMAND_SIZE, seq, sample, flags, 0, *values
    )
    return _seal(body)


def encode(msg: StateDatagram | CommandDatagram) -> bytes:
    """The datagram of a parsed message (``parse(encode(m)) == m``)."""
    if isinstance(msg, StateDatagram):
        return encode_state(
            msg.seq, msg.sample, msg.q, msg.qd, msg.tau, msg.wrench, msg.flags, msg.sample_time_ns
        )
    if isinstance(msg, CommandDatagram):
        return encode_command(msg.seq, msg.sample, msg.tau, msg.flags)
    raise TypeError(f"not a datagram: {type(msg).__name__}")


def with_crc(body_and_old_crc: bytes | bytearray) -> bytes:
    """The same bytes with the last 4 replaced by the CRC of the rest (tests, tools)."""
    b = bytes(body_and_old_crc)
    return _seal(b[:-4])


# ---------------------------------------------------------------------- parsing
def _check_frame(data: bytes, expected_type: int | None) -> tuple[memoryview, int]:
    """Size, magic, version, type, length field and CRC; returns the view and the type."""
    if not isinstance(data, bytes | bytearray | memoryview):
        raise ProtocolError(SIZE, f"expected bytes, got {type(data).__name__}")
    view = memoryview(data).cast("B") if isinstance(data, memoryview) else memoryview(data)
    n = len(view)
    if n < HEADER_SIZE + _CRC.size:
        raise ProtocolError(SIZE, f"{n} bytes is shorter than the {HEADER_SIZE + 4}-byte minimum")
    magic, version, mtype, length = struct.unpack_from("<4sBBH", view)
    if magic != MAGIC:
        raise ProtocolError(MAGIC_MISMATCH, f"magic {magic!r}, expected {MAGIC!r}")
    if version != VERSION:
        raise ProtocolError(VERSION_MISMATCH, f"version {version}, this side speaks {VERSION}")
    size = _SIZES.get(mtype)
    if size is None:
        raise ProtocolError(TYPE_MISMATCH, f"unknown message type {mtype}")
    if expected_type is not None and mtype != expected_type:
        raise ProtocolError(TYPE_MISMATCH, f"message type {mtype}, expected {expected_type}")
    if n != size:
        raise ProtocolError(SIZE, f"{n} bytes, a type-{mtype} datagram has {size}")
    if length != size:
        raise ProtocolError(LENGTH_FIELD, f"length field {length}, datagram has {size} bytes")
    (crc,) = _CRC.unpack_from(view, size - 4)
    actual = zlib.crc32(view[: size - 4])
    if crc != actual:
        raise ProtocolError(CRC_MISMATCH, f"CRC 0x{crc:08x}, computed 0x{actual:08x}")
    return view, mtype


def _finite(values: tuple[float, ...], names: tuple[str, ...], width: int) -> None:
    if all(map(math.isfinite, values)):
        return
    i = next(i for i, v in enumerate(values) if not math.isfinite(v))
    raise ProtocolError(NON_FINITE, f"{names[i // width]}[{i % width}] = {values[i]} is not finite")


def _state(view: memoryview) -> StateDatagram:
    _, _, _, _, seq, sample, flags, dt_ns, *values = _STATE_BODY.unpack_from(view)
    if flags & ~STATE_FLAGS:
        raise ProtocolError(FLAGS_UNKNOWN, f"state flags 0x{flags:08x} has undefined bits")
    if dt_ns == 0:
        raise ProtocolError(SAMPLE_TIME_INVALID, "sample_time_ns is 0")
    vals = tuple(values)
    _finite(vals, _STATE_FIELDS, N_JOINTS)
    return StateDatagram(seq, sample, flags, dt_ns, vals[0:6], vals[6:12], vals[12:18], vals[18:24])


def _command(view: memoryview) -> CommandDatagram:
    _, _, _, _, seq, sample, flags, reserved, *values = _COMMAND_BODY.unpack_from(view)
    if flags & ~CMD_FLAGS:
        raise ProtocolError(FLAGS_UNKNOWN, f"command flags 0x{flags:08x} has undefined bits")
    if reserved != 0:
        raise ProtocolError(RESERVED_NONZERO, f"reserved word 0x{reserved:08x} is not 0")
    vals = tuple(values)
    _finite(vals, ("tau",), N_ACTIVE)
    return CommandDatagram(seq, sample, flags, vals)


def parse_state(data: bytes) -> StateDatagram:
    """Validate and decode a state datagram; :class:`ProtocolError` if it is anything else."""
    view, _ = _check_frame(data, TYPE_STATE)
    return _state(view)


def parse_command(data: bytes) -> CommandDatagram:
    """Validate and decode a command datagram; :class:`ProtocolError` if it is anything else."""
    view, _ = _check_frame(data, TYPE_COMMAND)
    return _command(view)


def parse(data: bytes) -> StateDatagram | CommandDatagram:
    """Validate and decode a datagram of either type."""
    view, mtype = _check_frame(data, None)
    return _state(view) if mtype == TYPE_STATE else _command(view)


NEW = "new"
"""A sequence number after the last one (gaps allowed)."""
DUPLICATE = "duplicate"
"""The last sequence number again."""
OLD = "old"
"""A sequence number before the last one."""


class SequenceTracker:
    """Sequence numbers of one direction: duplicates and older ones out, gaps counted."""

    def __init__(self) -> None:
        self.last: int | None = None
        self.accepted = 0
        self.duplicates = 0
        self.old = 0
        self.gaps = 0  # number of jumps
        self.lost = 0  # datagrams missing in those jumps

    def check(self, seq: int) -> str:
        """``NEW`` (accepted, the tracker moves on), ``DUPLICATE`` or ``OLD``."""
        last = self.last
        if last is not None:
            if seq == last:
                self.duplicates += 1
                return DUPLICATE
            if seq < last:
                self.old += 1
                return OLD
            if seq > last + 1:
                self.gaps += 1
                self.lost += seq - last - 1
        self.last = seq
        self.accepted += 1
        return NEW
