"""``prr_bag animate BAG -o run.gif``: the run of a bag as an animation (GIF, or MP4 with ffmpeg).

Each frame draws :func:`prr_viz.markers.scene` of the latest samples at its simulated time,
the same shapes the visualizer sends to RViz: the robot (from the joint states, else the
platform pose), the contact partner (``--scenario``), the estimated line of action and force,
the classified clamping chain, the desired pose and the reaction target. Below it, the contact
force and |f^| over the whole run with the planner's events and a bar at the frame's time.
matplotlib.animation writes the file (PillowWriter for GIF, FFMpegWriter for MP4).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from prr_bag.reader import read_bag, series
from prr_model.kinematics import Kinematics
from prr_model.params import load_params
from prr_msgs_py import convert, topics
from prr_viz import markers

FPS = 15
SPEED = 0.2  # simulated s per wall s of the animation
MAX_FRAMES = 240
VIEW = 0.85  # m: half width of the robot view around the world origin


@dataclasses.dataclass
class Track:
    """One signal of the bag: header stamps ``t`` (s, sorted) and their values."""

    t: np.ndarray
    values: list

    def at(self, time: float, before: bool = False):
        """The newest value stamped at or (``before``: strictly) before ``time`` (s), or None."""
        i = int(np.searchsorted(self.t, time, side="left" if before else "right")) - 1
        return self.values[i] if i >= 0 else None


def _track(items: list[tuple[int, object]]) -> Track:
    items = sorted(items, key=lambda it: it[0])
    return Track(np.array([s * 1e-9 for s, _ in items]), [v for _, v in items])


@dataclasses.dataclass
class Run:
    """What an animation shows, read from a bag (times in s, SI values)."""

    joints: Track  # q (6,) in JOINT_NAMES order
    pose: Track  # platform pose (3,), when there are no joint states
    wrench: Track  # F^_ext (3,)
    classification: Track  # markers.Classification
    setpoint: Track  # (x_d (3,), mode)
    events: Track  # (kind, target pose (3,) or None)
    t_f: np.ndarray
    f: np.ndarray  # contact force magnitude (N) at t_f
    t_est: np.ndarray
    F: np.ndarray  # F^_ext (n, 3) at t_est

    @property
    def span(self) -> tuple[float, float]:
        """First and last stamp of the robot's state (s)."""
        t = self.joints.t if len(self.joints.t) else self.pose.t
        if not len(t):
            raise ValueError("the bag holds neither joint states nor a platform pose")
        return float(t[0]), float(t[-1])


def _decoded(msgs, decode) -> list:
    out = []
    for _, m in msgs:
        try:
            out.append(decode(m))
        except convert.MessageError:
            continue
    return out


def load_run(bag: str | Path) -> Run:
    """The animated signals of a bag; topics it lacks are empty tracks."""
    s = series(bag)
    msgs = read_bag(
        bag,
        [
            topics.JOINT_STATES,
            topics.CLASSIFICATION,
            topics.DESIRED_TRAJECTORY,
            topics.PLANNER_EVENTS,
        ],
    )
    joints = _decoded(
        msgs.get(topics.JOINT_STATES, []), lambda m: convert.joint_state_from_msg(m)[:2]
    )
    cls = _decoded(
        msgs.get(topics.CLASSIFICATION, []),
        lambda m: (lambda c: (c[0], markers.Classification(*c[1:])))(
            convert.classification_from_msg(m)
        ),
    )

    def setpoint(m):
        stamp, x, _, _, imp = convert.setpoint_from_msg(m)
        return stamp, (x, imp[0])

    sp = _decoded(msgs.get(topics.DESIRED_TRAJECTORY, []), setpoint)
    ev = _decoded(
        msgs.get(topics.PLANNER_EVENTS, []),
        lambda m: (lambda e: (e.stamp_ns, (e.kind, e.target)))(convert.event_from_msg(m)),
    )
    pose_key = "x_true" if len(s["x_true"]) else "x_est"
    poses = [(round(t * 1e9), x) for t, x in zip(s["t_" + pose_key], s[pose_key], strict=True)]
    wrench = [(round(t * 1e9), F) for t, F in zip(s["t_F"], s["F"], strict=True)]
    return Run(
        joints=_track(joints),
        pose=_track(poses),
        wrench=_track(wrench),
        classification=_track(cls),
        setpoint=_track(sp),
        events=_track(ev),
        t_f=s["t_f"],
        f=s["f"],
        t_est=s["t_F"],
        F=s["F"],
    )


