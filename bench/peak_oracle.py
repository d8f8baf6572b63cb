"""Where a low-speed collision's peak above v sqrt(k m_eff) comes from.

    python bench/peak_oracle.py [--seed 4242] [--cases 0,2,13] [--delays 0,2,4,6,8]

For unseen contacts of ``bench/unseen_contacts.py`` (same seed, same case numbers), each
case runs as shipped, and then switched to zero-g with friction compensation at contact
start plus d ms: a free robot from that sample on, an oracle no detector can beat. The
ratio peak / bound is printed for each. The ratio at d = 0 is the free robot's (partner
damping and the m_eff model); its growth with d is what the impedance adds while the task
runs on: its damping term resists the deceleration that the partner imposes.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import unseen_contacts

from prr_experiments.experiments import effective_mass
from prr_experiments.loop import InProcessLoop
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_msgs_py.commands import Mode
from prr_reaction.classifier import ContactClassifier


def peak_ratio(scenario, params, classifier, cut_ms: int | None) -> tuple[float, int | None]:
    """Peak contact force / v sqrt(k m_eff), and the detection delay (ms).

    ``cut_ms``: zero-g with friction compensation from contact start + this many samples
    (None: as shipped).
    """
    loop = InProcessLoop(scenario, params, classifier=classifier)
    k0 = bound = detected = None
    peak, k = 0.0, 0
    command = loop.controller.command
    loop.controller.zero_g_friction = True

    def free(q, qd, x, xd, xdd, impedance):
        if cut_ms is not None and k0 is not None and k >= k0 + cut_ms:
            impedance = dataclasses.replace(impedance, mode=Mode.ZERO_G)
        return command(q, qd, x, xd, xdd, impedance)

    loop.controller.command = free
    for k in range(round(scenario.duration / loop.plant.dt)):
        gt = loop.plant.ground_truth()
        if gt.sensor.magnitude > 0 and k0 is None and loop.plant.contacts:
            v, m = effective_mass(params, loop.plant, loop.plant.contacts)
            bound, k0 = v * math.sqrt(scenario.partner.stiffness * m), k
        peak = max(peak, gt.sensor.magnitude)
        if detected is None and k0 is not None and loop.planner.events:
            detected = k - k0
        loop.step()
    return peak / bound, detected


def main(argv=None) -> int:
    """Command line: print one line per case."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--seed", type=int, default=4242)
    ap.add_argument("--cases", default="0,2,13")
    ap.add_argument("--delays", default="0,2,4,6,8")
    a = ap.parse_args(argv)
    idx = [int(v) for v in a.cases.split(",")]
    delays = [int(v) for v in a.delays.split(",")]
    items = unseen_contacts.cases(max(idx) + 1, a.seed)
    params = load_params()
    clf = ContactClassifier.load(Kinematics(params))
    for i in idx:
        name, sc, speed, _ = items[i]
        shipped, detected = peak_ratio(sc, params, clf, None)
        cut = "  ".join(f"{d} ms: {peak_ratio(sc, params, clf, d)[0]:.3f}" for d in delays)
        print(
            f"{name} ({speed} m/s): shipped {shipped:.3f} (first planner event +{detected} ms); "
            f"zero-g at contact + {cut}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
