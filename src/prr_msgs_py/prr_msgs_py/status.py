"""Classification and planner events as diagnostic_msgs/DiagnosticArray.

common_interfaces has no message for a class with scores or for a stamped event, and the
graph uses standard messages only, so both travel as a DiagnosticArray with one
DiagnosticStatus: ``header.stamp`` is the sample the content belongs to, ``name`` says
what it is, ``message`` is for people, ``values`` carry the numbers as text (readable with
``ros2 topic echo``).

- Classification (``CLASSIFICATION``), name ``prr/contact_classification``: values
  ``clamping`` (0/1), ``p_clamping``, ``chain`` (1-3), ``p_chain1..3``.
- Planner event (``PLANNER_EVENTS``), name ``prr/planner_event``: values ``kind``
  (detection, reaction_start, zero_g, released, resumed, degraded) and ``detail``.
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from prr_msgs_py.convert import MessageError
from prr_msgs_py.stamps import ns_to_stamp, stamp_to_ns

CLASSIFICATION_NAME = "prr/contact_classification"
EVENT_NAME = "prr/planner_event"
_CLS_KEYS = ("clamping", "p_clamping", "chain", "p_chain1", "p_chain2", "p_chain3")


def classification_to_msg(
    stamp_ns: int,
    clamping: bool,
    p_clamping: float,
    chain: int,
    p_chain,
    msg: DiagnosticArray | None = None,
) -> DiagnosticArray:
    """A classification of sample ``stamp_ns``; ``chain`` is 0-based here, 1-based on the wire."""
    p = [float(p_clamping), *(float(v) for v in p_chain)]
    if len(p) != 4 or not all(math.isfinite(v) and 0.0 <= v <= 1.0 for v in p):
        raise MessageError("values", f"probabilities must be 4 numbers in [0, 1], got {p}")
    if int(chain) not in (0, 1, 2):
        raise MessageError("values.chain", f"chain must be 0, 1 or 2, got {chain}")
    msg = msg or DiagnosticArray()
    ns_to_stamp(stamp_ns, msg.header.stamp)
    text = f"clamping at chain {int(chain) + 1}" if clamping else "collision"
    vals = (int(bool(clamping)), p[0], int(chain) + 1, p[1], p[2], p[3])
    old = msg.status[0] if len(msg.status) == 1 else None
    if old is not None and old.name == CLASSIFICATION_NAME and len(old.values) == len(vals):
        old.level, old.message = DiagnosticStatus.OK, text  # refill: the classifier's hot path
        for kv, k, v in zip(old.values, _CLS_KEYS, vals, strict=True):
            kv.key, kv.value = k, repr(v)
        return msg
    st = DiagnosticStatus(level=DiagnosticStatus.OK, name=CLASSIFICATION_NAME, message=text)
    st.values = [KeyValue(key=k, value=repr(v)) for k, v in zip(_CLS_KEYS, vals, strict=True)]
    msg.status = [st]
    return msg


def _stamp(msg: DiagnosticArray) -> int:
    """The header stamp in ns; MessageError (not ValueError/TypeError) if it is malformed."""
    try:
        return stamp_to_ns(msg.header.stamp)
    except (TypeError, ValueError) as exc:
        raise MessageError("header.stamp", str(exc)) from None


def classification_from_msg(
    msg: DiagnosticArray,
) -> tuple[int, bool, float, int, tuple[float, float, float]]:
    """``(stamp_ns, clamping, p_clamping, chain 0-2, p_chain)``; MessageError if malformed."""
    if len(msg.status) != 1 or msg.status[0].name != CLASSIFICATION_NAME:
        raise MessageError("status", f"expected one status named {CLASSIFICATION_NAME}")
    vals = {kv.key: kv.value for kv in msg.status[0].values}
    try:
        clamping = int(vals["clamping"])
        chain = int(vals["chain"]) - 1
        p = [float(vals[k]) for k in ("p_clamping", "p_chain1", "p_chain2", "p_chain3")]
    except (KeyError, ValueError) as exc:
        raise MessageError("status[0].values", f"missing or malformed value: {exc}") from exc
    if clamping not in (0, 1) or chain not in (0, 1, 2):
        raise MessageError(
            "status[0].values", f"clamping {clamping} or chain {chain + 1} out of range"
        )
    if not all(math.isfinite(v) and 0.0 <= v <= 1.0 for v in p):
        raise MessageError("status[0].values", f"probabilities out of [0, 1]: {p}")
    return _stamp(msg), bool(clamping), p[0], chain, (p[1], p[2], p[3])


def event_to_msg(stamp_ns: int, kind: str, detail: str = "") -> DiagnosticArray:
    """A planner event at sample ``stamp_ns``."""
    msg = DiagnosticArray()
    ns_to_stamp(stamp_ns, msg.header.stamp)
    st = DiagnosticStatus(level=DiagnosticStatus.OK, name=EVENT_NAME, message=f"{kind}: {detail}")
    st.values = [KeyValue(key="kind", value=kind), KeyValue(key="detail", value=detail)]
    msg.status = [st]
    return msg


def event_from_msg(msg: DiagnosticArray) -> tuple[int, str, str]:
    """``(stamp_ns, kind, detail)`` of a planner event."""
    if len(msg.status) != 1 or msg.status[0].name != EVENT_NAME:
        raise MessageError("status", f"expected one status named {EVENT_NAME}")
    vals = {kv.key: kv.value for kv in msg.status[0].values}
    if "kind" not in vals:
        raise MessageError("status[0].values", "missing kind")
    return _stamp(msg), vals["kind"], vals.get("detail", "")
