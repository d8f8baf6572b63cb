"""Lockstep runs of the demo on a loaded host give the same bag as on a free one.

    python bench/lockstep_under_load.py [--runs 10] [--busy 2] [--json docs/bench/lockstep_under_load.json]

One demo run (the shipped, composed graph with its recorder) on the free host is the
reference; then ``--runs`` runs while ``--busy`` Python busy loops hold the cores. Every
bag is compared with the reference topic by topic, message by message (every field, in
order), after dropping the start-up handshake's re-sends (sample 0 and its answers sent
again until they are answered, as many times as the wall clock makes it), and the first
contact's metrics are compared too. ``/diagnostics`` is not recorded.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from tqdm import tqdm

from prr_experiments.demo import run_demo


def messages(bag: Path) -> dict[str, list[bytes]]:
    """Messages per topic in canonical CDR, re-sends dropped (every message carries the
    stamp of its sample, so only a re-send repeats one of the last few).

    rclpy's serializer leaves the alignment padding of a message uninitialised, so the same
    message serialized in two processes differs in those bytes; each message is therefore
    decoded and encoded again (rosbags writes zero padding) before it is compared.
    """
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    out: dict[str, list[bytes]] = {}
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            data = bytes(
                store.serialize_cdr(store.deserialize_cdr(raw, conn.msgtype), conn.msgtype)
            )
            seq = out.setdefault(conn.topic, [])
            if data not in seq[-4:]:  # a re-send repeats the last one or two
                seq.append(data)
    return out


def compare(ref: dict[str, list[bytes]], got: dict[str, list[bytes]]) -> dict[str, str]:
    """Topics that differ, with how."""
    bad = {}
    for topic in sorted(set(ref) | set(got)):
        a, b = ref.get(topic, []), got.get(topic, [])
        if a == b:
            continue
        first = next((i for i, (x, y) in enumerate(zip(a, b, strict=False)) if x != y), None)
        bad[topic] = f"{len(a)} vs {len(b)} messages, first difference at {first}"
    return bad


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--busy", type=int, default=2)
    ap.add_argument("--scenario", default="platform_collision")
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="prr_load_"))
    ref_run = run_demo(a.scenario, 2.0, work / "free")
    ref = messages(Path(ref_run["bag"]))
    rows = []
    load = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(a.busy)]
    try:
        for i in tqdm(range(a.runs), unit="run", disable=None):
            run = run_demo(a.scenario, 2.0, work / f"busy{i}")
            diff = compare(ref, messages(Path(run["bag"])))
            rows.append(
                {
                    "run": i,
                    "wall_s": round(run["wall_s"], 1),
                    "plant_code": run["plant_code"],
                    "identical": not diff,
                    "differences": diff,
                    "metrics_identical": run["contacts"] == ref_run["contacts"],
                }
            )
            print(json.dumps(rows[-1]), flush=True)
    finally:
        for p in load:
            p.kill()
            p.wait()
    counts = {t: len(m) for t, m in ref.items()}
    summary = {
        "scenario": a.scenario,
        "busy_loops": a.busy,
        "reference_wall_s": round(ref_run["wall_s"], 1),
        "reference_messages": counts,
        "reference_contacts": ref_run["contacts"],
        "runs": rows,
        "all_identical": all(r["identical"] and r["metrics_identical"] for r in rows),
    }
    print(
        f"{sum(r['identical'] for r in rows)} of {len(rows)} bags identical to the free run "
        f"({sum(counts.values())} messages on {len(counts)} topics); metrics identical in "
        f"{sum(r['metrics_identical'] for r in rows)}"
    )
    if a.json:
        a.json.write_text(json.dumps(summary, indent=2))
    return 0 if summary["all_identical"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
