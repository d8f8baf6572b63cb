"""What the free-motion floor of the detection residual is made of: realism terms off in turn.

    python bench/floor_parts.py [--runs 24]

Runs the calibration's free-motion runs (``prr_experiments.calibrate``, seeds 0..runs-1)
once with the shipped realism and once with each of its terms set to the model's value
(no cogging, the model's friction, the model's masses, no torque noise, no encoder
quantization, and cogging and friction together), and prints each variant's floor as the
calibration measures it: the largest |F_fast|, |tau_fast| of all runs, each sample divided
by the growth of its thresholds (N, N, N m; joints N m), and the joints' largest without
the growth. A term that made the floor would lower it when it is off.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp

import numpy as np

VARIANTS = {
    "shipped realism": {},
    "no cogging": {"cogging": 0.0},
    "friction of the model": {"friction_scale": 1.0},
    "masses of the model": {"inertia_scale": 1.0},
    "no torque noise": {"torque_noise": 0.0},
    "no quantization": {"quantization": False},
    "no cogging, friction of the model": {"cogging": 0.0, "friction_scale": 1.0},
}


def floor(job: tuple[int, str]) -> tuple[str, np.ndarray, np.ndarray]:
    """(variant, largest |r| / growth (6,), largest |r| (6,)) of one free-motion run."""
    from prr_experiments.calibrate import residual_peaks

    seed, name = job
    return name, *residual_peaks(seed, VARIANTS[name])


def main(argv=None) -> int:
    """Command line: every variant over the same runs; one line each."""
    from tqdm import tqdm

    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--runs", type=int, default=24)
    a = ap.parse_args(argv)
    jobs = [(s, n) for n in VARIANTS for s in range(a.runs)]
    with mp.get_context("spawn").Pool(2) as pool:
        res = list(tqdm(pool.imap(floor, jobs), total=len(jobs), desc="free-motion runs"))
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
