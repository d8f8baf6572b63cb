"""Benchmark: per-sample compute time of every core, median and p99 in microseconds.

    source install/setup.bash && python bench/cores.py [--samples 5000]

Each core runs on the states of a real closed-loop run (the platform_collision scenario
through the in-process loop), so branches and iteration counts are representative. The
machine's reading (``bench/machine.py``) is printed with them: on a shared host one core's
speed moves them too.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch
from machine import calibrate

from prr_control.impedance import ImpedanceController
from prr_estimation.observer import MomentumObserver
from prr_experiments.loop import InProcessLoop
from prr_model.fast import FastModel
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.classifier import ContactClassifier, raw_inputs
from prr_reaction.features import FastFeatures
from prr_sim.scenario import load_scenario


def stats(ns: list[int]) -> dict:
    us = np.asarray(ns) / 1e3
    return {
        "median_us": round(float(np.median(us)), 2),
        "p99_us": round(float(np.percentile(us, 99)), 2),
    }


def timed(fn, inputs) -> dict:
    out = []
    for args in inputs:
        t0 = time.perf_counter_ns()
        fn(*args)
        out.append(time.perf_counter_ns() - t0)
    return stats(out)


def torch_net(net):
    """The same network in torch (float32, one thread), to compare inference costs."""
    torch.set_num_threads(1)
    layers = []
    for i, (W, b) in enumerate(zip(net.weights, net.biases, strict=True)):
        lin = torch.nn.Linear(*W.shape)
        lin.weight.data = torch.tensor(W.T, dtype=torch.float32)
        lin.bias.data = torch.tensor(b, dtype=torch.float32)
        layers.append(lin)
        if i < len(net.weights) - 1:
            layers.append(torch.nn.Tanh())
    return torch.nn.Sequential(*layers)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=3000)
    a = ap.parse_args()
    params = load_params()
    loop = InProcessLoop(load_scenario("platform_collision"))
    meas, sps, ests = [], [], []
    for _ in range(a.samples):
        m, o, _ = loop.step()
        meas.append(m)
        sps.append(loop.setpoint)
        ests.append(o)
    fast = FastModel(params)
    obs = MomentumObserver(params)
    ctl = ImpedanceController(params)
    planner = loop.planner
    res = {
        "direct_kinematics+model": timed(
            lambda m, o: fast.evaluate(m.q[:3], m.qd[:3], o.x, qp_measured=m.q[3:]),
            zip(meas, ests, strict=True),
        ),
        "observer": timed(lambda m: obs.update(m.q, m.qd, m.tau), [(m,) for m in meas]),
        "controller": timed(
            lambda m, s: ctl.command(m.q, m.qd, s.x, s.xd, s.xdd, s.impedance),
            zip(meas, sps, strict=True),
        ),
        "planner": timed(
            lambda k, o: planner.step(k, o.F_ext, o.x, o.xd, None, o.F_fast, o.tau_fast, o.qd),
            [(k, o) for k, o in enumerate(ests)],
        ),
        "plant_step": timed(
            lambda: (loop.plant.step(np.zeros(3)), loop.plant.measure()), [()] * a.samples
        ),
    }
    clf = ContactClassifier.load(fast_kin := Kinematics(params))
    res["classifier_classify"] = timed(
        lambda k, o: clf.classify(k, o.F_ext, o.x, o.xd, o.F_fast), list(enumerate(ests))
    )
    o = ests[-1]
    raw = np.concatenate([o.F_ext, o.F_fast, o.x, o.xd])
    xi = raw_inputs(raw, clf.clamp.feature_set, "clamp", FastFeatures(fast_kin)._args)
    res["fnn1_numpy_forward"] = timed(lambda: clf.clamp.probabilities(xi), [()] * a.samples)
    seq = torch_net(clf.clamp)
    xt = torch.tensor((xi - clf.clamp.mean) / clf.clamp.std, dtype=torch.float32)[None]
    with torch.no_grad():
        res["fnn1_torch_forward"] = timed(lambda: torch.softmax(seq(xt), 1), [()] * a.samples)
    res["sum_of_graph_cores_us"] = round(
        sum(
            res[k]["median_us"]
            for k in ("observer", "controller", "planner", "classifier_classify")
        ),
        2,
    )
    res["machine"] = calibrate()  # one core's speed moves these figures (bench/machine.py)
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
