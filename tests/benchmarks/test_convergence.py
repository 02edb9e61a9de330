"""benchmarks/convergence.py: a smoke run with tiny budgets, and its checkpoint choice."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benchmarks" / "convergence.py"


def _module():
    spec = importlib.util.spec_from_file_location("convergence", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_checkpoints_are_log_spaced_and_keep_the_last():
    conv = _module()
    trace = [{"t": 0.5 * k + 0.1} for k in range(100)]
    picks = conv.checkpoints(trace, 5)
    assert picks == sorted(set(picks)) and picks[-1] == 99 and picks[0] == 0
    assert len(picks) <= 6
    assert conv.checkpoints(trace[:3], 5) == [0, 1, 2]


def test_a_tiny_run_writes_its_results_and_figure(tmp_path):
    out, fig = tmp_path / "conv.json", tmp_path / "conv.png"
    res = subprocess.run(
        [sys.executable, str(SCRIPT), "--scenes", "1", "--first-scene", "3", "--no-paper-cases",
         "--budget", "32", "--checkpoints", "2", "--fast-budgets", "5",
         "--reference-set", "swarm=3", "iters=1", "inner_swarm=4", "inner_iters=2",
         "seed_rounds=0", "patience=null",
         "--out", str(out), "--figure", str(fig)],
        capture_output=True, text=True, timeout=600, cwd=REPO,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    data = json.loads(out.read_text())
    (row,) = data["rows"]
    assert row["scene"] == "default:3" and data["meta"]["reference_set"]["swarm"] == 3
    assert row["reference_iterations"] == 1 and len(row["reference"]) == 2
    assert [p["budget_ms"] for p in row["fast"]].count(None) == 1 and len(row["fast"]) == 2
    assert all(p["J"] >= 0 for p in row["reference"] + row["fast"])
    assert fig.stat().st_size > 10_000
    assert "certified J <= 0.001 at the end: reference" in res.stdout
    assert not list(tmp_path.glob(".*.tmp*"))  # atomic writes leave no temporaries
