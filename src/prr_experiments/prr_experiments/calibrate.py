"""Detection thresholds from free motion, and the false-detection count that checks them.

    python -m prr_experiments.calibrate [--calibration 24] [--validation 24]
        [--validation-seed 1000] [--margin 1.9] [--out DIR]

Free-motion runs with realism on (quantization, torque noise, friction and inertia
error, cogging) through the in-process loop: random multi-waypoint tasks across the
workspace at 0.05-0.42 m/s (every third run at 0.42 m/s), accelerations of 1-4 m/s^2
and jerks of 50-400 m/s^3, wider than any shipped task. The calibration runs give the
largest detection residual per channel, each sample divided by the growth factor of
its thresholds (acceleration, joints near rest), the floor; the base thresholds of
:class:`~prr_reaction.detection.DetectionConfig` are ``margin`` times that floor. The
validation runs, with other seeds and so other paths, run the planner with those
thresholds and count its detections, which in free motion are all false.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import multiprocessing as mp
from pathlib import Path

import numpy as np

from prr_experiments.loop import InProcessLoop
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.detection import DetectionConfig
from prr_reaction.planner import ReactionConfig
from prr_reaction.task import Task
from prr_sim.plant import Realism
from prr_sim.scenario import Scenario


def path_in_workspace(kin: Kinematics, poses: np.ndarray, step: float = 0.005) -> bool:
    """True when every straight segment between consecutive poses stays in the workspace
    (sampled every ``step`` m or 0.5 deg)."""
    for a, b in itertools.pairwise(poses):
        n = max(
            2, int(max(np.linalg.norm(b[:2] - a[:2]) / step, abs(b[2] - a[2]) / math.radians(0.5)))
        )
        for s in np.linspace(0.0, 1.0, n + 1):
            if not kin.in_workspace(a + s * (b - a)):
                return False
    return True


def free_motion_scenario(
    seed: int,
    duration: float = 3.0,
    strategy: str = "retraction",
    detection: DetectionConfig | None = None,
) -> Scenario:
    """One random free-motion run (no contact partner), deterministic in ``seed``."""
    kin = Kinematics(load_params())
    rng = np.random.default_rng(seed)
    while True:
        poses = kin.random_poses(5, rng, margin=0.9)
        if path_in_workspace(kin, poses):
            break
    speed = 0.42 if seed % 3 == 0 else float(rng.uniform(0.05, 0.42))
    task = Task(
        waypoints=poses[1:],
        speed=speed,
        angular_speed=math.radians(rng.uniform(30.0, 90.0)),
        acceleration=float(rng.uniform(1.0, 4.0)),
        jerk=float(rng.uniform(50.0, 400.0)),
    )
    realism = dataclasses.replace(Realism(), seed=int(seed))
    reaction = {"strategy": strategy}
    if detection is not None:
        reaction["detection"] = dataclasses.asdict(detection)
    return Scenario(f"free_{seed}", poses[0], task, None, realism, reaction, duration)


def residual_peaks(seed: int, realism: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Largest |F_fast|, |tau_fast| (6,) of one free-motion run after the observer's first
    50 ms: each sample divided by its threshold growth (the shipped gains on unit base
    thresholds), and as measured. ``realism``: fields of the run's
    :class:`~prr_sim.plant.Realism` to change (``bench/floor_parts.py``)."""
    from prr_reaction.detection import ContactDetector

    sc = free_motion_scenario(seed, strategy="none")
    if realism:
        sc = dataclasses.replace(sc, realism=dataclasses.replace(sc.realism, **realism))
    loop = InProcessLoop(sc)
    unit = ContactDetector(
        dataclasses.replace(ReactionConfig().detection, wrench=(1.0,) * 3, joint=(1.0,) * 3)
    )
    unit.reset_time(loop.plant.dt)
    n = round(loop.scenario.duration / loop.plant.dt)
    grown, flat = np.zeros(6), np.zeros(6)
    for k in range(n):
        xdd = loop.setpoint.xdd
        _, obs, _ = loop.step()
        growth = unit.thresholds(obs.xd, xdd, obs.qd)
        unit.advance(xdd, obs.qd)
        if k >= 50:
            r = np.abs(np.concatenate([obs.F_fast, obs.tau_fast]))
            grown, flat = np.maximum(grown, r / growth), np.maximum(flat, r)
    return grown, flat


def _floor(seed: int) -> np.ndarray:
    """Largest |F_fast|, |tau_fast| (6,) of one run, each sample divided by its threshold
    growth (:func:`residual_peaks`)."""
    return residual_peaks(seed)[0]


