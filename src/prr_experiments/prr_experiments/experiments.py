"""The paper's section V experiments (SPEC section 6): runs, metrics, table, figures.

    python -m prr_experiments.experiments [--out results/experiments] [--graph-check]

The sweeps are in prr_experiments' config/experiments.yaml. Each run is a scenario YAML
(written to ``<out>/scenarios``) derived from a shipped base scenario. The derivation
moves the start so that contact comes after a short lead at full task speed. The run goes
through the in-process loop and is recorded to a bag (``<out>/bags``). It is then
evaluated by the FTS evaluator's core. ``--graph-check`` also runs one scenario per
experiment through the full ROS graph and compares the metrics with the in-process run.
Writes ``results.md`` and ``results.csv`` (ours beside the paper's) and figures redrawing
the paper's Figs. 8, 10 and 11.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np
import yaml

from prr_experiments.loop import InProcessLoop
from prr_fts.fts import ContactMetrics, evaluate
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_reaction.classifier import ContactClassifier
from prr_sim.contact import ClampObject
from prr_sim.plant import Plant
from prr_sim.scenario import Scenario, load_scenario, save_scenario

CONFIG = Path(__file__).resolve().parents[1] / "config" / "experiments.yaml"


@dataclasses.dataclass
class Run:
    """One experiment run and its results."""

    experiment: str
    case: str
    label: str
    scenario: Scenario
    contact: ContactMetrics | None = None
    t: np.ndarray | None = None
    f: np.ndarray | None = None
    approach_speed: float = math.nan
    m_eff: float = math.nan
    bound: float = math.nan
    monotonic: bool = False
    released: bool = False
    path: str = ""


def config_path() -> Path:
    """experiments.yaml: the source tree or the installed share directory."""
    if CONFIG.is_file():
        return CONFIG
    for parent in Path(__file__).resolve().parents:
        p = parent / "share" / "prr_experiments" / "config" / "experiments.yaml"
        if p.is_file():
            return p
    raise FileNotFoundError("experiments.yaml not found")


def _first_contact_pose(params, scenario: Scenario, steps: int = 600):
    """Where on the straight task path the partner is first touched (pose, unit dir)."""
    x0, x1 = scenario.start_pose, scenario.task.waypoints[-1]
    plant = Plant(
        params, dataclasses.replace(scenario.realism, quantization=False), scenario.partner
    )
    for s in np.linspace(0.0, 1.0, steps):
        x = x0 + s * (x1 - x0)
        plant.reset(x)
        if plant.contacts:
            return x
    raise ValueError(f"scenario {scenario.name}: the task never touches the contact partner")


def derive(
    params,
    base: Scenario,
    name: str,
    speed: float,
    strategy: str,
    k_reaction: float | None,
    lead: float,
):
    """A run's scenario: base partner and direction, start ``lead`` s before contact."""
    xc = _first_contact_pose(params, base)
    d = base.task.waypoints[-1] - base.start_pose
    u = d / np.linalg.norm(d[:2])
    accel = base.task.acceleration
    back = speed * lead + speed**2 / (2 * accel) + 0.002
    start, end = xc - u * back, xc + u * 0.08
    reaction = {"strategy": strategy}
    if k_reaction is not None:
        reaction["reaction_stiffness"] = [k_reaction * 1e3, k_reaction * 1e3, 85.0]
    task = dataclasses.replace(base.task, speed=speed, waypoints=end.reshape(1, 3))
    duration = round(lead + 2 * speed / accel + 0.6, 3)
    return dataclasses.replace(
        base, name=name, start_pose=start, task=task, reaction=reaction, duration=duration
    )


def expand(cfg: dict, params) -> list[Run]:
    """All runs of experiments.yaml."""
    runs = []
    lead = float(cfg.get("lead_time", 0.2))
    for exp, e in cfg["experiments"].items():
        for case, c in e["cases"].items():
            base = load_scenario(c["base"])
            for v in e["sweep"]["values"]:
                p = {"speed": c.get("speed", e.get("speed")), "k": e.get("reaction_stiffness"), **c}
                p[e["sweep"]["key"]] = v
                label = f"{e['sweep']['key']}={v}"
                name = f"{exp}__{case}__{e['sweep']['key']}_{v}"
                sc = derive(params, base, name, float(p["speed"]), p["strategy"], p.get("k"), lead)
                runs.append(Run(exp, case, label, sc))
    return runs


