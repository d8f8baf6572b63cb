"""The demo scenario through udp_device + hardware_bridge vs the simulated plant.

Reference: the in-process loop, which the lockstep graph reproduces bit for bit
(test_graph_lockstep), with the FTS evaluator's core. Bridge run: the graph on wall time
(observer, controller sync latest, classifier, planner, FTS evaluator) around
hardware_bridge + udp_device, ``prr_experiments.bridge_demo.run_bridge``. Every contact metric
within 5 % of the reference, or within one sample.

The bridge sits in the plant's place in ``prr_loop``, beside the controller, as
``bringup --hardware`` runs it. The same path runs at 1 kHz real time, and with the target
10 times slower than real time, where every sample's command is back before the target's
next step. The 1 kHz run skips only by the measured load rule of the 1 kHz bridge tests
(``helpers.bridge_loop.host_keeps_real_time``): when an undisturbed 1 kHz loop of bridge,
controller and target, run just before, shows that this host cannot close one now. Where
the host can, the whole graph still cannot keep up yet: a strict xfail of issue 16, which
turns into a failure the day it passes.
"""

import json

import pytest
from helpers.bridge_loop import host_keeps_real_time, run_loop

from prr_experiments.bridge_demo import compare, run_bridge, table
from prr_experiments.loop import InProcessLoop
from prr_fts.fts import evaluate
from prr_sim.scenario import load_scenario

SCENARIO = "platform_collision"
DURATION = 1.0  # s simulated: the contact is over at about 0.83 s


@pytest.fixture(scope="module")
def reference():
    sc = load_scenario(SCENARIO)
    loop = InProcessLoop(sc)
    t, f = [], []
    for _ in range(round(DURATION / loop.plant.dt)):
        gt = loop.plant.ground_truth()
        t.append(loop.plant.time)
        f.append(gt.sensor.magnitude)
        loop.step()
    events = [(e.sample * loop.plant.dt, e.kind) for e in loop.planner.events]
    contacts = evaluate(t, f, events, loop.plant.dt, sc.partner.body_region)
    return {"contacts": [c.as_dict() for c in contacts], "epoch_s": 0.0}


def check(reference, got, label):
    rows = compare(reference, got, 0.05)
    print(f"\n{label}\n{table(rows)}\ndevice: {json.dumps(got['device'])}\n{got['bridge']}")
    assert got["code"] == 0
    assert len(got["contacts"]) == 1, got["contacts"]
    bad = [r for r in rows if not r["ok"]]
    assert not bad, bad


def test_demo_through_the_bridge_slowed_down(reference, tmp_path):
    # a watchdog of 1 s: a loaded host that stalls the bridge for a few samples must not
    # trip (and latch) the slowed-down run; this test is about what reaches the graph
    got = run_bridge(SCENARIO, DURATION, tmp_path, time_scale=10.0, timeout=1.0)
    check(reference, got, "time scale 10 (a sample every 10 ms of wall time)")
    assert got["device"]["zero_torque_steps"] == 0
    # 99 % of the commands back within their sample (10 ms) or the next: on a shared host
    # (2026-12-15) p99 was 1 sample once, with every metric still within 5 %
    assert got["device"]["command_age_p99"] <= 1


@pytest.mark.xfail(
    strict=True,
    reason="issue 16: the whole graph does not keep 1 kHz through the bridge on this 2-core "
    "host (each of its two processes needs 0.6-0.7 ms of CPU per sample and shares the cores "
    "with the host's other work; docs/timing.md, 2026-12-22)",
)
def test_demo_through_the_bridge_real_time(reference, tmp_path):
    why = host_keeps_real_time(run_loop(tmp_path / "load_rule", 1.5))
    if why:
        pytest.skip(why)
    got = run_bridge(SCENARIO, DURATION, tmp_path, time_scale=1.0)
    check(reference, got, "real time (1 kHz)")
    assert got["device"]["zero_torque_steps"] == 0
