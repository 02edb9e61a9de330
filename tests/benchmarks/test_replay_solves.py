"""benchmarks/replay_solves.py: a recording replays to the answers that were played, its
timings come out as one JSON line, and bad arguments are refused with their names."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benchmarks" / "replay_solves.py"
sys.path.insert(0, str(SCRIPT.parent))
import replay_solves  # noqa: E402 (a script beside the benchmarks)


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=600, cwd=REPO
    )


def test_a_recording_replays_to_the_answers_played():
    """Each recorded solve, replayed from its scene and warm start, gives the equilibrium
    that the next recorded solve was warm-started from."""
    games = replay_solves.record(5, 1)
    assert games[0][2] is None and all(w is not None for _, _, w in games[1:])
    from agents import solve

    for (_, scene, warm), (_, _, played) in zip(games[:-1], games[1:], strict=True):
        eq = solve(scene, warm_start=warm)
        np.testing.assert_array_equal(eq.ego, played.ego)
        np.testing.assert_array_equal(eq.opponent, played.opponent)


def test_record_then_time_prints_one_json_line(tmp_path):
    out = tmp_path / "games.pkl"
    res = _run("record", "--first-seed", "5", "--episodes", "1", "--out", str(out))
    assert res.returncode == 0, res.stderr[-2000:]
    assert len(pickle.loads(out.read_bytes())) > 1
    res = _run("time", str(out), "--reps", "1", "--label", "A")
    assert res.returncode == 0, res.stderr[-2000:]
    row = json.loads(res.stdout.strip().splitlines()[-1])
    assert row["label"] == "A" and row["solves"] > 1
    assert row["warm_median_ms"] > 0 and row["cold_median_ms"] > 0 and row["yardstick_cpu_ms"] > 0


@pytest.mark.parametrize(
    "args, message",
    [(("time", "missing.pkl"), "cannot read the recording 'missing.pkl'"),
     (("time", "missing.pkl", "--reps", "0"), "--reps must be >= 1, got 0"),
     (("record", "--episodes", "0", "--out", "x.pkl"), "--episodes must be >= 1, got 0")],
)  # fmt: skip
def test_bad_arguments_are_refused_by_name(args, message):
    res = _run(*args)
    assert res.returncode == 2 and message in res.stderr, res.stderr[-2000:]
