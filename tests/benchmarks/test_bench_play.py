"""benchmarks/bench_play.py: a smoke run with tiny budgets, and its bad-argument check."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benchmarks" / "bench_play.py"


def test_a_tiny_run_reports_and_writes_its_records(tmp_path):
    out = tmp_path / "play.json"
    res = subprocess.run(
        [sys.executable, str(SCRIPT), "--episodes", "1", "--first-seed", "5", "--budget", "32",
         "--env-seconds", "0.5", "--profile", "3", "--out", str(out)],
        capture_output=True, text=True, timeout=600, cwd=REPO,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    for line in ("machine: ", "yardstick: one batched 256 x 256 payoff", "ms CPU (medians",
                 "ego agent    wall warm:", "ego agent    CPU  warm:",
                 "certified J <= 1e-3 on", "per wall second:", "per CPU second:",
                 "steps against gtp",
                 "profile of the ego agent's warm solves", "path fits (build_paths)",
                 "top 3 by own time:"):  # fmt: skip
        assert line in res.stdout, res.stdout
    data = json.loads(out.read_text())
    assert data["yardstick_s"] > 0 and data["yardstick_cpu_s"] > 0
    assert data["env"]["gtp"]["steps"] > 0 and data["env"]["gtp"]["cpu_rate"] > 0
    records = data["records"]
    assert all(r["cpu_ms"] > 0 for r in records)
    assert {r["agent"] for r in records} == {"ego", "opponent"}
    assert sum(r["cold"] for r in records) == 2  # one first solve per agent
    assert all(r["certified_J"] >= 0 for r in records if r["agent"] == "ego")
    assert not list(tmp_path.glob(".*"))  # the atomic write left no temporary


def test_bad_arguments_are_refused():
    res = subprocess.run(
        [sys.executable, str(SCRIPT), "--episodes", "0"],
        capture_output=True, text=True, timeout=120, cwd=REPO,
    )  # fmt: skip
    assert res.returncode == 2 and "--episodes must be >= 1" in res.stderr
