"""Fuzz test of the datagram parsers (hypothesis): no crash, nothing malformed let through.

Every input goes to all three parsers (``parse_state``, ``parse_command``, ``parse``).
A parser may only raise :class:`ProtocolError`; anything else fails the test. A datagram
it accepts must re-encode to exactly the input bytes, i.e. be a valid datagram bit for
bit. Malformed inputs (expected to be rejected, and asserted so):

- random bytes, raw, behind a valid header, and behind a valid header with a valid CRC
  (these reach the content checks; the ones that are accepted are valid by the
  re-encoding check, the others must be rejected);
- every single-bit flip of valid datagrams of both types, and random multi-bit flips;
- every truncation, extensions by random bytes, and truncations with a fresh CRC;
- a valid CRC over bad content: NaN/Inf/signalling NaN in any float, wrong magic,
  version, type or length field, undefined flags, a non-zero reserved word, a zero
  sample time; each rejected for its reason.

Deterministic (``derandomize=True``, no database); the counts and the time are printed
(run with ``-s``) and at least 10^5 malformed inputs are asserted.
"""

import collections
import math
import random
import struct
import time

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prr_hardware import udp_protocol as p

PARSERS = (p.parse_state, p.parse_command, p.parse)
INPUTS: collections.Counter = collections.Counter()  # inputs per category
ACCEPTED: collections.Counter = collections.Counter()  # of those, accepted by a parser

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
u64 = st.integers(0, 2**64 - 1)
vec6 = st.tuples(*[finite] * 6)
vec3 = st.tuples(*[finite] * 3)
states = st.builds(
    p.encode_state,
    seq=u64,
    sample=u64,
    q=vec6,
    qd=vec6,
    tau=vec6,
    wrench=vec6,
    flags=st.integers(0, p.STATE_FLAGS),
    sample_time_ns=st.integers(1, 2**32 - 1),
)
commands = st.builds(
    p.encode_command, seq=u64, sample=u64, tau=vec3, flags=st.integers(0, p.CMD_FLAGS)
)
datagrams = st.one_of(states, commands)
BAD_FLOATS = (
    math.nan,
    -math.nan,
    math.inf,
    -math.inf,
    struct.unpack("<d", struct.pack("<Q", 0x7FF0000000000001))[0],  # signalling NaN
    struct.unpack("<d", struct.pack("<Q", 0xFFF8DEADBEEF0001))[0],  # NaN with a payload
)
FUZZ = settings(
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def outcome(data, category: str, must_reject: bool) -> int:
    """Feed one input to every parser; returns how many accepted it."""
    INPUTS[category] += 1
    accepted = 0
    for parse in PARSERS:
        try:
            msg = parse(data)
        except p.ProtocolError as exc:
            assert exc.reason in p.REASONS
            continue
        accepted += 1
        assert p.encode(msg) == bytes(data), f"{category}: accepted a non-canonical datagram"
    if must_reject:
        assert accepted == 0, f"{category}: a malformed input was let through: {bytes(data)!r}"
    ACCEPTED[category] += accepted > 0
    return accepted


def reject_reason(data) -> set[str]:
    reasons = set()
    for parse in PARSERS:
        try:
            parse(data)
        except p.ProtocolError as exc:
            reasons.add(exc.reason)
        else:
            raise AssertionError(f"accepted {bytes(data)!r}")
    return reasons


def frame(mtype: int, body: bytes) -> bytes:
    """A valid header for ``mtype`` in front of ``body`` (sized to the type), with a CRC."""
    size = p.STATE_SIZE if mtype == p.TYPE_STATE else p.COMMAND_SIZE
    head = struct.pack("<4sBBH", p.MAGIC, p.VERSION, mtype, size)
    rest = (body + bytes(size))[: size - 8 - 4]
    return p.with_crc(head + rest + b"\0\0\0\0")


def fuzz_random_bytes():
    @given(st.binary(max_size=400), st.sampled_from((p.TYPE_STATE, p.TYPE_COMMAND)))
    def run(data, mtype):
        outcome(data, "random bytes", must_reject=True)
        outcome(b"PRRB\x01" + bytes([mtype]) + data, "random after magic", must_reject=True)
        # a valid frame and CRC around random content: accepted only if the content is valid
        outcome(frame(mtype, data), "random content, valid CRC", must_reject=False)

    run_with(run, 3000)


def fuzz_bit_flips():
    @given(datagrams, st.lists(st.integers(0, 8 * p.STATE_SIZE - 1), min_size=2, max_size=12), u64)
    def run(good, flips, seed):
        n = len(good)
        buf = bytearray(good)
        for bit in range(8 * n):  # every single-bit flip
            buf[bit // 8] ^= 1 << (bit % 8)
            outcome(buf, "single-bit flip", must_reject=True)
            buf[bit // 8] ^= 1 << (bit % 8)
        rng = random.Random(seed)
        for k in range(100):  # multi-bit flips: hypothesis' set, then seeded random sets
            bits = flips if k == 0 else rng.sample(range(8 * n), rng.randint(2, 32))
            multi = bytearray(good)
            for bit in {b % (8 * n) for b in bits}:
                multi[bit // 8] ^= 1 << (bit % 8)
            if multi != good:
                outcome(multi, "multi-bit flip", must_reject=True)

    run_with(run, 60)


def fuzz_truncations_and_extensions():
    @given(datagrams, st.binary(min_size=1, max_size=64))
    def run(good, tail):
        for k in range(len(good)):  # every truncation
            outcome(good[:k], "truncation", must_reject=True)
        for k in range(1, len(tail) + 1):
            outcome(good + tail[:k], "extension", must_reject=True)
        for k in range(p.HEADER_SIZE + 4, len(good), 7):  # truncated, then a fresh CRC
            outcome(p.with_crc(good[:k]), "truncation with valid CRC", must_reject=True)

    run_with(run, 150)


# field, offset, struct format, bad values, expected reason (state datagram)
STATE_FIELDS = [
    ("magic", 0, "4s", [b"PRRA", b"\0\0\0\0", b"prrb"], p.MAGIC_MISMATCH),
    ("version", 4, "B", [0, 2, 255], p.VERSION_MISMATCH),
    ("type", 5, "B", [0, 3, 255], p.TYPE_MISMATCH),
    ("length", 6, "H", [0, 60, 227, 229, 65535], p.LENGTH_FIELD),
    ("flags", 24, "I", [1 << 5, 1 << 31, 0xFFFFFFFF], p.FLAGS_UNKNOWN),
    ("sample_time", 28, "I", [0], p.SAMPLE_TIME_INVALID),
]
COMMAND_FIELDS = [
    ("magic", 0, "4s", [b"PRRA", b"BRRP"], p.MAGIC_MISMATCH),
    ("version", 4, "B", [0, 2], p.VERSION_MISMATCH),
    ("type", 5, "B", [0, 3], p.TYPE_MISMATCH),
    ("length", 6, "H", [0, 59, 61, 228], p.LENGTH_FIELD),
    ("flags", 24, "I", [2, 1 << 31], p.FLAGS_UNKNOWN),
    ("reserved", 28, "I", [1, 0xFFFFFFFF], p.RESERVED_NONZERO),
]


def fuzz_valid_crc_bad_content():
    @given(
        states,
        commands,
        st.integers(0, 10**6),
        st.sampled_from(BAD_FLOATS),
        st.integers(0, 23),
        st.integers(0, 2),
    )
    def run(good_s, good_c, pick, bad, slot_s, slot_c):
        for good, fields, n_floats in ((good_s, STATE_FIELDS, 24), (good_c, COMMAND_FIELDS, 3)):
            name, off, fmt, values, why = fields[pick % len(fields)]
            buf = bytearray(good)
            struct.pack_into(fmt, buf, off, values[pick % len(values)])
            data = p.with_crc(buf)
            outcome(data, f"valid CRC, bad {name}", must_reject=True)
            if name == "type":  # a state typed as command (or unknown) fails on size/type
                assert reject_reason(data) <= {p.TYPE_MISMATCH, p.SIZE}
            else:
                assert why in reject_reason(data)
            slot = slot_s if n_floats == 24 else slot_c
            buf = bytearray(good)
            struct.pack_into("<d", buf, 32 + 8 * slot, bad)
            data = p.with_crc(buf)
            outcome(data, "valid CRC, NaN/Inf", must_reject=True)
            assert p.NON_FINITE in reject_reason(data)

    run_with(run, 2500)


def fuzz_valid_is_accepted():
    @given(datagrams)
    def run(good):
        assert outcome(good, "valid (control)", must_reject=False) == 2  # its parser and parse()

    run_with(run, 500)


def run_with(run, n: int) -> None:
    """Run a given-wrapped function with the fuzz settings and ``max_examples = n``."""
    settings(FUZZ, max_examples=n)(run)()


def test_parser_fuzz_no_crash_nothing_let_through():
    INPUTS.clear()
    ACCEPTED.clear()
    t0 = time.monotonic()
    fuzz_random_bytes()
    fuzz_bit_flips()
    fuzz_truncations_and_extensions()
    fuzz_valid_crc_bad_content()
    fuzz_valid_is_accepted()
    wall = time.monotonic() - t0
    malformed = sum(INPUTS[k] - ACCEPTED[k] for k in INPUTS if k != "valid (control)")
    total = sum(INPUTS.values())
    print(
        f"\nparser fuzz: {malformed} malformed inputs (of {total}), each to 3 parsers, {wall:.1f} s"
    )
    for k in sorted(INPUTS):
        print(f"  {k:30s} {INPUTS[k]:8d} inputs, {ACCEPTED[k]:6d} accepted (valid bit for bit)")
    assert malformed >= 100_000
    assert ACCEPTED["valid (control)"] == INPUTS["valid (control)"] > 0
