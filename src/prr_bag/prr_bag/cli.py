"""``prr_bag``: record, inspect, repair, plot, replay and animate the graph's topics as
rosbag2 (MCAP) bags.

    prr_bag record [-o DIR] [TOPIC ...]    record (all graph topics by default) until SIGINT/SIGTERM
    prr_bag info BAG                       topics, types, counts, rates, duration
    prr_bag recover BAG [-o DIR]           a complete bag from one whose recorder was killed
    prr_bag plot BAG [-o PNG]              contact force, F^_ext, pose and mode over time
    prr_bag play BAG [--domain N]          the bag back onto DDS, beside (not into) a graph
    prr_bag animate BAG [-o GIF|MP4]       the robot, partner, line of action and force over time

The bags read with ``ros2 bag info``/``play`` on Jazzy (:mod:`prr_bag.recorder`). A bag
whose recorder was killed is read record by record (``info``) and completed (``recover``,
:mod:`prr_bag.repair`).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from prr_bag.recorder import FLUSH_INTERVAL, FLUSH_MESSAGES, WAIT
from prr_bag.repair import McapScan, is_closed, recover, scan_mcap
from prr_bag.writer import mcap_path


def record(args) -> int:
    """``prr_bag record``: exit 1 with one line on stderr if it cannot start."""
    from prr_bag.recorder import RecorderNode, known_topics, spin_then_drain
    from prr_msgs_py import topics
    from prr_runtime.node_tools import run_node

    out = Path(args.output or f"bags/run_{time.strftime('%Y%m%d_%H%M%S')}")
    known = known_topics()
    unknown = [t for t in args.topics if (topics.graph_name(t) or t) not in known]
    problem = None
    if unknown:
        problem = f"unknown topics {unknown}; known: {sorted(known)}"
    elif out.exists():
        problem = f"output '{out}' exists already; the recorder only creates new bags"
    if problem is not None:
        print(f"prr_bag: {problem}", file=sys.stderr)
        return 1

    def factory(**kwargs):
        return RecorderNode(
            out, args.topics or None, args.wait, args.flush_interval, args.flush_messages, **kwargs
        )

    return run_node(factory, spin=spin_then_drain, args=[sys.argv[0], *args.ros_args])


def recover_cmd(args) -> int:
    """``prr_bag recover``."""
    bag = Path(args.bag)
    if is_closed(bag):
        print(f"prr_bag: {bag} is complete, nothing to recover")
        return 0
    try:
        scan = recover(bag, args.output)
    except (FileNotFoundError, FileExistsError) as exc:
        print(f"prr_bag: {exc}", file=sys.stderr)
        return 1
    lost = scan.size - scan.valid_bytes
    print(
        f"prr_bag: recovered {scan.messages} messages in {scan.chunks} chunks into "
        f"{args.output or bag}; {lost} bytes at the end were incomplete"
        + (f" ({scan.stopped})" if scan.stopped else "")
    )
    return 0


def info(args) -> int:
    """``prr_bag info``; a bag whose recorder was killed is read record by record."""
    import yaml
    from rosbags.rosbag2 import Reader

    if not is_closed(args.bag):
        return info_unclosed(Path(args.bag))
    with Reader(args.bag) as reader:
        dur = reader.duration * 1e-9
        print(f"bag:      {args.bag}")
        meta = yaml.safe_load((Path(args.bag) / "metadata.yaml").read_text())[
            "rosbag2_bagfile_information"
        ]
        print(f"storage:  {meta['storage_identifier']}, rosbag2 version {meta['version']}")
        print(f"duration: {dur:.3f} s, {reader.message_count} messages")
        print(f"{'topic':44s} {'type':42s} {'count':>7s} {'rate Hz':>8s}")
        for c in sorted(reader.connections, key=lambda c: c.topic):
            rate = c.msgcount / dur if dur > 0 else 0.0
            print(f"{c.topic:44s} {c.msgtype:42s} {c.msgcount:7d} {rate:8.1f}")
    return 0


def info_unclosed(bag: Path) -> int:
    """``prr_bag info`` of a bag that was not closed: what its complete records hold."""
    try:
        src = mcap_path(bag)
    except FileNotFoundError as exc:
        print(f"prr_bag: {exc}", file=sys.stderr)
        return 1
    scan = McapScan(src)
    t0, t1 = None, None
    for _, t, _ in scan_mcap(src, scan):
        t0 = t if t0 is None else min(t0, t)
        t1 = t if t1 is None else max(t1, t)
    dur = 0.0 if t0 is None else (t1 - t0) * 1e-9
    print(f"bag:      {bag}")
    print(
        f"storage:  mcap, NOT CLOSED (recorder killed?): {scan.messages} complete messages "
        f"in {scan.chunks} chunks, {scan.size - scan.valid_bytes} bytes incomplete at the end"
    )
    print(f"          `prr_bag recover {bag}` rewrites it as a complete bag")
    print(f"duration: {dur:.3f} s, {scan.messages} messages")
    print(f"{'topic':44s} {'type':42s} {'count':>7s} {'rate Hz':>8s}")
    for cid in sorted(scan.channels, key=lambda c: scan.topic(c)[0]):
        topic, msgtype = scan.topic(cid)
        n = scan.counts.get(cid, 0)
        print(f"{topic:44s} {msgtype:42s} {n:7d} {n / dur if dur > 0 else 0.0:8.1f}")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad command line in one line (exit 2)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _positive_or_zero(kind):
    def parse(text: str):
        value = kind(text)
        if not value >= 0:
            raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
        return value

    parse.__name__ = kind.__name__
    return parse


def main(argv=None) -> int:
    """Entry point of ``prr_bag`` (``ros2 run prr_bag prr_bag``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args: list[str] = []
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i:]
    ap = _Parser(
        prog="prr_bag", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=_Parser)
    r = sub.add_parser("record", help="record topics into a new bag")
    r.add_argument("-o", "--output", help="bag directory (must not exist)")
    r.add_argument(
        "--wait",
        type=_positive_or_zero(float),
        default=WAIT,
        help="s to wait for publishers before joint states",
    )
    r.add_argument(
        "--flush-interval",
        type=_positive_or_zero(float),
        default=FLUSH_INTERVAL,
        help=f"wall s between flushes, the most a SIGKILL loses (0: off; default {FLUSH_INTERVAL})",
    )
    r.add_argument(
        "--flush-messages",
        type=_positive_or_zero(int),
        default=FLUSH_MESSAGES,
        help=f"messages between flushes (0: off; default {FLUSH_MESSAGES})",
    )
    r.add_argument("topics", nargs="*", help="topics (default: all graph topics)")
    i = sub.add_parser("info", help="summary of a bag (also of one that was not closed)")
    i.add_argument("bag")
    v = sub.add_parser(
        "recover", aliases=["repair"], help="complete a bag whose recorder was killed"
    )
    v.add_argument("bag")
    v.add_argument("-o", "--output", help="write the repaired bag here (default: in place)")
    p = sub.add_parser("plot", help="plot a bag to PNG")
    p.add_argument("bag")
    p.add_argument("-o", "--output")
    n = sub.add_parser("animate", help="animate a bag to GIF (or MP4 with ffmpeg)")
    n.add_argument("bag")
    n.add_argument("-o", "--output", help="a .gif or .mp4 file (default: BAG/animation.gif)")
    n.add_argument("--scenario", help="the run's scenario (name or YAML), to draw its partner")
    n.add_argument("--fps", type=float, default=None, help="frames per wall s")
    n.add_argument("--speed", type=float, default=None, help="simulated s per wall s")
    n.add_argument("--max-frames", type=int, default=None)
    n.add_argument("--start", type=float, default=None, help="first simulated s animated")
    n.add_argument("--end", type=float, default=None, help="last simulated s animated")
    y = sub.add_parser("play", help="replay a bag into another domain or under a prefix")
    y.add_argument("bag")
    y.add_argument(
        "--domain", type=int, default=None, help="ROS domain id (default: ROS_DOMAIN_ID)"
    )
    y.add_argument("--prefix", default="", help="prepended to every topic, e.g. /replay")
    y.add_argument("--rate", type=float, default=1.0, help="bag s per wall s")
    y.add_argument("--force", action="store_true", help="play into a domain with a live graph")
    y.add_argument(
        "--wait",
        type=_positive_or_zero(float),
        default=None,
        help="s to wait for a subscriber (default: prr_bag.play.DISCOVERY)",
    )
    y.add_argument("--topics", nargs="+", default=None, help="topics (default: all in the bag)")
    a = ap.parse_args(argv)
    a.ros_args = ros_args
    cmds = {"record": record, "info": info, "recover": recover_cmd, "repair": recover_cmd}
    return {**cmds, "plot": plot_cmd, "animate": animate_cmd, "play": play_cmd}[a.cmd](a)


