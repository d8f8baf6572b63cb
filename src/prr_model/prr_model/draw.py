"""Top view of the robot drawn from the model (matplotlib), for docs and plots.

``python -m prr_model.draw --out docs/robot.png`` redraws the README picture.
"""

from __future__ import annotations

import argparse

import numpy as np

from prr_model.kinematics import Kinematics
from prr_model.params import RobotParams, load_params


def draw_robot(ax, params: RobotParams, x, obstacles=(), annotate: bool = True, alpha: float = 1.0):
    """Draw the robot at platform pose ``x`` (m, m, rad) on a matplotlib axis."""
    from matplotlib.patches import Circle, Polygon

    kin = Kinematics(params)
    cfg = kin.inverse(np.asarray(x, dtype=float), check=False)
    lw = 2.0 * params.link_radius * 72 / 0.0254 / 40  # roughly to scale on a 0.1 m grid
    for i in range(3):
        A, B, C = cfg.A[i], cfg.B[i], cfg.C[i]
        ax.plot(
            *zip(A, B, strict=True), color="#1f4e9c", lw=lw, solid_capstyle="round", alpha=alpha
        )
        ax.plot(
            *zip(B, C, strict=True),
            color="#e69a1a",
            lw=lw * 0.8,
            solid_capstyle="round",
            alpha=alpha,
        )
        ax.add_patch(Circle(A, 0.035, color="k", alpha=alpha))
        ax.add_patch(Circle(B, 0.018, facecolor="w", edgecolor="k", alpha=alpha, zorder=3))
        ax.add_patch(Circle(C, 0.012, facecolor="w", edgecolor="k", alpha=alpha, zorder=4))
        if annotate:
            ax.annotate(
                f"A{i + 1} (active)", A, textcoords="offset points", xytext=(6, -14), fontsize=8
            )
            ax.annotate(f"elbow {i + 1}", B, textcoords="offset points", xytext=(6, 6), fontsize=8)
    ax.add_patch(
        Circle(
            cfg.x[:2],
            params.platform_contact_radius,
            facecolor="#bbbbbb",
            edgecolor="k",
            alpha=0.6 * alpha,
        )
    )
    ax.add_patch(
        Polygon(cfg.C, closed=True, facecolor="#777777", edgecolor="k", alpha=alpha, zorder=2)
    )
    e = np.array([np.cos(cfg.x[2]), np.sin(cfg.x[2])])
    ax.arrow(*cfg.x[:2], *(0.08 * e), width=0.004, color="r", zorder=5)
    for c, r in obstacles:
        ax.add_patch(Circle(c, r, facecolor="#d66", edgecolor="k", alpha=0.8))
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return cfg


def main(argv=None) -> None:
    """Write the README picture."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="docs/robot.png")
    ap.add_argument(
        "--pose", type=float, nargs=3, default=[0.0, 0.0, 0.0], help="x m, y m, x_r deg"
    )
    a = ap.parse_args(argv)
    p = load_params()
    fig, ax = plt.subplots(figsize=(6, 6), dpi=110)
    pose = np.array([a.pose[0], a.pose[1], np.deg2rad(a.pose[2])])
    draw_robot(ax, p, pose)
    ws = plt.Circle((0, 0), p.max_translation, fill=False, ls="--", color="g")
    ax.add_patch(ws)
    ax.annotate(
        "experiment workspace |x_t| <= 0.35 m",
        (0.0, -p.max_translation),
        xytext=(-0.3, -0.45),
        fontsize=8,
    )
    ax.set_xlim(-0.85, 0.85)
    ax.set_ylim(-0.85, 0.85)
    ax.grid(alpha=0.3)
    ax.set_title(
        f"{p.name}: planar 3-RRR parallel robot at x = ({a.pose[0]}, {a.pose[1]}, {a.pose[2]} deg)"
    )
    fig.tight_layout()
    fig.savefig(a.out)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
