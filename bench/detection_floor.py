"""Where the free-motion floor of the detection residual comes from: by joint speed.

    python bench/detection_floor.py [--runs 24] [--width 0.02]

Runs the calibration's free-motion runs (``prr_experiments.calibrate``, realism on, seeds
0..runs-1) and prints, for each active joint, the largest ratio of its detection residual
to the shipped threshold (its growth included) in bands of that joint's
speed (rad/s); then the wrench channels' largest ratios split by whether some joint,
active or elbow, moves slower than ``--width`` rad/s, and every channel's by platform speed.
A floor set by the friction near zero joint speed shows as high ratios in the lowest band
only. Joint rates are the observer's (J xd).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp

import numpy as np

BANDS = ((0.0, 0.02), (0.02, 0.05), (0.05, 0.1), (0.1, 0.2), (0.2, 0.5), (0.5, np.inf))
SPEEDS = ((0.0, 0.05), (0.05, 0.1), (0.1, 0.2), (0.2, 0.3), (0.3, 0.38), (0.38, 0.5))


def run(seed: int) -> np.ndarray:
    """Per sample after the first 50: |qd| (6,), |r_j| / eps_j (6,), platform speed (m/s)."""
    from prr_experiments.calibrate import free_motion_scenario
    from prr_experiments.loop import InProcessLoop
    from prr_reaction.detection import ContactDetector
    from prr_reaction.planner import ReactionConfig

    sc = free_motion_scenario(seed, strategy="none")
    loop = InProcessLoop(sc)
    det = ContactDetector(ReactionConfig().detection)
    det.reset_time(loop.plant.dt)
    rows = []
    for k in range(round(sc.duration / loop.plant.dt)):
        xdd = loop.setpoint.xdd
        _, obs, _ = loop.step()
        eps = det.thresholds(obs.xd, xdd, obs.qd)
        det.advance(xdd, obs.qd)
        if k >= 50:
            r = np.abs(np.concatenate([obs.F_fast, obs.tau_fast])) / eps
            rows.append([*np.abs(obs.qd), *r, float(np.hypot(obs.xd[0], obs.xd[1]))])
    return np.array(rows)


def main(argv=None) -> int:
    """Command line: print the tables."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--width", type=float, default=0.02, help="rad/s: a joint 'near rest'")
    a = ap.parse_args(argv)
    with mp.get_context("spawn").Pool(2) as pool:
        d = np.concatenate(pool.map(run, range(a.runs)))
    qd, r, v = d[:, :6], d[:, 6:12], d[:, 12]
    print(f"{len(d)} samples of {a.runs} free-motion runs; ratio = |residual| / threshold")
    print("| active joint | " + " | ".join(f"{lo}-{hi} rad/s" for lo, hi in BANDS) + " |")
    print("|---" * (len(BANDS) + 1) + "|")
    for i in range(3):
        cells = []
        for lo, hi in BANDS:
            m = (qd[:, i] >= lo) & (qd[:, i] < hi)
            cells.append(f"{r[m, 3 + i].max():.2f} ({m.sum()})" if m.any() else "-")
        print(f"| {i + 1} | " + " | ".join(cells) + " |")
    slow = qd.min(axis=1) < a.width
    for name, m in ((f"some joint < {a.width} rad/s", slow), ("every joint faster", ~slow)):
        print(f"wrench channels, {name} ({m.sum()} samples): {r[m, :3].max(axis=0).round(2)}")
    print("| platform speed (m/s) | largest ratio: f_x, f_y, m_z, A1, A2, A3 | samples |")
    print("|---|---|---|")
    for lo, hi in SPEEDS:
        m = (v >= lo) & (v < hi)
        if m.any():
            print(f"| {lo}-{hi} | {', '.join(f'{x:.2f}' for x in r[m].max(axis=0))} | {m.sum()} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
