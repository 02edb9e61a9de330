"""benchmarks/bench_marl.py: a smoke run with a tiny budget, and its refusal of bad input."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benchmarks" / "bench_marl.py"


def test_a_tiny_run_reports_every_client_in_both_modes():
    out = subprocess.run(
        [sys.executable, str(SCRIPT), "--steps", "20", "--runs", "1"],
        capture_output=True,
        text=True,
        timeout=600,
        check=True,
    ).stdout
    assert "machine :" in out
    for mode in ("one_shot", "receding"):
        section = out.split(f"\n{mode} (")[1].split("\n\n")[0]
        for client in ("env full", "env numeric", "torchrl", "supersuit"):
            line = next(ln for ln in section.splitlines() if ln.strip().startswith(client))
            rate, share = re.search(r"(\d+) steps/s .* env share\s+([\d.]+)%", line).groups()
            assert int(rate) > 0 and 0.0 < float(share) <= 100.0


def test_bad_budgets_are_refused():
    run = subprocess.run(
        [sys.executable, str(SCRIPT), "--steps", "3"], capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 2 and "--steps must be >= 10" in run.stderr