def frame_times(
    span: tuple[float, float], fps: float = FPS, speed: float = SPEED, max_frames: int = MAX_FRAMES
) -> np.ndarray:
    """Simulated times (s) of the frames: ``speed`` sim s per wall s, at most ``max_frames``."""
    t0, t1 = span
    n = int(np.floor((t1 - t0) * fps / speed)) + 1
    return np.linspace(t0, t1, min(max(n, 1), max_frames))


def frame_scene(kin: Kinematics, run: Run, t: float, partner) -> list[markers.Shape]:
    """The shapes at simulated time ``t`` (s) from the newest samples up to it."""
    q = run.joints.at(t)
    cfg = (
        markers.robot_from_joints(kin, q)
        if q is not None
        else markers.robot_from_pose(kin, run.pose.at(t))
    )
    sp = run.setpoint.at(t)
    phase, target, t_reaction = "", None, None
    n = int(np.searchsorted(run.events.t, t, side="right"))
    for te, (kind, event_target) in zip(run.events.t[:n], run.events.values[:n], strict=True):
        phase = kind
        if kind == "reaction_start":
            target, t_reaction = event_target, te
        elif kind in markers.RETARGETS and event_target is not None:
            target = event_target
        elif kind in markers.IDLE_PHASES:
            target, t_reaction = None, None
    # during a reaction, the classification the planner had when it started it
    cls = (
        run.classification.at(t)
        if t_reaction is None
        else run.classification.at(t_reaction, before=True)
    )
    return markers.scene(
        kin,
        cfg,
        F=run.wrench.at(t),
        classification=cls,
        phase=phase,
        mode=None if sp is None else sp[1],
        desired=None if sp is None else sp[0],
        target=target,
        partner=partner,
    )


def event_labels(events: Track, span: tuple[float, float], gap: float = 0.03):
    """``[(t, "kind, kind")]``: events closer than ``gap`` of the span share one label."""
    out: list[tuple[float, str]] = []
    for te, (kind, _) in zip(events.t, events.values, strict=True):
        if out and te - out[-1][0] < gap * (span[1] - span[0]):
            if kind not in out[-1][1].split(", "):
                out[-1] = (out[-1][0], f"{out[-1][1]}, {kind}")
            continue
        out.append((float(te), kind))
    return out


class _Painter:
    """Matplotlib artists, one per marker namespace, updated in place each frame."""

    def __init__(self, ax, shapes: list[markers.Shape], points_per_m: float):
        from matplotlib.collections import LineCollection
        from matplotlib.patches import Circle, FancyArrowPatch, Polygon

        self.ppm = points_per_m
        self.artists = {}
        for s in shapes:
            z = 3 + markers.NAMESPACES.index(s.ns) * 0.01
            if s.kind == "lines":
                a = LineCollection([], capstyle="round", zorder=z)
                ax.add_collection(a)
            elif s.kind == "points":
                a = ax.scatter([], [], zorder=z + 1)
            elif s.kind == "triangles":
                a = ax.add_patch(Polygon(np.zeros((3, 2)), closed=True, zorder=z))
            elif s.kind == "arrow":
                a = ax.add_patch(
                    FancyArrowPatch((0, 0), (0, 0), arrowstyle="-|>", mutation_scale=12, zorder=z)
                )
            elif s.kind == "strip":
                (a,) = ax.plot([], [], solid_capstyle="round", zorder=z)
            elif s.kind == "cylinder":
                a = ax.add_patch(Circle((0, 0), 0.01, zorder=z))
            else:
                a = ax.text(0.02, 0.98, "", transform=ax.transAxes, va="top", fontsize=8)
            self.artists[s.ns] = a

    def paint(self, shapes: list[markers.Shape]) -> None:
        for s in shapes:
            a = self.artists[s.ns]
            a.set_visible(s.visible)
            if not s.visible:
                continue
            xy = s.points[:, :2]
            w = max(s.size * self.ppm, 0.5)
            if s.kind == "lines":
                a.set_segments(xy.reshape(-1, 2, 2))
                a.set_linewidth(w)
                a.set_color(s.color)
            elif s.kind == "points":
                a.set_offsets(xy)
                a.set_sizes([w**2] * len(xy))
                a.set_color(s.color)
            elif s.kind == "triangles":
                a.set_xy(xy)
                a.set_facecolor(s.color)
            elif s.kind == "arrow":
                a.set_positions(tuple(xy[0]), tuple(xy[1]))
                a.set_linewidth(w)
                a.set_color(s.color)
            elif s.kind == "strip":
                a.set_data(xy[:, 0], xy[:, 1])
                a.set_linewidth(w)
                a.set_color(s.color)
            elif s.kind == "cylinder":
                a.set_center(tuple(xy[0]))
                a.set_radius(s.size / 2.0)
                a.set_color(s.color)
            else:
                a.set_text(s.text.replace(" | ", "\n"))


