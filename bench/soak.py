"""Soak: the whole graph in lockstep plus the recorder for minutes of simulated time.

    source install/setup.bash && python bench/soak.py [--minutes 10] [--scenario platform_collision]

Starts the graph of config/graph.yaml as shipped (plant, observer, controller, classifier,
planner, FTS evaluator in their containers) with the recorder of all graph topics in its
container (``load_graph(record=...)``), lets the plant simulate
``--minutes`` of time at 1 kHz in lockstep, samples each process's resident memory
(``VmRSS`` of /proc/<pid>/status) every ``--every`` wall seconds against the simulated time
(from /clock), then stops the graph with SIGINT and checks the bag: every sample of the
per-sample topics (joint states, torque commands, sensor wrench, F^_ext) must be there,
once. Writes ``results/soak.json``: memory at start and end and its slope in kB per
simulated minute per node (least squares, over all samples and after a warm-up), the
plant's counters, the bag check, and every memory sample. Exit code 0 only if no sample is
missing and every process ran to the end.

Not part of the tests (10 simulated minutes take about 25 wall minutes here); the test
suite runs ``--minutes 0.02`` as a smoke test.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from tqdm import tqdm

HERE = Path(__file__).resolve().parent
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 101)))
os.environ.setdefault("ROS_LOG_DIR", tempfile.mkdtemp(prefix="prr_soak_"))

PER_SAMPLE = (
    "/prr/joint_states",
    "/prr/joint_torque_command",
    "/prr/ground_truth/contact_wrench",
    "/prr/estimation/external_wrench",
)
"""Topics with one message per sample, all checked for gaps in the bag."""
SAMPLE_NS = 1_000_000


def rss_kb(pid: int) -> int | None:
    """Resident set size of a process (kB), None once it is gone."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    m = re.search(r"^VmRSS:\s+(\d+) kB", text, re.M)
    return int(m.group(1)) if m else None


