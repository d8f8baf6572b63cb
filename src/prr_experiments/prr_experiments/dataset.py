"""Training data for the collision/clamping classifiers, from the in-process loop (no ROS).

For each robot configuration (a start pose) the generator makes contact cases: a
collision on each of the 7 bodies (platform, links 1 and 2 of every chain) with an
obstacle placed in the way of a random motion; head-on platform hits while the platform
moves toward a base joint A_i (their line of action runs near the chain's line A_i C_i,
as a clamping's does); and clampings at the 3 elbows with an object squeezed between
link 1 and link 2 while the task closes that elbow. Contact points, directions, speeds
(0.05-0.42 m/s) and stiffness (10-100 N/mm) vary; realism is on and its seed varies.

Each case runs with the planner reacting (retraction, the reaction every strategy starts
with before the class is known) and its detection; the raw inputs of the classifier
(:data:`prr_reaction.classifier.RAW_NAMES`) are kept for the ``PRE`` samples before
detection and the ``WINDOW`` samples after it, with ``since`` = sample - detection sample, and
the labels (paper III-C, at the samples the planner reads).

    python -m prr_experiments.dataset --out results/classifier/dataset.npz
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import math
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np

from prr_experiments.loop import InProcessLoop
from prr_model.kinematics import BodyPoint, Kinematics
from prr_model.params import load_params
from prr_reaction.classifier import RAW_NAMES
from prr_reaction.task import Task
from prr_sim.contact import ClampObject, Obstacle, clamp_center
from prr_sim.plant import Realism
from prr_sim.scenario import Scenario

BODIES = ("platform", *[f"chain{i + 1}_link{j}" for i in range(3) for j in (1, 2)])
N_CONFIGS = 30  # configurations(n) draws in sequence: the first poses stay as n grows
TRAIN_CONFIGS = tuple(range(24))  # training and model selection (cross-validation)
TEST_CONFIGS = tuple(range(24, 30))  # never used before the final test of the chosen model
WINDOW = 20  # samples kept after detection
PRE = 6  # samples kept before detection (the lagged feature sets look back to them)


@dataclasses.dataclass(frozen=True)
class Case:
    """One contact run: its configuration, label and scenario."""

    config: int
    index: int
    body: str  # a robot body for collisions, "clampN" for a clamping at chain N
    scenario: Scenario
    head_on: bool = False  # a platform hit toward a base joint
    extra: bool = False  # an added link-2 collision of a training configuration

    @property
    def clamping(self) -> bool:
        """True for a clamping case."""
        return self.body.startswith("clamp")

    @property
    def chain(self) -> int:
        """Chain 0-2 of the contact, -1 for the platform."""
        if self.body == "platform":
            return -1
        return int(self.body[5]) - 1


def configurations(n: int = N_CONFIGS, seed: int = 2023) -> np.ndarray:
    """n start poses (n, 3), drawn in the inner 75 % of the workspace."""
    return Kinematics(load_params()).random_poses(n, np.random.default_rng(seed), margin=0.75)


def _scenario(name, start, waypoint, speed, partner, seed, duration) -> Scenario:
    task = Task(
        waypoints=np.asarray(waypoint, dtype=float).reshape(1, 3),
        speed=float(speed),
        angular_speed=math.radians(60.0),
        acceleration=2.0,
        jerk=100.0,
    )
    realism = dataclasses.replace(Realism(), seed=int(seed))
    return Scenario(
        name, np.asarray(start, dtype=float), task, partner, realism, {"strategy": "none"}, duration
    )


def collision_case(kin: Kinematics, x0, body: str, rng, config: int, index: int) -> Case | None:
    """A collision of ``body`` with an obstacle in the path of a random motion from x0."""
    p = kin.params
    cfg = kin.inverse(x0)
    speed = rng.uniform(0.05, 0.42)
    gap = rng.uniform(0.002, 0.01)
    radius = rng.uniform(0.02, 0.06)
    stiffness = rng.uniform(10e3, 100e3)
    for _ in range(50):
        u = rng.normal(size=2)
        u /= np.linalg.norm(u)
        if body == "platform":
            theta = math.atan2(u[1], u[0]) + rng.uniform(-1.0, 1.0)
            e = np.array([math.cos(theta), math.sin(theta)])
            along = float(e @ u)
            if along < 0.5:
                continue
            centre = x0[:2] + e * (p.platform_contact_radius + radius + gap)
        else:
            chain, link = int(body[5]) - 1, body[-5:]
            length = (kin.l1 if link == "link1" else kin.l2)[chain]
            s = rng.uniform(0.3, 0.95) * length
            pt = BodyPoint(link, chain, (s, 0.0))
            vp = kin.point_jacobian_x(cfg, pt) @ np.array([u[0], u[1], 0.0])
            base = cfg.A[chain] if link == "link1" else cfg.B[chain]
            tip = cfg.B[chain] if link == "link1" else cfg.C[chain]
            e_l = (tip - base) / np.linalg.norm(tip - base)
            n = np.array([-e_l[1], e_l[0]])
            along = float(vp @ n)
            if abs(along) < 0.4:
                continue
            centre = kin.point_position(cfg, pt) + math.copysign(1.0, along) * n * (
                p.link_radius + radius + gap
            )
            along = abs(along)
        travel = gap / along + 0.08
        wp = np.array([x0[0] + u[0] * travel, x0[1] + u[1] * travel, x0[2]])
        if not kin.in_workspace(wp):
            continue
        obs = Obstacle(center=tuple(centre), radius=radius, stiffness=stiffness, bodies=(body,))
        duration = min(1.5, 0.15 + gap / (along * speed) + 0.35)
        sc = _scenario(
            f"cfg{config}_{body}_{index}", x0, wp, speed, obs, 1000 * config + index, duration
        )
        return Case(config, index, body, sc)
    return None


def clamp_case(kin: Kinematics, x0, chain: int, rng, config: int, index: int) -> Case | None:
    """A clamping at ``chain``: an object on link 1 near the elbow, the task closes it."""
    p = kin.params
    cfg = kin.inverse(x0)
    J = kin.chain_jacobians(cfg)
    grad = J[chain, 1, :2]
    for _ in range(50):
        s = rng.uniform(0.06, 0.2)
        gap_target = rng.uniform(0.002, 0.008)
        phi1 = kin.psi[chain] + cfg.qa[chain]

        def gap(R, s=s, phi1=phi1):
            c, _ = clamp_center(
                ClampObject(chain, s, R),
                cfg.A[chain],
                cfg.B[chain],
                phi1,
                p.link_radius,
                p.elbow_sign,
            )
            a, b = cfg.B[chain], cfg.C[chain]
            t = np.clip(np.dot(c - a, b - a) / np.dot(b - a, b - a), 0, 1)
            return float(np.linalg.norm(c - (a + t * (b - a)))) - R - p.link_radius

        lo, hi = 0.008, 0.06
        if not gap(lo) > gap_target > gap(hi):
            continue
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if gap(mid) > gap_target else (lo, mid)
        R = 0.5 * (lo + hi)
        ang = math.atan2(grad[1], grad[0]) + rng.uniform(-0.8, 0.8)
        u = np.array([math.cos(ang), math.sin(ang)])
        travel = 0.08
        wp = np.array([x0[0] + u[0] * travel, x0[1] + u[1] * travel, x0[2]])
        if not kin.in_workspace(wp):
            continue
        speed = rng.uniform(0.05, 0.42)
        obj = ClampObject(chain, s, R, stiffness=rng.uniform(40e3, 100e3))
        rate = max(float(grad @ u), 0.2)  # rad/m: how fast the elbow closes along u
        duration = min(1.5, 0.15 + gap_target / (s * rate * speed) + 0.4)
        sc = _scenario(
            f"cfg{config}_clamp{chain + 1}_{index}",
            x0,
            wp,
            speed,
            obj,
            1000 * config + 500 + index,
            duration,
        )
        return Case(config, index, f"clamp{chain + 1}", sc)
    return None


def head_on_case(kin: Kinematics, x0, chain: int, rng, config: int, index: int) -> Case | None:
    """A platform hit while the platform moves toward base joint A_chain (within 0.15 rad)."""
    p = kin.params
    cfg = kin.inverse(x0)
    for _ in range(50):
        a = cfg.A[chain] - x0[:2]
        theta = math.atan2(a[1], a[0]) + rng.uniform(-0.15, 0.15)
        e = np.array([math.cos(theta), math.sin(theta)])
        speed = rng.uniform(0.05, 0.42)
        gap = rng.uniform(0.002, 0.01)
        radius = rng.uniform(0.02, 0.06)
        stiffness = rng.uniform(10e3, 100e3)
        centre = x0[:2] + e * (p.platform_contact_radius + radius + gap)
        wp = np.array([x0[0] + e[0] * (gap + 0.08), x0[1] + e[1] * (gap + 0.08), x0[2]])
        if not kin.in_workspace(wp):
            continue
        obs = Obstacle(
            center=tuple(centre), radius=radius, stiffness=stiffness, bodies=("platform",)
        )
        duration = min(1.5, 0.15 + gap / speed + 0.35)
        sc = _scenario(
            f"cfg{config}_headon{chain + 1}_{index}",
            x0,
            wp,
            speed,
            obs,
            1000 * config + index,
            duration,
        )
        return Case(config, index, "platform", sc, head_on=True)
    return None


def make_cases(
    collisions_per_body: int = 3,
    clamps_per_chain: int = 7,
    head_on_per_chain: int = 3,
    extra_link2_per_chain: int = 4,
    seed: int = 7,
) -> list[Case]:
    """All cases of all configurations (deterministic). Every configuration has the same
    mix; training configurations also get ``extra_link2_per_chain`` more link-2
    collisions per chain (the class the classifier confuses with a clamping), marked
    ``extra``: training may use them, no score counts them."""
    kin = Kinematics(load_params())
    cases = []
    for c, x0 in enumerate(configurations()):
        rng = np.random.default_rng(seed + c)
        idx = 0
        for body in BODIES:
            for _ in range(collisions_per_body):
                case = collision_case(kin, x0, body, rng, c, idx)
                idx += 1
                if case is not None:
                    cases.append(case)
        for chain in range(3):
            for _ in range(clamps_per_chain):
                case = clamp_case(kin, x0, chain, rng, c, idx)
                idx += 1
                if case is not None:
                    cases.append(case)
        rng = np.random.default_rng(seed + 1000 + c)  # the other cases' draws stay as they were
        idx = 900
        for chain in range(3):
            for _ in range(head_on_per_chain):
                case = head_on_case(kin, x0, chain, rng, c, idx)
                idx += 1
                if case is not None:
                    cases.append(case)
        if c not in TRAIN_CONFIGS:
            continue
        rng = np.random.default_rng(seed + 2000 + c)
        idx = 950
        for chain in range(3):
            for _ in range(extra_link2_per_chain):
                case = collision_case(kin, x0, f"chain{chain + 1}_link2", rng, c, idx)
                idx += 1
                if case is not None:
                    cases.append(dataclasses.replace(case, extra=True))
    return cases


def run_case(case: Case) -> dict:
    """Run one case with the planner retracting; the raw rows from ``PRE`` samples before
    detection to ``WINDOW`` samples after it (none if the contact is not detected)."""
    sc = dataclasses.replace(case.scenario, reaction={"strategy": "retraction"})
    loop = InProcessLoop(sc)
    rows, k_det, before = [], None, collections.deque(maxlen=PRE)
    for k in range(round(sc.duration / loop.plant.dt)):
        _, obs, _ = loop.step()
        cur = np.concatenate([obs.F_ext, obs.F_fast, obs.x, obs.xd])
        if k_det is None and loop.planner.events and loop.planner.events[0].kind == "detection":
            k_det = k
            n = len(before)
            rows += [np.concatenate([r, [i - n]]) for i, r in enumerate(before)]
        if k_det is not None:
            if k - k_det > WINDOW:
                break
            rows.append(np.concatenate([cur, [k - k_det]]))
        before.append(cur)
    X = np.array(rows).reshape(-1, len(RAW_NAMES) + 1)
    return {
        "X": X[:, :-1],
        "since_detection": X[:, -1].astype(int),
        "clamping": np.full(len(X), int(case.clamping)),
        "chain": np.full(len(X), case.chain),
        "config": np.full(len(X), case.config),
        "case": np.full(len(X), 1000 * case.config + case.index),
        "body": np.array([case.body] * len(X)),
        "head_on": np.full(len(X), case.head_on),
        "extra": np.full(len(X), case.extra),
    }


def generate(out: Path, workers: int = 2) -> dict:
    """Generate the whole data set and save it as ``out`` (npz)."""
    from tqdm import tqdm

    cases = make_cases()
    t0 = time.monotonic()
    with mp.get_context("spawn").Pool(workers) as pool:
        parts = list(
            tqdm(
                pool.imap(run_case, cases, chunksize=2),
                total=len(cases),
                desc="contact runs",
                disable=None,
            )
        )
    data = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    data["raw_names"] = np.array(RAW_NAMES)
    data["generation_seconds"] = np.array(time.monotonic() - t0)
    data["n_cases"] = np.array(len(cases))
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out, **data)
    return data


def main(argv=None) -> None:
    """Command line: generate the data set."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", type=Path, default=Path("results/classifier/dataset.npz"))
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    d = generate(a.out, a.workers)
    print(
        f"{len(d['X'])} samples from {len(np.unique(d['case']))} of {int(d['n_cases'])} "
        f"contact runs detected, in {float(d['generation_seconds']):.0f} s "
        f"({int(d['clamping'].sum())} clamping) -> {a.out}"
    )


if __name__ == "__main__":
    main()
