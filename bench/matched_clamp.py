"""Probe: would a test matched to a clamping's signature detect slow clamps sooner?

    python bench/matched_clamp.py [--free 24] [--seeds 77 60606 2026 4242 9001] [--margin 1.9]

A hand squeezed in the elbow of chain i acts on the platform along the line A_i C_i (the
elbow angle depends on |C_i - A_i| only), so its detection residual is one known direction
per chain, w_i = (u_i, (C_i - x) x u_i) with u_i the unit vector from A_i to C_i, and at
the active joints tau = J_a^-T w_i (the residual tau_fast is J_a^-T F_fast). The probe
tests, besides the shipped six channels, the statistic

    s_i = S_i^T Sigma^-1 z / sqrt(S_i^T Sigma^-1 S_i),  z = tau_fast / (floor eps growth)

with S_i the signature scaled like z, Sigma the covariance of z in free motion, the floor
the shipped joint thresholds / 1.9 (the calibration's margin; s_i does not change with that
scale), and the growth that of the shipped joint channels (acceleration, joints near rest). Its threshold is ``--margin`` times the largest
s_i of ``--free`` free-motion runs (the calibration's seeds 0..), one-sided (a squeeze
opens the elbow). The clamp cases are those of ``bench/unseen_contacts.py`` for each seed,
run with the shipped reaction; the matched test only reads them, up to the shipped
detection (after it the reaction changes the run), from contact start; samples of the
approach where the matched test would have fired are counted (``matched_before_contact``,
false alarms). Prints per case the shipped and the matched detection delay (ms after
contact start; None: not at or before the shipped one) and the true force (N) at each, and
writes ``results/matched_clamp.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing as mp
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
MARGIN = 1.9
WARM = 50  # samples: the observer's start, as the calibration skips


def _record(scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
    """Per sample: true force (N), whitened residual z (3,), scaled signatures S (3, 3);
    and the planner's events (sample, kind)."""
    from prr_experiments.loop import InProcessLoop
    from prr_reaction.detection import ContactDetector
    from prr_reaction.planner import ReactionConfig

    loop = InProcessLoop(scenario)
    kin = loop.observer.kin
    shipped = ReactionConfig().detection
    floor = np.asarray(shipped.joint) / MARGIN
    unit = ContactDetector(dataclasses.replace(shipped, wrench=(1.0,) * 3, joint=(1.0,) * 3))
    unit.reset_time(loop.plant.dt)
    f, Z, S = [], [], []
    for _ in range(round(scenario.duration / loop.plant.dt)):
        xdd = loop.setpoint.xdd
        gt = loop.plant.ground_truth(loop_error=False)
        f.append(0.0 if gt.sensor is None else gt.sensor.magnitude)
        _, obs, _ = loop.step()
        scale = floor * unit.thresholds(obs.xd, xdd, obs.qd)[3:]
        unit.advance(xdd, obs.qd)
        cfg = kin.inverse(obs.x, check=False)
        u = cfg.C - cfg.A
        u /= np.linalg.norm(u, axis=1)[:, None]
        arm = cfg.C - obs.x[:2]
        w = np.column_stack([u, arm[:, 0] * u[:, 1] - arm[:, 1] * u[:, 0]])  # (chain, wrench)
        Ja = kin.chain_jacobians(cfg)[:, 0, :]  # dq_a,i/dx
        S.append(np.linalg.solve(Ja.T, w.T).T / scale)
        Z.append(np.asarray(obs.tau_fast) / scale)
    events = [(e.sample, e.kind) for e in loop.planner.events]
    return np.array(f), np.array(Z), np.array(S), events


def _free(seed: int):
    from prr_experiments.calibrate import free_motion_scenario

    _, Z, S, _ = _record(free_motion_scenario(seed, strategy="none"))
    return Z[WARM:], S[WARM:]


def _clamps(seed: int) -> list:
    sys.path.insert(0, str(HERE))
    from unseen_contacts import cases

    out = []
    for name, sc, speed, _ in cases(28, seed):
        if "clamp" in name:
            out.append((seed, name, speed, sc.partner.stiffness, *_record(sc)))
    return out


def statistic(Z: np.ndarray, S: np.ndarray, Sigma_inv: np.ndarray) -> np.ndarray:
    """s_i (n, 3) of whitened residuals Z (n, 3) and signatures S (n, chain, 3)."""
    num = np.einsum("nij,jk,nk->ni", S, Sigma_inv, Z)
    den = np.sqrt(np.einsum("nij,jk,nik->ni", S, Sigma_inv, S))
    return num / den


def main(argv=None) -> int:
    """Command line: free-motion floor, then the clamp cases; table and JSON."""
    from tqdm import tqdm

    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--free", type=int, default=24, help="free-motion runs (seeds 0..)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[77, 60606, 2026, 4242, 9001])
    ap.add_argument("--margin", type=float, default=MARGIN)
    ap.add_argument("--out", type=Path, default=Path("results/matched_clamp.json"))
    a = ap.parse_args(argv)
    with mp.get_context("spawn").Pool(2) as pool:
        free = list(tqdm(pool.imap(_free, range(a.free)), total=a.free, desc="free motion"))
        clamps = [
            c
            for cs in tqdm(pool.imap(_clamps, a.seeds), total=len(a.seeds), desc="clamp seeds")
            for c in cs
        ]
    Sigma_inv = np.linalg.inv(np.cov(np.concatenate([Z for Z, _ in free]).T))
    floor = np.max([statistic(Z, S, Sigma_inv).max(axis=0) for Z, S in free], axis=0)
    print(f"matched statistic, largest in {a.free} free-motion runs per chain: {floor.round(2)}")
    rows = []
    for seed, name, speed, k, f, Z, S, events in clamps:
        start = int(np.argmax(f > 0))
        shipped = next(s for s, kind in events if kind == "detection")
        s = statistic(Z, S, Sigma_inv)
        hit = np.nonzero((s[start : shipped + 1] >= a.margin * floor).any(axis=1))[0]
        early = np.nonzero((s[WARM:start] >= a.margin * floor).any(axis=1))[0]
        matched = int(hit[0]) + start if len(hit) else None
        rows.append(
            {
                "seed": seed,
                "case": name,
                "speed_m_s": speed,
                "k_N_mm": round(k / 1e3, 1),
                "target_ms": 40 if speed < 0.1 else 20,
                "shipped_ms": shipped - start,
                "shipped_f_N": round(float(f[shipped]), 1),
                "matched_ms": None if matched is None else matched - start,
                "matched_f_N": None if matched is None else round(float(f[matched]), 1),
                "matched_before_contact": len(early),
            }
        )
    cols = list(rows[0])
    print("| " + " | ".join(cols) + " |\n|" + "---|" * len(cols))
    for r in rows:
        print("| " + " | ".join(str(r[c]) for c in cols) + " |")
    late = [r for r in rows if r["shipped_ms"] > r["target_ms"]]
    fixed = [r for r in late if r["matched_ms"] is not None and r["matched_ms"] <= r["target_ms"]]
    print(f"\n{len(late)} of {len(rows)} clamps detected late by the shipped test; "
          f"the matched test would bring {len(fixed)} of them within the target")  # fmt: skip
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"floor": floor.tolist(), "margin": a.margin, "rows": rows}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
