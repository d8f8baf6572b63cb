"""``prr_bag plot``: contact force, F^_ext, pose and mode over time, with the contact markers."""

from __future__ import annotations

from pathlib import Path

from prr_bag.reader import series


def plot(bag: str | Path, output: str | Path | None = None) -> Path:
    """Plot a bag to PNG (default ``BAG/plot.png``): contact force, F^_ext, pose and mode
    with the contact markers; returns the file written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from prr_fts.fts import evaluate

    s = series(bag)
    contacts = evaluate(s["t_f"], s["f"], s["events"]) if len(s["t_f"]) else []
    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True, dpi=110)
    ax[0].plot(s["t_f"], s["f"], "k", label="contact force f_C (sensor)")
    ax[0].set_ylabel("N")
    for i, lab in enumerate(("F^_x (N)", "F^_y (N)", "M^_z (N m)")):
        ax[1].plot(s["t_F"], s["F"][:, i] if len(s["F"]) else [], label=lab)
    ax[1].set_ylabel("F^_ext")
    for i, lab in enumerate(("x", "y")):
        ax[2].plot(
            s["t_x_true"], s["x_true"][:, i] if len(s["x_true"]) else [], label=f"{lab} true"
        )
        ax[2].plot(
            s["t_x_est"],
            s["x_est"][:, i] if len(s["x_est"]) else [],
            "--",
            label=f"{lab} estimated",
        )
    ax[2].set_ylabel("m")
    ax[3].step(s["t_mode"], s["mode"], where="post", label="mode (0 normal, 1 reduced, 2 zero-g)")
    ax[3].set_ylabel("mode")
    ax[3].set_xlabel("simulated time (s)")
    for c in contacts:
        for a in ax:
            if c.detection is not None:
                a.axvline(c.detection, color="b", lw=0.8)
            if c.end is not None:
                a.axvline(c.end, color="g", lw=0.8)
        ax[0].plot([c.peak_time], [c.peak_force], "rv")
    for a in ax:
        a.legend(loc="upper left", fontsize=7)
        a.grid(alpha=0.3)
    title = "blue: detection, green: contact end"
    if contacts:
        c = contacts[0]
        title += f"; peak {c.peak_force:.1f} N"
        if c.duration is not None:
            title += f", contact {c.duration * 1e3:.0f} ms"
    ax[0].set_title(title)
    fig.tight_layout()
    out = Path(output or Path(bag) / "plot.png")
    fig.savefig(out)
    plt.close(fig)
    return out