def animate(
    bag: str | Path,
    output: str | Path,
    scenario: str | None = None,
    fps: float = FPS,
    speed: float = SPEED,
    max_frames: int = MAX_FRAMES,
    dpi: int = 80,
    progress: bool = True,
    window: tuple[float | None, float | None] = (None, None),
) -> int:
    """Write the animation of ``bag`` to ``output`` (.gif, or .mp4 with ffmpeg); frame count.

    ``scenario``: name or YAML of the run's scenario, for its contact partner. ``window``:
    first and last simulated s animated (None: the bag's); the time bar shows the whole run.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.ticker import MaxNLocator
    from tqdm import tqdm

    output = Path(output)
    if output.suffix == ".gif":
        writer = animation.PillowWriter(fps=fps)
    elif output.suffix == ".mp4":
        if not animation.writers.is_available("ffmpeg"):
            raise RuntimeError("no ffmpeg writer installed: write a .gif instead")
        writer = animation.FFMpegWriter(fps=fps)
    else:
        raise ValueError(f"output must end in .gif or .mp4, got {output.name}")
    partner = None
    if scenario:
        from prr_sim.scenario import load_scenario

        partner = load_scenario(scenario).partner
    kin = Kinematics(load_params())
    run = load_run(bag)
    lo, hi = run.span
    start = lo if window[0] is None else max(lo, window[0])
    end = hi if window[1] is None else min(hi, window[1])
    if not start < end:
        raise ValueError(f"window {window} holds no part of the run ({lo:.3f} to {hi:.3f} s)")
    times = frame_times((start, end), fps, speed, max_frames)

    fig = plt.figure(figsize=(5.6, 7.0), dpi=dpi)
    ax = fig.add_axes((0.1, 0.34, 0.85, 0.62))
    tb = fig.add_axes((0.1, 0.06, 0.85, 0.22))
    ax.set_xlim(-VIEW, VIEW)
    ax.set_ylim(-VIEW, VIEW)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)", fontsize=8)
    ax.set_ylabel("y (m)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.3)
    for a in (ax, tb):
        a.xaxis.set_major_locator(MaxNLocator(5))
        a.yaxis.set_major_locator(MaxNLocator(4))
    points_per_m = ax.get_position().width * fig.get_figwidth() * 72.0 / (2 * VIEW)
    first = frame_scene(kin, run, times[0], partner)
    painter = _Painter(ax, first, points_per_m)
    tb.plot(run.t_f, run.f, "k", lw=1, label="contact force f_C (sensor)")
    if len(run.F):
        tb.plot(
            run.t_est, np.hypot(run.F[:, 0], run.F[:, 1]), color="C4", lw=1, label="|f^| estimated"
        )
    for te, kinds in event_labels(run.events, run.span):
        tb.axvline(te, color="b", lw=0.6, ls="--")
        tb.annotate(
            kinds,
            (te, 1.0),
            xycoords=("data", "axes fraction"),
            fontsize=6,
            rotation=90,
            va="top",
            ha="right",
            color="b",
        )
    bar = tb.axvline(times[0], color="r", lw=1.5)
    tb.set_xlim(*run.span)
    tb.set_xlabel("simulated time (s)", fontsize=8)
    tb.set_ylabel("N", fontsize=8)
    tb.tick_params(labelsize=7)
    tb.legend(loc="upper left", fontsize=6)
    tb.grid(alpha=0.3)
    title = ax.set_title("", fontsize=9)

    def draw(i: int) -> None:
        t = float(times[i])
        bar.set_xdata([t, t])
        title.set_text(f"{Path(bag).name}: t = {t:.3f} s")
        painter.paint(frame_scene(kin, run, t, partner))

    output.parent.mkdir(parents=True, exist_ok=True)
    # one draw per frame: FuncAnimation.save draws every frame twice on Agg
    with writer.saving(fig, str(output), dpi):
        for i in tqdm(
            range(len(times)),
            desc=f"animate {output.name}",
            unit="frame",
            disable=None if progress else True,
        ):
            draw(i)
            writer.grab_frame()
    plt.close(fig)
    return len(times)