def effective_mass(params, plant: Plant, contact) -> tuple[float, float]:
    """(approach speed m/s, effective mass kg) of the robot at a contact's first sample.

    m_eff = 1 / (n^T J_C M_x^-1 J_C^T n) with n the contact normal and J_C the contact
    point's Jacobian (for a clamping: the relative Jacobian of the two jaws).
    """
    from prr_model.dynamics import Dynamics

    kin = plant.kin
    x = plant.ground_truth().pose
    cfg = kin.inverse(x, check=False)
    t = Dynamics(params, kin).terms(cfg, np.zeros(3))
    Minv = np.linalg.inv(t.M)

    first = contact[0]
    n = first.force / np.linalg.norm(first.force)
    J = plant.contact_jacobian(first, cfg)
    v = -float(n @ plant.point_velocity(first.body, first.point))
    if len(contact) == 2:  # clamping: relative motion of the two jaws
        J = J - plant.contact_jacobian(contact[1], cfg)
        v = -float(
            n
            @ (
                plant.point_velocity(first.body, first.point)
                - plant.point_velocity(contact[1].body, contact[1].point)
            )
        )
    m = 1.0 / float(n @ J @ Minv @ J.T @ n)
    return v, m


def execute(run: Run, params, classifier, bag_dir: Path | None) -> Run:
    """Run one scenario through the in-process loop; metrics, bound, bag."""
    loop = InProcessLoop(run.scenario, params, classifier=classifier)
    n = round(run.scenario.duration / loop.plant.dt)
    t, f, F, x_est = [], [], [], []
    partner = run.scenario.partner
    k_partner = partner.stiffness
    for _ in range(n):
        gt = loop.plant.ground_truth()
        if gt.sensor.magnitude > 0 and math.isnan(run.m_eff) and loop.plant.contacts:
            run.approach_speed, run.m_eff = effective_mass(params, loop.plant, loop.plant.contacts)
            run.bound = run.approach_speed * math.sqrt(k_partner * run.m_eff)
        t.append(loop.plant.time)
        f.append(gt.sensor.magnitude)
        _, obs, _ = loop.step()
        F.append(obs.F_ext)
        x_est.append(obs.x)
    run.t, run.f = np.array(t), np.array(f)
    events = [(e.sample * loop.plant.dt, e.kind) for e in loop.planner.events]
    contacts = evaluate(run.t, run.f, events, loop.plant.dt, partner.body_region)
    run.contact = contacts[0] if contacts else None
    c = run.contact
    if c is not None and c.end is not None:
        i_peak, i_end = round(c.peak_time / 1e-3), round(c.end / 1e-3)
        seg = run.f[i_peak : i_end + 1]
        run.monotonic = bool(np.all(np.diff(seg) <= 1e-9))
        run.released = bool(np.all(run.f[i_end:] == 0.0))
    if bag_dir is not None:
        from prr_bag.loop_bag import write_loop_bag

        run.path = str(bag_dir / run.scenario.name)
        write_loop_bag(run.path, run.t, run.f, np.array(F), np.array(x_est), events)
    return run


END_AFTER_DETECTION = 0.080  # s: contact ended after detection
END_AFTER_START = 0.130  # s: contact ended after it started


def detection_target(speed: float) -> float:
    """Detection delay target (s): 40 ms below 0.10 m/s, else 20 ms."""
    return 0.040 if speed < 0.10 - 1e-9 else 0.020


def peak_limit(bound: float, clamp: bool) -> float:
    """Peak force target (N): 1.1 v sqrt(k m_eff) for collisions, at least 60 N for clamps."""
    return max(60.0, 1.1 * bound) if clamp else 1.1 * bound


def _ms(v):
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v * 1e3:.0f}"