class SimClock:
    """The simulated time, from /clock, in a thread of its own."""

    def __init__(self) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from prr_msgs_py import stamps, topics

        self.ns = 0
        self._ctx = rclpy.Context()
        rclpy.init(context=self._ctx)
        self._node = rclpy.create_node("prr_soak_clock", context=self._ctx)

        def on_clock(msg) -> None:
            self.ns = stamps.stamp_to_ns(msg.clock)

        self._node.create_subscription(
            topics.TOPIC_TYPES[topics.CLOCK], topics.CLOCK, on_clock, topics.TOPIC_QOS[topics.CLOCK]
        )
        self._ex = SingleThreadedExecutor(context=self._ctx)
        self._ex.add_node(self._node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self._ex.spin_once(timeout_sec=0.1)

    def close(self) -> None:
        """Stop the thread and the node."""
        import rclpy

        self._stop.set()
        self._thread.join(5)
        self._node.destroy_node()
        self._ex.shutdown()
        rclpy.try_shutdown(context=self._ctx)


def start(name: str, cmd: list[str], log_dir: Path) -> subprocess.Popen:
    """A process with its output in ``<log_dir>/<name>.log``."""
    log = open(log_dir / f"{name}.log", "w")  # closed after the process ends
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    proc.log = log  # type: ignore[attr-defined]
    return proc


def wait_for_line(path: Path, text: str, proc: subprocess.Popen, timeout: float) -> None:
    """Wait until the log file ``path`` of ``proc`` holds ``text``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and text in path.read_text(errors="replace"):
            return
        if proc.poll() is not None:
            raise RuntimeError(f"{path.stem} exited with {proc.returncode} before {text!r}")
        time.sleep(0.05)
    raise RuntimeError(f"{path.stem} did not log {text!r} within {timeout} s")


def slope(points: list[tuple[float, float]]) -> float | None:
    """Least-squares slope dy/dx of (x, y) points; None for fewer than 3 or no spread."""
    if len(points) < 3:
        return None
    n = len(points)
    mx = sum(x for x, _ in points) / n
    my = sum(y for _, y in points) / n
    sxx = sum((x - mx) ** 2 for x, _ in points)
    if sxx <= 0:
        return None
    return sum((x - mx) * (y - my) for x, y in points) / sxx


def theil_sen(points: list[tuple[float, float]]) -> float | None:
    """Median of the pairwise slopes: robust to the steps all processes show at once when
    the kernel reclaims or faults in pages (DAMON runs here)."""
    if len(points) > 400:  # thin out: the median does not need every pair
        points = points[:: len(points) // 400 + 1]
    slopes = sorted(
        (y2 - y1) / (x2 - x1)
        for i, (x1, y1) in enumerate(points)
        for x2, y2 in points[i + 1 :]
        if x2 > x1
    )
    return slopes[len(slopes) // 2] if slopes else None


def memory_report(samples: list[dict], names: list[str], warmup_min: float) -> dict:
    """Start, end, peak and slope (kB per simulated minute) of every process's RSS."""
    out = {}
    for name in names:
        pts = [(s["sim_min"], s["rss_kb"][name]) for s in samples if s["rss_kb"].get(name)]
        running = [p for p in pts if p[0] > 0]  # the graph has started stepping
        if not running:
            out[name] = {"samples": len(pts)}
            continue
        late = [p for p in running if p[0] >= warmup_min]
        s_all, s_late, s_robust = slope(running), slope(late), theil_sen(late)
        out[name] = {
            "samples": len(running),
            "start_kb": running[0][1],
            "end_kb": running[-1][1],
            "max_kb": max(y for _, y in running),
            "growth_kb": running[-1][1] - running[0][1],
            "slope_kb_per_sim_min": None if s_all is None else round(s_all, 1),
            "slope_after_warmup_kb_per_sim_min": None if s_late is None else round(s_late, 1),
            "slope_theil_sen_kb_per_sim_min": None if s_robust is None else round(s_robust, 1),
        }
    return out


def check_bag(path: Path, n_samples: int) -> dict:
    """Per-sample topics of the bag: count, missing and duplicate samples 0..n_samples."""
    from rosbags.rosbag2 import Reader

    seen: dict[str, dict[int, int]] = {t: {} for t in PER_SAMPLE}
    with Reader(path) as reader:
        conns = [c for c in reader.connections if c.topic in PER_SAMPLE]
        total = reader.message_count
        bar = tqdm(
            reader.messages(connections=conns),
            total=sum(c.msgcount for c in conns),
            desc="bag check",
            unit="msg",
            disable=None,
        )
        for conn, _, raw in bar:
            sec, nsec = struct.unpack_from("<iI", raw, 4)  # CDR header, then header.stamp
            k = (sec * 10**9 + nsec) // SAMPLE_NS
            d = seen[conn.topic]
            d[k] = d.get(k, 0) + 1
    report = {"path": str(path), "messages": total, "topics": {}}
    for topic, d in seen.items():
        # the torque command of the last published sample is never needed (the plant is done)
        last = n_samples - 1 if topic == "/prr/joint_torque_command" else n_samples
        missing = [k for k in range(last + 1) if k not in d]
        report["topics"][topic] = {
            "count": sum(d.values()),
            "samples": len(d),
            "missing": len(missing),
            "first_missing": missing[:10],
            "duplicates": sum(v - 1 for v in d.values()),
            # the plant re-sends sample 0 until the controller answers (start-up handshake),
            # and later a sample left unanswered for its resend_interval (a stalled host)
            "duplicated_samples": sorted(k for k, v in d.items() if v > 1)[:10],
            "duplicates_after_start": sum(v - 1 for k, v in d.items() if k > 0),
        }
    report["complete"] = all(t["missing"] == 0 for t in report["topics"].values())
    return report


def plant_summary(log: Path) -> dict:
    """The plant's closing summary line, parsed."""
    text = log.read_text(errors="replace")
    m = re.search(
        r"simulated ([0-9.]+) s in (\d+) steps, ([0-9.]+) steps per wall s; "
        r"lockstep misses (\d+), zero-torque steps (\d+), rejected (.*), re-sent samples (\d+)",
        text,
    )
    if not m:
        return {"summary": None}
    return {
        "simulated_s": float(m.group(1)),
        "steps": int(m.group(2)),
        "steps_per_wall_s": float(m.group(3)),
        "lockstep_misses": int(m.group(4)),
        "zero_torque_steps": int(m.group(5)),
        "rejected": m.group(6).strip(),
        "resent_samples": int(m.group(7)),
    }


def soak(a: argparse.Namespace) -> dict:
    """Run the soak; returns the report."""
    from prr_bringup.graph import RECORDER, executable_path, load_graph, process_of
    from prr_runtime.node_tools import UP_LINE

    duration = round(a.minutes * 60.0, 3)
    n_samples = round(duration / 1e-3)
    log_dir = Path(a.logs or tempfile.mkdtemp(prefix="prr_soak_logs_"))
    log_dir.mkdir(parents=True, exist_ok=True)
    bag = Path(a.bag)
    if bag.exists():
        shutil.rmtree(bag)
    bag.parent.mkdir(parents=True, exist_ok=True)
    specs = load_graph(
        a.scenario,
        {
            "mujoco_plant": {"duration": duration, "min_subscribers": 3},
            "fts_evaluator": {"output_json": str(log_dir / "contacts.json")},
        },
        record=bag,  # the recorder joins its container (see config/graph.yaml)
    )
    cmds = {
        s.label: [sys.executable, str(executable_path(s.package, s.executable)), *s.ros_args()]
        for s in specs
    }
    plant = process_of(specs, "mujoco_plant").label
    recorder = process_of(specs, RECORDER).label
    clock = SimClock()
    procs: dict[str, subprocess.Popen] = {}
    samples: list[dict] = []
    t0 = time.monotonic()
    ended_early: dict[str, int] = {}
    try:
        # the plant's process last: it waits for the recorder's joint-state reader
        for name in [n for n in cmds if n != plant]:
            procs[name] = start(name, cmds[name], log_dir)
        for name in list(procs):
            wait_for_line(log_dir / f"{name}.log", UP_LINE, procs[name], 120.0)
        procs[plant] = start(plant, cmds[plant], log_dir)
        next_sample = time.monotonic()
        last_print = 0.0
        bar = tqdm(total=duration, desc="soak", unit="sim s", disable=None)
        while procs[plant].poll() is None:
            now = time.monotonic()
            bar.update(round(clock.ns * 1e-9, 3) - bar.n)
            if now - t0 > a.timeout:
                print(f"soak: timeout after {a.timeout:.0f} s wall", flush=True)
                break
            if now >= next_sample:
                sim = clock.ns * 1e-9
                samples.append(
                    {
                        "wall_s": round(now - t0, 2),
                        "sim_min": round(sim / 60.0, 5),
                        "rss_kb": {n: rss_kb(p.pid) for n, p in procs.items()},
                    }
                )
                next_sample += a.every
                if now - last_print > 60 or len(samples) == 1:
                    rate = sim / (now - t0) * 1e3 if now > t0 else 0.0
                    print(
                        f"soak: {now - t0:7.0f} s wall, {sim:8.2f} s simulated "
                        f"({rate:5.0f} samples/s overall)",
                        flush=True,
                    )
                    last_print = now
            for n, p in procs.items():
                if n != plant and p.poll() is not None and n not in ended_early:
                    ended_early[n] = p.returncode
                    print(f"soak: {n} exited early with code {p.returncode}", flush=True)
            time.sleep(0.05)
        bar.close()
        samples.append(
            {
                "wall_s": round(time.monotonic() - t0, 2),
                "sim_min": round(clock.ns * 1e-9 / 60.0, 5),
                "rss_kb": {n: rss_kb(p.pid) for n, p in procs.items()},
            }
        )
    finally:
        wall = time.monotonic() - t0
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        codes = {}
        for n, p in procs.items():
            try:
                codes[n] = p.wait(120 if n == recorder else 20)
            except subprocess.TimeoutExpired:
                p.kill()
                codes[n] = p.wait()
            p.log.close()  # type: ignore[attr-defined]
        clock.close()
    report = {
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "scenario": a.scenario,
        "minutes": a.minutes,
        "samples_expected": n_samples + 1,
        "wall_s": round(wall, 1),
        "exit_codes": codes,
        "ended_early": ended_early,
        "plant": plant_summary(log_dir / f"{plant}.log"),
        "logs": str(log_dir),
    }
    report["bag"] = check_bag(bag, n_samples) if (bag / "metadata.yaml").is_file() else None
    if report["bag"] is not None:
        report["bag"]["bytes"] = sum(f.stat().st_size for f in bag.iterdir())
    report["memory"] = memory_report(samples, list(cmds), a.warmup * a.minutes)
    report["memory_samples"] = samples
    resent = report["plant"].get("resent_samples", 0)
    report["ok"] = bool(
        report["bag"]
        and report["bag"]["complete"]
        and all(t["duplicates_after_start"] <= resent for t in report["bag"]["topics"].values())
        and not ended_early
        and report["plant"].get("steps") == n_samples
    )
    if not a.keep_bag and bag.exists():
        shutil.rmtree(bag)
    return report


def main(argv=None) -> int:
    """Command line of the soak."""
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--minutes", type=float, default=10.0, help="simulated minutes (default 10)")
    ap.add_argument("--scenario", default="platform_collision")
    ap.add_argument("--every", type=float, default=5.0, help="wall s between memory samples")
    ap.add_argument(
        "--warmup", type=float, default=0.2, help="fraction of the run left out of the late slope"
    )
    ap.add_argument("--bag", default="bags/soak", help="bag directory (replaced)")
    ap.add_argument("--keep-bag", action="store_true", help="keep the bag after the check")
    ap.add_argument("--logs", default=None, help="directory for the node logs (default: temp)")
    ap.add_argument("--out", default=str(HERE.parent / "results" / "soak.json"))
    ap.add_argument("--timeout", type=float, default=4 * 3600.0, help="wall s before giving up")
    a = ap.parse_args(argv)
    if not a.minutes > 0:
        ap.error("--minutes must be positive")
    report = soak(a)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1) + "\n")
    summary = {k: report[k] for k in ("minutes", "wall_s", "ok", "plant")}
    summary["bag_complete"] = report["bag"] and report["bag"]["complete"]
    summary["memory"] = {
        n: {
            k: v
            for k, v in m.items()
            if k in ("start_kb", "end_kb", "slope_kb_per_sim_min", "slope_theil_sen_kb_per_sim_min")
        }
        for n, m in report["memory"].items()
    }
    print(json.dumps(summary, indent=1))
    print(f"soak: report in {out}")
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
