"""Bags of the typed prr_msgs topics: written as the recorder writes them (the bytes DDS
delivers, rosbags' MCAP storage with the schemas of the typestore) and read back by
``prr_bag``. ``test/integration/prr_bag/test_typestore.py`` reads them without the
workspace."""

from __future__ import annotations

import numpy as np
from helpers.bags import CLASSIFICATION, METRICS, MS, SETPOINT, write_typed_bag

from prr_bag import reader
from prr_msgs_py import convert, topics


def test_prr_bag_reads_the_typed_messages(tmp_path):
    write_typed_bag(tmp_path / "b")
    msgs = {t: m for t, ((_, m),) in reader.read_bag(tmp_path / "b").items()}
    stamp, x, xd, xdd, imp = convert.setpoint_from_msg(msgs[topics.DESIRED_TRAJECTORY])
    assert stamp == 3 * MS and np.array_equal(x, SETPOINT[0]) and np.array_equal(xd, SETPOINT[1])
    assert np.array_equal(xdd, SETPOINT[2])
    assert imp[0] == 1 and np.array_equal(imp[1], SETPOINT[3][1])
    c = msgs[topics.CLASSIFICATION]
    assert convert.classification_from_msg(c) == (4 * MS, True, 0.875, 2, (0.0625, 0.125, 0.8125))
    assert np.array_equal(convert.distances_from_msg(c)[2], CLASSIFICATION[6])
    ev = convert.event_from_msg(msgs[topics.PLANNER_EVENTS])
    assert (ev.kind, ev.chain, ev.target.tolist()) == ("reaction_start", 1, [0.05, 0.04, -0.5])
    assert convert.metrics_from_msg(msgs[topics.CONTACT_METRICS]) == {**METRICS, "released": True}
    s = reader.series(tmp_path / "b")
    assert s["mode"].tolist() == [1.0] and s["events"] == [(0.005, "reaction_start")]