def table(runs: list[Run], cfg: dict) -> tuple[str, list[dict]]:
    """Markdown table and CSV rows, ours beside the paper's."""
    rows = []
    for r in runs:
        c = r.contact
        paper = cfg["experiments"][r.experiment].get("paper", {})
        clamp = isinstance(r.scenario.partner, ClampObject)
        det_target = detection_target(r.scenario.task.speed)
        det_ok = c is not None and c.detection_delay is not None and c.detection_delay <= det_target
        end_ok = (
            c is not None
            and c.end_after_detection is not None
            and c.end_after_detection <= END_AFTER_DETECTION
            and c.duration <= END_AFTER_START
        )
        peak_ok = c is not None and c.peak_force <= peak_limit(r.bound, clamp)
        rows.append(
            {
                "experiment": r.experiment,
                "case": r.case,
                "setting": r.label,
                "strategy": r.scenario.reaction["strategy"],
                "speed_m_s": r.scenario.task.speed,
                "k_contact_N_mm": r.scenario.partner.stiffness / 1e3,
                "m_eff_kg": round(r.m_eff, 3),
                "bound_N": round(r.bound, 1),
                "peak_N": round(c.peak_force, 1) if c else "",
                "detect_ms": _ms(c.detection_delay) if c else "",
                "end_after_detect_ms": _ms(c.end_after_detection) if c else "",
                "end_after_reaction_ms": _ms(c.end_after_reaction) if c else "",
                "duration_ms": _ms(c.duration) if c else "",
                "released": r.released,
                "monotonic_after_peak": r.monotonic,
                "iso_limit_N": c.iso_transient_limit if c else "",
                "below_iso": c.below_iso if c else "",
                "detect_target_ms": round(det_target * 1e3),
                "detect_ok": det_ok,
                "end_ok": end_ok,
                "peak_ok": peak_ok,
                "targets_met": "baseline, no reaction"
                if r.scenario.reaction["strategy"] == "none"
                else bool(
                    det_ok and end_ok and peak_ok and r.released and (c.below_iso if c else False)
                ),
                "paper": paper.get(r.case, paper.get("all", "")),
            }
        )
    head = list(rows[0])
    md = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    md += ["| " + " | ".join(str(row[h]) for h in head) + " |" for row in rows]
    return "\n".join(md), rows


PAPER_FIGURES = {
    # The paper's reported values (section V-B, V-C), drawn into our redrawn figures.
    # "after_reaction": s after the reaction start; "since_contact": s since contact start;
    # "force": N. Keys: experiment, then case ("*" any case) with labelled values.
    "strategy_collision": {
        "platform": [
            ("after_reaction", 0.034, "paper: ZG ends 34 ms after reaction start"),
            ("after_reaction", 0.074, "paper: RM ends 74 ms after reaction start"),
            ("force", 50.0, "paper: f_max 50 N (shown collision)"),
        ]
    },
    "strategy_clamping": {
        "*": [("after_reaction", 0.110, "paper: SO, RM, RM+SO end < 110 ms")],
    },
    "stiffness": {
        "platform": [
            ("force", 70.0, "paper: peak <= 70 N"),
            ("since_contact", 0.055, "paper: softest ends 55 ms"),
            ("since_contact", 0.100, "paper: stiffest ends 100 ms"),
        ],
        "link2": [
            ("since_contact", 0.055, "paper: softest ends 55 ms"),
            ("since_contact", 0.100, "paper: stiffest ends 100 ms"),
        ],
        "clamp": [
            ("since_contact", 0.055, "paper: softest ends 55 ms"),
            ("since_contact", 0.100, "paper: stiffest ends 100 ms"),
        ],
    },
    "velocity": {
        "platform": [
            ("since_contact", 0.040, "paper: detected < 40 ms"),
            ("since_contact", 0.090, "paper: ended < 90 ms"),
        ],
        "link1": [("force", 30.0, "paper: peak 30 N")],
        "link2": [("force", 60.0, "paper: peak 60 N")],
        "clamp": [("force", 60.0, "paper: peak 60 N")],
        "*": [("since_contact", 0.130, "paper: all ended < 130 ms")],
    },
}
FIGURES = {  # file: (the paper's figure, experiments drawn)
    "fig8_strategies": ("Fig. 8", ["strategy_collision", "strategy_clamping"]),
    "fig10_stiffness": ("Fig. 10", ["stiffness"]),
    "fig11_velocity": ("Fig. 11", ["velocity"]),
}
SWEEP_UNITS = {"k": "N/mm", "speed": "m/s", "strategy": ""}
WINDOW = (-0.010, 0.160)  # s around contact start shown


