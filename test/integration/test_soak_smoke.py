"""Smoke test of bench/soak.py: 1.2 simulated seconds of the whole graph and the recorder."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_soak_script_runs_the_graph_and_checks_the_bag(tmp_path):
    out = tmp_path / "soak.json"
    cmd = [sys.executable, str(ROOT / "bench" / "soak.py"), "--minutes", "0.02", "--every", "1"]
    cmd += ["--out", str(out), "--bag", str(tmp_path / "bag"), "--logs", str(tmp_path / "logs")]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    report = json.loads(out.read_text())
    assert report["ok"] and report["plant"]["steps"] == 1200
    assert report["plant"]["lockstep_misses"] == 0
    resent = report["plant"]["resent_samples"]  # a sample the loaded host left unanswered
    for topic, t in report["bag"]["topics"].items():
        assert t["missing"] == 0 and t["duplicates_after_start"] <= resent, topic
    memory = report["memory"]
    assert set(memory) == {"prr_loop", "prr_estimation"}  # the shipped graph
    assert all(m["start_kb"] > 10_000 for m in memory.values())
    assert not (tmp_path / "bag").exists()  # removed after the check unless --keep-bag
