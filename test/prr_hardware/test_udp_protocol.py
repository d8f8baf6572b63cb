"""The UDP datagrams: layout, round trips, and every reject reason."""

import math
import struct
import zlib

import pytest

from prr_hardware import udp_protocol as p

Q = (0.1, -0.2, 0.3, 2.1, 2.2, -2.3)
QD = (1e-3, -2e-3, 0.0, -0.0, 5.0, -5.0)
TAU = (1.5, -2.5, 3.5, 0.0, 0.0, 0.0)
W = (10.0, -20.0, 0.0, 0.0, 0.0, 0.25)


def state(**kw) -> bytes:
    args = dict(seq=7, sample=42, q=Q, qd=QD, tau=TAU, wrench=W, flags=p.STATE_FTS_VALID)
    args.update(kw)
    return p.encode_state(**args)


def command(**kw) -> bytes:
    args = dict(seq=3, sample=42, tau=(1.0, -2.0, 3.0), flags=0)
    args.update(kw)
    return p.encode_command(**args)


def test_sizes_and_layout_match_the_documented_table():
    b = state()
    assert len(b) == p.STATE_SIZE == 228 and p.HEADER_SIZE == 32
    assert b[0:4] == b"PRRB" and b[4] == 1 and b[5] == p.TYPE_STATE
    assert struct.unpack_from("<H", b, 6)[0] == 228
    assert struct.unpack_from("<QQII", b, 8) == (7, 42, p.STATE_FTS_VALID, 1_000_000)
    assert struct.unpack_from("<6d", b, 32) == Q
    assert struct.unpack_from("<6d", b, 80) == QD
    assert struct.unpack_from("<6d", b, 128) == TAU
    assert struct.unpack_from("<6d", b, 176) == W
    assert struct.unpack_from("<I", b, 224)[0] == zlib.crc32(b[:224])
    c = command()
    assert len(c) == p.COMMAND_SIZE == 60
    assert c[0:4] == b"PRRB" and c[4] == 1 and c[5] == p.TYPE_COMMAND
    assert struct.unpack_from("<HQQII3d", c, 6) == (60, 3, 42, 0, 0, 1.0, -2.0, 3.0)
    assert struct.unpack_from("<I", c, 56)[0] == zlib.crc32(c[:56])


def test_round_trip_is_bit_exact():
    b = state()
    m = p.parse_state(b)
    assert (m.seq, m.sample, m.flags, m.sample_time_ns) == (7, 42, p.STATE_FTS_VALID, 1_000_000)
    assert (m.q, m.qd, m.tau, m.wrench) == (Q, QD, TAU, W) and m.fts_valid
    assert math.copysign(1.0, m.qd[3]) == -1.0  # -0.0 survives
    assert p.encode(m) == b and p.parse(b) == m
    c = command(flags=p.CMD_SAFE_STOP, tau=(0.0, 0.0, 0.0))
    mc = p.parse_command(c)
    assert mc.safe_stop and mc.sample == 42 and p.encode(mc) == c and p.parse(c) == mc
    big = state(seq=2**64 - 1, sample=2**64 - 1, flags=p.STATE_FLAGS, sample_time_ns=2**32 - 1)
    assert p.encode(p.parse_state(big)) == big


def reason(data, parser=p.parse_state) -> str:
    with pytest.raises(p.ProtocolError) as e:
        parser(data)
    assert e.value.reason in p.REASONS
    return e.value.reason


def patched(b: bytes, offset: int, fmt: str, *values, crc: bool = True) -> bytes:
    buf = bytearray(b)
    struct.pack_into(fmt, buf, offset, *values)
    return p.with_crc(buf) if crc else bytes(buf)


def test_each_reject_reason():
    b, c = state(), command()
    assert reason(b"") == p.SIZE
    assert reason(b[:35]) == p.SIZE
    assert reason(b[:-1]) == p.SIZE and reason(b + b"\0") == p.SIZE
    assert reason(bytearray(b"x") * 228) == p.MAGIC_MISMATCH
    assert reason(patched(b, 0, "4s", b"PRRA")) == p.MAGIC_MISMATCH
    assert reason(patched(b, 4, "B", 2)) == p.VERSION_MISMATCH
    assert reason(patched(b, 4, "B", 0)) == p.VERSION_MISMATCH
    assert reason(patched(b, 5, "B", 9)) == p.TYPE_MISMATCH
    assert reason(c) == p.TYPE_MISMATCH  # a command where a state is expected
    assert reason(b, p.parse_command) == p.TYPE_MISMATCH
    assert reason(patched(b, 6, "H", 227)) == p.LENGTH_FIELD
    assert reason(patched(b, 8, "Q", 8, crc=False)) == p.CRC_MISMATCH
    assert reason(patched(b, 224, "I", 0, crc=False)) == p.CRC_MISMATCH
    assert reason(patched(b, 24, "I", 1 << 7)) == p.FLAGS_UNKNOWN
    assert reason(patched(b, 28, "I", 0)) == p.SAMPLE_TIME_INVALID
    assert reason(patched(c, 24, "I", 2), p.parse_command) == p.FLAGS_UNKNOWN
    assert reason(patched(c, 28, "I", 1), p.parse_command) == p.RESERVED_NONZERO
    for bad in (math.nan, math.inf, -math.inf):
        for off in (32, 80, 128 + 40, 176, 216):
            assert reason(patched(b, off, "d", bad)) == p.NON_FINITE
        assert reason(patched(c, 48, "d", bad), p.parse_command) == p.NON_FINITE
    signalling_nan = struct.pack("<Q", 0x7FF0000000000001)
    buf = bytearray(b)
    buf[40:48] = signalling_nan
    assert reason(p.with_crc(buf)) == p.NON_FINITE
    assert reason("not bytes") == p.SIZE


def test_error_names_the_field_and_pickles():
    import pickle

    with pytest.raises(p.ProtocolError, match=r"qd\[2\]"):
        p.parse_state(patched(state(), 80 + 16, "d", math.nan))
    err = pickle.loads(pickle.dumps(p.ProtocolError(p.CRC_MISMATCH, "x")))
    assert err.reason == p.CRC_MISMATCH and isinstance(err, ValueError)


def test_encoders_refuse_what_the_protocol_cannot_carry():
    with pytest.raises(p.ProtocolError, match="non_finite"):
        state(q=(math.nan,) + Q[1:])
    with pytest.raises(p.ProtocolError, match="size"):
        state(q=Q[:5])
    with pytest.raises(p.ProtocolError, match="range"):
        state(seq=-1)
    with pytest.raises(p.ProtocolError, match="range"):
        state(sample=2**64)
    with pytest.raises(p.ProtocolError, match="flags"):
        state(flags=1 << 9)
    with pytest.raises(p.ProtocolError, match="sample_time"):
        state(sample_time_ns=0)
    with pytest.raises(p.ProtocolError, match="flags"):
        command(flags=2)
    with pytest.raises(p.ProtocolError, match="non_finite"):
        command(tau=(0.0, math.inf, 0.0))
    with pytest.raises(p.ProtocolError, match="range"):
        command(seq=True)
    with pytest.raises(TypeError):
        p.encode("nope")