def reaction_moves(seed: int, moves: int = 12) -> tuple[float, float]:
    """Largest detector ratio of reaction-like free moves, without and with the
    acceleration term: 50 mm steps in random directions, with 0 or +-5 deg turns, at the
    reaction limits (``REACTION_LIMITS``: 20 m/s^2, 10000 m/s^3), realism on."""
    from prr_reaction.detection import ContactDetector
    from prr_reaction.planner import REACTION_LIMITS, ReactivePlanner

    kin = Kinematics(load_params())
    rng = np.random.default_rng(seed)
    x0 = kin.random_poses(1, rng, margin=0.8)[0]
    wps, cur = [], x0.copy()
    while len(wps) < moves:
        u = rng.normal(size=2)
        nxt = cur.copy()
        nxt[:2] += 0.05 * u / np.linalg.norm(u)
        nxt[2] += math.radians(float(rng.choice([-5.0, 0.0, 5.0])))
        if kin.in_workspace(nxt):
            wps.append(nxt)
            cur = nxt
    lim = REACTION_LIMITS
    task = Task(np.array(wps), 0.42, math.radians(90.0), lim.acceleration, lim.jerk)
    realism = dataclasses.replace(Realism(), seed=int(seed))
    loop = InProcessLoop(Scenario("moves", x0, task, None, realism, {"strategy": "none"}, 3.0))
    loop.planner = ReactivePlanner(x0, wps, REACTION_LIMITS, loop.plant.dt, kinematics=kin)
    loop.setpoint = loop.planner.initial(0)
    shipped = ReactionConfig().detection
    flat = ContactDetector(dataclasses.replace(shipped, accel_gain=0.0))
    grown = ContactDetector(shipped)
    for d in (flat, grown):
        d.reset_time(loop.plant.dt)
    worst = [0.0, 0.0]
    for k in range(round(3.0 / loop.plant.dt)):
        xdd = loop.setpoint.xdd
        _, obs, _ = loop.step()
        for i, d in enumerate((flat, grown)):
            if k >= 50:
                r = d(obs.F_ext, obs.F_fast, obs.tau_fast, obs.xd, xdd, obs.qd).ratio
                worst[i] = max(worst[i], r)
            d.advance(xdd, obs.qd)
    return worst[0], worst[1]


def _detections(args) -> tuple[int, float]:
    """(detection events, largest detector ratio) of one free-motion run."""
    seed, detection = args
    sc = free_motion_scenario(seed, detection=detection)
    loop = InProcessLoop(sc)
    n = round(sc.duration / loop.plant.dt)
    worst = 0.0
    for _ in range(n):
        loop.step()
        worst = max(worst, loop.planner.last_detection.ratio)
    return sum(e.kind == "detection" for e in loop.planner.events), worst


def calibrate(seeds, margin: float = 1.9, processes: int = 2) -> tuple[np.ndarray, DetectionConfig]:
    """Floors (6,) of the runs of ``seeds`` and the thresholds ``margin`` times them."""
    from tqdm import tqdm

    with mp.get_context("spawn").Pool(processes) as pool:
        peaks = list(tqdm(pool.imap(_floor, seeds), total=len(seeds), desc="calibration runs"))
    floor = np.max(peaks, axis=0)
    thr = margin * floor
    cfg = DetectionConfig(
        wrench=tuple(float(v) for v in thr[:3].round(2)),
        joint=tuple(float(v) for v in thr[3:].round(2)),
    )
    return floor, cfg


def validate(seeds, detection: DetectionConfig, processes: int = 2) -> list[tuple[int, float]]:
    """(detections, largest ratio) of each validation run with these thresholds."""
    from tqdm import tqdm

    with mp.get_context("spawn").Pool(processes) as pool:
        jobs = [(s, detection) for s in seeds]
        return list(tqdm(pool.imap(_detections, jobs), total=len(jobs), desc="validation runs"))


def main(argv=None) -> int:
    """Command line: calibrate, validate, print and write ``calibration.json``."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--calibration", type=int, default=24, help="calibration runs (seeds 0..)")
    ap.add_argument("--validation", type=int, default=24, help="validation runs")
    ap.add_argument("--validation-seed", type=int, default=1000, help="first validation seed")
    ap.add_argument("--margin", type=float, default=1.9)
    ap.add_argument("--out", type=Path, default=Path("results/calibration"))
    a = ap.parse_args(argv)
    floor, suggested = calibrate(range(a.calibration), a.margin)
    shipped = ReactionConfig().detection
    print(
        f"floor over {a.calibration} runs: wrench {floor[:3].round(2).tolist()} (N, N, N m), "
        f"joints {floor[3:].round(2).tolist()} (N m)"
    )
    print(f"{a.margin} x floor: wrench {list(suggested.wrench)}, joints {list(suggested.joint)}")
    print(f"shipped:        wrench {list(shipped.wrench)}, joints {list(shipped.joint)}")
    with mp.get_context("spawn").Pool(2) as pool:
        moves = pool.map(reaction_moves, range(2000, 2008))
    moves_flat, moves_grown = (max(m[i] for m in moves) for i in (0, 1))
    print(
        f"reaction-like moves, 8 runs: largest ratio {moves_flat:.2f} without the "
        f"acceleration term, {moves_grown:.2f} with it"
    )
    seeds = range(a.validation_seed, a.validation_seed + a.validation)
    res = validate(seeds, shipped)
    false = sum(n for n, _ in res)
    worst = max(r for _, r in res)
    print(
        f"validation: {false} false detections in {a.validation} free-motion runs "
        f"({a.validation * 3.0:.0f} s), largest detector ratio {worst:.2f} (1.0 detects)"
    )
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "calibration.json").write_text(
        json.dumps(
            {
                "calibration_runs": a.calibration,
                "floor": floor.tolist(),
                "suggested": dataclasses.asdict(suggested),
                "shipped": dataclasses.asdict(shipped),
                "validation_runs": a.validation,
                "false_detections": false,
                "largest_ratio": worst,
                "reaction_moves_ratio": {"without_accel_term": moves_flat, "with": moves_grown},
                "largest_ratio_per_run": {
                    s: round(r, 3) for s, (_, r) in zip(seeds, res, strict=True)
                },
            },
            indent=2,
        )
    )
    return 0 if false == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
