"""benchmarks/ab_play.py: equal settings measure alike once the path store is emptied per
episode; a tiny A/B run reports both settings and their ratio; bad settings are refused."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benchmarks" / "ab_play.py"
sys.path.insert(0, str(SCRIPT.parent))
import ab_play  # noqa: E402 (a script beside the benchmarks)


def test_an_episode_replays_with_the_same_answers_and_work():
    """The store is emptied first, so a second run of the same episode does the same work
    (the same evaluations), not less."""
    first, second = (ab_play.episode(5, {}) for _ in range(2))
    assert len(first) == len(second) > 1
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a["eq"].ego, b["eq"].ego)
        assert a["eq"].evaluations == b["eq"].evaluations


def test_a_tiny_run_reports_both_settings_and_their_ratio():
    res = subprocess.run(
        [sys.executable, str(SCRIPT), "--b", '{"warm_min_step": 0.04}', "--episodes", "1",
         "--first-seed", "5", "--budget", "16"],
        capture_output=True, text=True, timeout=600, cwd=REPO,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    for line in ("machine: ", "CPU yardstick:", "A {}: warm re-solves", 'B {"warm_min_step"',
                 "certified warm", "B / A: warm median"):  # fmt: skip
        assert line in res.stdout, res.stdout


def test_bad_settings_are_refused():
    for bad in ('{"no_such_field": 1}', "[1, 2]", '{"warm_min_step": -1}'):
        res = subprocess.run([sys.executable, str(SCRIPT), "--b", bad], capture_output=True,
                             text=True, timeout=120, cwd=REPO)  # fmt: skip
        assert res.returncode == 2 and "not a JSON object of SolverConfig fields" in res.stderr
