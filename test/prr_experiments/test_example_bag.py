"""The decoded content by which the example bag is compared: one message per stamp, in
stamp order, floats by their bits, so a re-sent sample or other log times change nothing
and any changed value does."""

from __future__ import annotations

import numpy as np

from prr_bag.typestore import msgtype_name, typestore
from prr_bag.writer import BagWriter
from prr_experiments.example_bag import decoded, digest
from prr_msgs_py import convert, topics, wire

MS = 1_000_000


def _bag(path, samples):
    """Joint states ``[(log time ns, stamp ns, position 0), ...]`` into a bag."""
    cls = topics.TOPIC_TYPES[topics.JOINT_STATES]
    with BagWriter(path) as w:
        c = w.add_connection(topics.JOINT_STATES, msgtype_name(cls), typestore=typestore())
        for log, stamp, q0 in samples:
            q = np.zeros(6)
            q[0] = q0
            msg = convert.joint_state_to_msg(stamp, q, np.zeros(6), np.zeros(6))
            w.write(c, log, wire.serialize(msg))
    return path


def test_resent_samples_and_log_times_do_not_count(tmp_path):
    a = _bag(tmp_path / "a", [(0, 0, 0.1), (1, MS, 0.2), (2, 2 * MS, 0.3)])
    b = _bag(tmp_path / "b", [(5, 0, 0.1), (6, MS, 0.2), (7, MS, 0.2), (9, 2 * MS, 0.3)])
    assert len(decoded(a)[topics.JOINT_STATES]) == 3
    assert decoded(a) == decoded(b) and digest(a) == digest(b)


def test_one_ulp_or_a_missing_sample_counts(tmp_path):
    a = _bag(tmp_path / "a", [(0, 0, 0.1), (1, MS, 0.2)])
    ulp = _bag(tmp_path / "u", [(0, 0, 0.1), (1, MS, np.nextafter(0.2, 1.0))])
    short = _bag(tmp_path / "s", [(0, 0, 0.1)])
    assert decoded(a) != decoded(ulp) and digest(a) != digest(ulp)
    assert decoded(a) != decoded(short)
