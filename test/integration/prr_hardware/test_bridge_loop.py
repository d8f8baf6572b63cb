"""hardware_bridge + udp_device + impedance_controller (sync latest) at 1 kHz, wall time.

The test process is the planner: it publishes set-points of a 4 cm, 0.5 Hz cosine (200 Hz, each
stamped 50 ms behind the wall clock, so the controller's "newest set-point not after
sample k" always exists). The device logs its true platform pose per sample; tracking
error = true pose - the set-point the controller used for that sample.

Stable means: no watchdog trip while the target runs, no zero-torque step at the target
(its command timeout never fires), commands at most a few samples old (p99), and a
bounded tracking error close to the undisturbed run's.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from helpers.bridge_loop import (
    AGE_P99,
    DT_NS,
    JITTER_S,
    host_keeps_real_time,
    report,
    run_loop,
    tracking_error,
    trips_while_running,
)


def test_drop_and_jitter_keep_the_loop_stable(tmp_path):
    clean = run_loop(tmp_path / "clean", 3.0)
    e_clean = tracking_error(clean)
    print("\n" + report("clean", clean, e_clean))
    why = host_keeps_real_time(clean)
    if why:  # the control run failed: this host cannot tell a stable loop from a starved one
        pytest.skip(why)
    lossy = run_loop(tmp_path / "lossy", 3.0, drop=0.05, jitter=JITTER_S, seed=1)
    e_lossy = tracking_error(lossy)
    print(report("5% drop, 2 ms jitter", lossy, e_lossy))
    s = lossy["summary"]
    for link in (s["link_out"], s["link_in"]):
        assert 0.03 < link["dropped"] / (link["passed"] + link["dropped"]) < 0.07
    for res, err in ((clean, e_clean), (lossy, e_lossy)):
        s = res["summary"]
        assert s["steps"] == 3000 and s["overruns"] == 0
        assert trips_while_running(res) == []
        assert s["zero_torque_steps"] == 0, "the target's command timeout fired"
        assert s["command_age_p99"] <= AGE_P99
        assert err.size > 2900 and err.max() < 0.005
    assert e_lossy.max() < e_clean.max() + 0.002
    assert np.sqrt(np.mean(e_lossy**2)) < 2 * np.sqrt(np.mean(e_clean**2)) + 0.0005


def test_silence_trips_the_watchdog_and_the_target_gets_the_safe_stop(tmp_path):
    res = run_loop(tmp_path, 1.5, record=True, silence_at=0.8, silence_for=0.1)
    s = res["summary"]
    lo, hi = s["silence_samples"]
    early = [k for k in trips_while_running(res) if k < lo - 1]
    if early:  # the loop broke down before the silence: the host cannot run this test now
        pytest.skip(f"host too loaded: the bridge tripped at sample {early[0]}, before the silence")
    (trip,) = re.findall(r"watchdog: no valid datagram for ([\d.]+) ms", res["bridge"])[:1]
    print(
        f"\nsilence of 100 ms at 0.8 s: bridge tripped after {trip} ms; at the target the safe "
        f"stop was applied {s['safe_stop_after_silence_s'] * 1e3:.1f} ms and zero torque "
        f"{s['zero_torque_after_silence_s'] * 1e3:.1f} ms after its first withheld datagram"
    )
    assert 20.0 <= float(trip) < 35.0
    # 20 ms after the last datagram the bridge received; that one can arrive late on a
    # loaded host, so measured from the target's first withheld one it can be less (14.7 ms
    # seen in CI). The safe stop then travels like any command: allow this run's own
    # command age p99 on top (44.7 ms seen on a shared host with the bridge tripping at 20.1)
    age = (s["command_age_p99"] or 0) * DT_NS * 1e-9
    assert 0.010 <= s["safe_stop_after_silence_s"] < 0.040 + age
    assert s["zero_torque_after_silence_s"] < 0.040
    log = res["log"]
    during = (log["sample"] >= lo + 35) & (log["sample"] < hi)
    assert during.sum() > 50 and np.all(log["flags"][during] & 2)  # TORQUE_OFF while silent
    # latched: the safe stop stays after the target is back (no rearm in this test)
    assert np.all(log["flags"][log["sample"] >= hi + 5] & 2)
    # nothing stale: after the last sample before the silence, the next one published is
    # from after it, and nothing came in between
    rx = np.array(res["received"], dtype=object)
    k = np.array([(stamp - res["epoch"]) // DT_NS for stamp in rx[:, 1]])
    before = np.flatnonzero(k < lo)
    # the last one or two samples before the silence can still be in flight on a loaded host
    assert lo - 3 <= k[before[-1]] <= lo - 1
    assert np.all(np.diff(k) > 0)  # each sample published once: nothing stale repeated
    # the target's own clock decides where its silence ends: its first datagram after it
    # may carry the last sample of the window (899 of [800, 900) seen in CI)
    assert np.all(k[before[-1] + 1 :] >= hi - 1)
    gap = rx[before[-1] + 1, 0] - rx[before[-1], 0]
    # the 100 ms of silence: nothing published, as this listener heard it; when it heard the
    # last sample before the silence late (by tens of ms on a loaded 2-core host, 80 ms
    # seen), that gap shrinks by as much, and only the stamps above say it
    late = (rx[before[-1], 2] - rx[before[-1], 1]) * 1e-9
    if late < 0.02:
        assert gap > 0.03
