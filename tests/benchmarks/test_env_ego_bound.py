"""benchmarks/env_ego_bound.py: with the ego's warm part skipped, a warm re-solve keeps the
ego's shifted strategy and never searches it; a tiny run reports both rates and the ratio."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

import gtp_env
from agents.gtp import fast
from agents.gtp.solver import solve

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benchmarks" / "env_ego_bound.py"
sys.path.insert(0, str(SCRIPT.parent))
import env_ego_bound  # noqa: E402 (a script beside the benchmarks)


def test_skipping_the_ego_keeps_its_shifted_strategy_in_a_warm_re_solve(monkeypatch):
    monkeypatch.setattr(fast, "best_deviation", fast.best_deviation)  # restored after
    par = gtp_env.parallel_env("default", mode="receding")
    par.reset(seed=5)
    first = solve(par.scene)
    par.step({"ego": np.full(6, 0.9, dtype=np.float32), "opponent": np.zeros(6, np.float32)})
    env_ego_bound.skip_ego_checks()
    warm = solve(par.scene, warm_start=first)
    assert warm.info["warm"]
    shifted, _ = fast.shift_plans(first.scene, par.scene, first.ego, first.opponent)
    np.testing.assert_array_equal(warm.ego, shifted)  # never searched


def test_a_tiny_run_reports_both_rates_and_the_ratio():
    res = subprocess.run(
        [sys.executable, str(SCRIPT), "--seconds", "2", "--skip-ego"],
        capture_output=True, text=True, timeout=600, cwd=REPO,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    for line in ("machine: ", "CPU yardstick:", "gtp: ", "nominal: ", "skipped: gtp / nominal"):
        assert line in res.stdout, res.stdout


def test_bad_arguments_are_refused():
    res = subprocess.run([sys.executable, str(SCRIPT), "--seconds", "0"], capture_output=True,
                         text=True, timeout=120, cwd=REPO)  # fmt: skip
    assert res.returncode == 2 and "--seconds must be > 0" in res.stderr
