"""What the free-motion floor of the detection residual is made of: realism terms off in turn.

    python bench/floor_parts.py [--runs 24] [--no-coulomb] [--by-speed]

Runs the calibration's free-motion runs (``prr_experiments.calibrate``, seeds 0..runs-1)
once with the shipped realism and once with each of its terms set to the model's value
(no cogging, the model's friction, the model's masses, no torque noise, no encoder
quantization, and cogging and friction together), and prints each variant's floor as the
calibration measures it: the largest |F_fast|, |tau_fast| of all runs, each sample divided
by the growth of its thresholds (N, N, N m; joints N m), and the joints' largest without
the growth. A term that made the floor would lower it when it is off.

``--no-coulomb`` runs everything on a copy of the robot parameter file with every Coulomb
friction set to 0, for the plant and the model alike (``PRR_ROBOT_PARAMS``). ``--by-speed``
prints instead, for the shipped realism and for every term off, the p99 and the largest
|tau_fast| of each active joint over bins of that joint's speed (rad/s, the observer's,
of the estimated twist): where in a joint's motion its floor is made.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import multiprocessing as mp
import os
import re
import tempfile
from pathlib import Path

import numpy as np

VARIANTS = {
    "shipped realism": {},
    "no cogging": {"cogging": 0.0},
    "friction of the model": {"friction_scale": 1.0},
    "masses of the model": {"inertia_scale": 1.0},
    "no torque noise": {"torque_noise": 0.0},
    "no quantization": {"quantization": False},
    "no cogging, friction of the model": {"cogging": 0.0, "friction_scale": 1.0},
    "every term off, friction of the model": {
        "cogging": 0.0,
        "friction_scale": 1.0,
        "inertia_scale": 1.0,
        "torque_noise": 0.0,
        "quantization": False,
    },
}
SPEED_VARIANTS = ("shipped realism", "every term off, friction of the model")
SPEED_BINS = (0.0, 0.005, 0.02, 0.05, 0.1, 0.2, 0.5, np.inf)  # rad/s


def floor(job: tuple[int, str]) -> tuple[str, np.ndarray, np.ndarray]:
    """(variant, largest |r| / growth (6,), largest |r| (6,)) of one free-motion run."""
    from prr_experiments.calibrate import residual_peaks

    seed, name = job
    return name, *residual_peaks(seed, VARIANTS[name])


def by_speed(job: tuple[int, str]) -> tuple[str, np.ndarray, np.ndarray]:
    """(variant, |tau_fast| (n, 3), |qd| of the active joints (n, 3)) of one free-motion
    run after the observer's first 50 ms."""
    from prr_experiments.calibrate import free_motion_scenario
    from prr_experiments.loop import InProcessLoop

    seed, name = job
    sc = free_motion_scenario(seed, strategy="none")
    sc = dataclasses.replace(sc, realism=dataclasses.replace(sc.realism, **VARIANTS[name]))
    loop = InProcessLoop(sc)
    r, v = [], []
    for k in range(round(sc.duration / loop.plant.dt)):
        _, obs, _ = loop.step()
        if k >= 50:
            r.append(np.abs(obs.tau_fast))
            v.append(np.abs(np.asarray(obs.qd)[:3]))
    return name, np.array(r), np.array(v)


def _speed_table(res) -> None:
    print("| realism | joint | " + " | ".join(
        f"{lo:g}-{hi:g} rad/s" for lo, hi in itertools.pairwise(SPEED_BINS)
    ) + " |")  # fmt: skip
    print("|---|---|" + "---|" * (len(SPEED_BINS) - 1))
    for name in SPEED_VARIANTS:
        r = np.concatenate([x[1] for x in res if x[0] == name])
        v = np.concatenate([x[2] for x in res if x[0] == name])
        for j in range(3):
            cells = []
            for lo, hi in itertools.pairwise(SPEED_BINS):
                m = (v[:, j] >= lo) & (v[:, j] < hi)
                cells.append(
                    f"{np.percentile(r[m, j], 99):.2f} / {r[m, j].max():.2f}" if m.any() else ""
                )
            print(f"| {name} | {j + 1} | " + " | ".join(cells) + " |")
    print("(p99 / largest |tau_fast|, N m)")


def _no_coulomb_params() -> Path:
    """A copy of the robot parameter file with every Coulomb friction 0."""
    from prr_model.params import default_params_path

    text = re.sub(r"(_coulomb:\s*)[0-9.eE+-]+", r"\g<1>0.0", default_params_path().read_text())
    path = Path(tempfile.mkdtemp(prefix="prr_no_coulomb_")) / "robot.yaml"
    path.write_text(text)
    return path


def main(argv=None) -> int:
    """Command line: every variant over the same runs; one line each."""
    from tqdm import tqdm

    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--no-coulomb", action="store_true", help="no Coulomb friction anywhere")
    ap.add_argument("--by-speed", action="store_true", help="the floor per joint speed")
    a = ap.parse_args(argv)
    if a.no_coulomb:  # the pool's processes inherit it
        from prr_model.params import PARAMS_ENV

        os.environ[PARAMS_ENV] = str(_no_coulomb_params())
        print(f"robot parameters without Coulomb friction: {os.environ[PARAMS_ENV]}")
    names = SPEED_VARIANTS if a.by_speed else VARIANTS
    jobs = [(s, n) for n in names for s in range(a.runs)]
    with mp.get_context("spawn").Pool(2) as pool:
        work = by_speed if a.by_speed else floor
        res = list(tqdm(pool.imap(work, jobs), total=len(jobs), desc="free-motion runs"))
    if a.by_speed:
        _speed_table(res)
        return 0
    print("| realism | floor: wrench (N, N, N m) | joints (N m) | joints without growth |")
    print("|---|---|---|---|")
    for name in VARIANTS:
        g = np.max([r[1] for r in res if r[0] == name], axis=0)
        f = np.max([r[2] for r in res if r[0] == name], axis=0)
        print(f"| {name} | {g[:3].round(2).tolist()} | {g[3:].round(2).tolist()} | "
              f"{f[3:].round(2).tolist()} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