def paper_values(experiment: str, case: str) -> list[tuple[str, float, str]]:
    """The paper's values drawn into the panel of ``case`` of ``experiment``."""
    table = PAPER_FIGURES.get(experiment, {})
    kind = "clamp" if case.startswith("clamp") else case
    return [*table.get(case, table.get(kind, [])), *table.get("*", [])]


def figures(runs: list[Run], out: Path) -> list[Path]:
    """Redraw the paper's Figs. 8 (strategies), 10 (stiffness) and 11 (velocity).

    Per case a panel of the contact force over time since contact start, one curve per
    swept value, detection (blue dot) and contact end (green square) marked, and the paper's
    reported values as dashed grey lines (``PAPER_FIGURES``). The clamping strategies are
    normalised to each run's peak, as in the paper's Fig. 8b.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for name, (paper_fig, exps) in FIGURES.items():
        panels = [
            (e, c) for e in exps for c in dict.fromkeys(r.case for r in runs if r.experiment == e)
        ]
        if not panels:
            continue
        ncol = min(4, len(panels))
        nrow = math.ceil(len(panels) / ncol)
        fig, axes = plt.subplots(
            nrow, ncol, figsize=(3.6 * ncol, 3.0 * nrow), dpi=110, squeeze=False
        )
        for ax in axes.flat[len(panels) :]:
            ax.set_visible(False)
        for ax, (e, case) in zip(axes.flat, panels, strict=False):
            norm = e == "strategy_clamping"
            mine = [r for r in runs if r.experiment == e and r.case == case and r.contact]
            colors = plt.cm.viridis(np.linspace(0.0, 0.85, max(len(mine), 1)))
            reactions = []
            for r, color in zip(mine, colors, strict=True):
                c = r.contact
                scale = max(c.peak_force, 1e-9) if norm else 1.0
                sel = (r.t >= c.start + WINDOW[0]) & (r.t <= c.start + WINDOW[1])
                key, value = r.label.split("=")
                unit = SWEEP_UNITS.get(key, "")
                ax.plot(
                    (r.t[sel] - c.start) * 1e3,
                    r.f[sel] / scale,
                    color=color,
                    label=f"{value} {unit}".strip(),
                )
                if c.detection is not None:
                    f_det = np.interp(c.detection, r.t, r.f) / scale
                    ax.plot([(c.detection - c.start) * 1e3], [f_det], "o", color="b", ms=4)
                if c.end is not None:
                    ax.plot([(c.end - c.start) * 1e3], [0.0], "s", color="g", ms=4)
                if c.reaction_start is not None:
                    reactions.append(c.reaction_start - c.start)
            for kind, value, text in paper_values(e, case):
                if kind == "force":
                    if not norm:
                        ax.axhline(value, color="0.4", ls="--", lw=0.9)
                        ax.annotate(
                            text,
                            (WINDOW[0] * 1e3 + 2.0, value),
                            fontsize=6,
                            ha="left",
                            va="bottom",
                            color="0.3",
                        )
                    continue
                if kind == "after_reaction":
                    if not reactions:
                        continue
                    value = float(np.median(reactions)) + value
                ax.axvline(value * 1e3, color="0.4", ls="--", lw=0.9)
                ax.annotate(
                    text,
                    (value * 1e3, 0.03),
                    xycoords=("data", "axes fraction"),
                    fontsize=6,
                    rotation=90,
                    ha="right",
                    va="bottom",
                    color="0.3",
                )
            ax.set_xlim(WINDOW[0] * 1e3, WINDOW[1] * 1e3)
            ax.set_title(f"{e.replace('_', ' ')}: {case}", fontsize=9)
            ax.set_xlabel("time since contact start (ms)", fontsize=8)
            ax.set_ylabel("f_C / f_C,max" if norm else "f_C (N)", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=6, loc="upper right")
        fig.suptitle(
            f"ours, drawn like the paper's {paper_fig}\nblue dot: detection and reaction start, "
            "green square: contact end, dashed grey: the paper's reported values",
            fontsize=8,
        )
        fig.tight_layout()
        p = out / f"{name}.png"
        fig.savefig(p)
        plt.close(fig)
        paths.append(p)
    return paths


def graph_check(runs: list[Run], out: Path) -> list[dict]:
    """Run one scenario per experiment through the ROS graph; compare the metrics."""
    from tqdm import tqdm

    from prr_bringup.bringup import run_graph
    from prr_bringup.graph import load_graph

    checks = []
    for exp in tqdm(
        list(dict.fromkeys(r.experiment for r in runs)), desc="graph runs", disable=None
    ):
        r = next(x for x in runs if x.experiment == exp)
        yaml_path = out / "scenarios" / f"{r.scenario.name}.yaml"
        json_path = out / "graph" / f"{r.scenario.name}.json"
        json_path.parent.mkdir(parents=True, exist_ok=True)
        specs = load_graph(str(yaml_path), {"fts_evaluator": {"output_json": str(json_path)}})
        code = run_graph(specs, quiet=True, timeout=600)
        g = json.loads(json_path.read_text())["contacts"][0] if json_path.exists() else None
        mine = r.contact.as_dict()
        same = g is not None and all(
            (g[k] is None and mine[k] is None)
            or (g[k] is not None and mine[k] is not None and abs(g[k] - mine[k]) < 1e-9)
            for k in ("start", "detection", "reaction_start", "end", "peak_force")
        )
        checks.append(
            {
                "run": r.scenario.name,
                "graph_exit": code,
                "graph": g,
                "in_process": mine,
                "match": same,
            }
        )
    return checks


def main(argv=None) -> int:
    """Command line: run everything, write table and figures."""
    from tqdm import tqdm

    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", type=Path, default=Path("results/experiments"))
    ap.add_argument(
        "--graph-check",
        action="store_true",
        help="also run one scenario per experiment in the ROS graph",
    )
    ap.add_argument("--no-bags", action="store_true")
    a = ap.parse_args(argv)
    t0 = time.monotonic()
    params = load_params()
    cfg = yaml.safe_load(config_path().read_text())
    runs = expand(cfg, params)
    (a.out / "scenarios").mkdir(parents=True, exist_ok=True)
    for r in runs:
        save_scenario(r.scenario, a.out / "scenarios" / f"{r.scenario.name}.yaml")
    clf = ContactClassifier.load(Kinematics(params))
    bags = None if a.no_bags else a.out / "bags"
    if bags is not None:
        import shutil

        shutil.rmtree(bags, ignore_errors=True)
        bags.mkdir(parents=True)
    for r in tqdm(runs, desc="experiment runs", disable=None):
        execute(r, params, clf, bags)
    md, rows = table(runs, cfg)
    with open(a.out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    figs = figures(runs, a.out)
    checks = graph_check(runs, a.out) if a.graph_check else []
    missed = [
        f"{r['experiment']}/{r['case']}/{r['setting']}" for r in rows if r["targets_met"] is False
    ]
    summary = [
        "# Experiments (paper section V) - our results beside the paper's",
        "",
        f"{len(runs)} runs in {time.monotonic() - t0:.0f} s wall; figures: {', '.join(p.name for p in figs)}.",
        "Targets per run: detection <= 20 ms after contact start (<= 40 ms below 0.10 m/s), contact",
        "end <= 80 ms after detection and <= 130 ms after its start, released, peak <= 1.1 v sqrt(k m_eff)",
        "(collisions) or <= max(60 N, 1.1 v sqrt(k m_eff)) (clamping), peak below the ISO/TS 15066",
        "transient limit. `bound_N` = v sqrt(k m_eff) with v the approach speed",
        "of the contact point and m_eff the robot's effective mass in the contact direction (from M_x).",
        "",
        md,
        "",
        f"Targets missed: {', '.join(missed) if missed else 'none'}.",
    ]
    if checks:
        summary += ["", "## ROS graph vs in-process loop", ""]
        summary += [
            f"- {c['run']}: graph exit {c['graph_exit']}, metrics identical: {c['match']}"
            for c in checks
        ]
        (a.out / "graph_check.json").write_text(json.dumps(checks, indent=2))
    (a.out / "results.md").write_text("\n".join(summary) + "\n")
    print("\n".join(summary))
    return 0 if not checks or all(c["match"] for c in checks) else 1


if __name__ == "__main__":
    raise SystemExit(main())
