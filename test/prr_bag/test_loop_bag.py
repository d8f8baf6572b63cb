"""The bag of an in-process run holds what the graph's nodes would send: the same topics,
types and frames, decoded by prr_msgs_py.convert into the run's arrays."""

from __future__ import annotations

import numpy as np

from prr_bag.loop_bag import write_loop_bag
from prr_bag.reader import read_bag, series
from prr_msgs_py import convert, names, topics


def test_the_run_comes_back_through_convert(tmp_path):
    t = np.arange(4) * 1e-3
    f = np.array([0.0, 1.5, 3.0, 0.0])
    F = np.array([[0.1, -0.2, 0.01], [1.0, 2.0, 0.3], [-1.0, 0.5, 0.0], [0.0, 0.0, 0.0]])
    x = np.array([[0.01, 0.02, 0.1], [0.011, 0.021, 0.11], [0.012, 0.022, -0.3], [0, 0, 0]])
    path = write_loop_bag(tmp_path / "run", t, f, F, x, [(0.002, "detection")])
    msgs = read_bag(path)
    assert sorted(msgs) == sorted(
        [
            topics.GT_CONTACT_WRENCH,
            topics.EST_EXTERNAL_WRENCH,
            topics.EST_PLATFORM_POSE,
            topics.PLANNER_EVENTS,
        ]
    )
    for i, (bag_ns, m) in enumerate(msgs[topics.EST_EXTERNAL_WRENCH]):
        assert m.header.frame_id == names.FRAME_PLATFORM_ALIGNED and bag_ns == i * 1_000_000
        assert [m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z] == F[i].tolist()
    sensor = [m for _, m in msgs[topics.GT_CONTACT_WRENCH]]
    assert {m.header.frame_id for m in sensor} == {names.FRAME_FTS}
    assert [m.wrench.force.x for m in sensor] == f.tolist()
    s = series(path)
    assert np.allclose(s["x_est"], x) and s["t_x_est"].tolist() == t.tolist()
    assert s["events"] == [(0.002, "detection")]
    (ev,) = (m for _, m in msgs[topics.PLANNER_EVENTS])
    assert ev.kind == convert.EVENT_KINDS["detection"]