def animate_cmd(args) -> int:
    """``prr_bag animate``: :func:`prr_bag.animate.animate`."""
    from prr_bag import animate

    out = Path(args.output or Path(args.bag) / "animation.gif")
    given = {"fps": args.fps, "speed": args.speed, "max_frames": args.max_frames}
    try:
        n = animate.animate(
            args.bag,
            out,
            args.scenario,
            window=(args.start, args.end),
            **{k: v for k, v in given.items() if v is not None},
        )
    except (RuntimeError, ValueError) as exc:
        print(f"prr_bag: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {out} ({n} frames, {out.stat().st_size / 1e6:.2f} MB)")
    return 0


def plot_cmd(args) -> int:
    """``prr_bag plot``."""
    from prr_bag.plot import plot

    print(f"wrote {plot(args.bag, args.output)}")
    return 0


def play_cmd(args) -> int:
    """``prr_bag play``: :func:`prr_bag.play.play`; exit 2 when refused."""
    from prr_bag import play

    try:
        wait = play.DISCOVERY if args.wait is None else args.wait
        n = play.play(args.bag, args.domain, args.prefix, args.rate, args.force, args.topics, wait)
    except play.RefusedError as exc:
        print(f"prr_bag: refused: {exc}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f"prr_bag: {exc}", file=sys.stderr)
        return 1
    print(f"prr_bag: played {n} messages from {args.bag}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
