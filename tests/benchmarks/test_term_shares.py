"""benchmarks/term_shares.py and benchmarks/zone_reach.py: the split of Q, and smoke runs."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gtp_env.config import load_scenario
from gtp_env.model.scene import evaluate, initial_scene
from gtp_env.model.strategy import action_to_strategy, agent_bounds

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benchmarks" / "term_shares.py"


def _module():
    spec = importlib.util.spec_from_file_location("term_shares", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_parts_sum_to_q_and_the_penalty_goes_to_the_term_that_sets_c():
    """On random pairs (collisions, zone violations, infeasible paths among them) the parts
    add up to Q, and the whole penalty is the part of the largest constraint term."""
    ts = _module()
    cfg = load_scenario("default", ego={"distance": [10, 40]}, opponent={"distance": [10, 50]})
    rng = np.random.default_rng(0)
    scene = initial_scene(cfg, rng)
    se = action_to_strategy(rng.uniform(-1, 1, (24, 6)), *agent_bounds(cfg, "ego"))
    so = action_to_strategy(rng.uniform(-1, 1, (24, 6)), *agent_bounds(cfg, "opponent"))
    pay, _, _ = evaluate(scene, se, so)
    seen = set()
    for agent in ("ego", "opponent"):
        for i in range(24):
            for j in range(24):
                terms = pay.terms(agent, i, j)
                parts = ts.parts(terms, cfg)
                assert sum(parts.values()) == pytest.approx(terms["Q"], rel=1e-12, abs=1e-12)
                penalised = [k for k in ts.PENALTY_TERMS if parts[k] > 0]
                assert len(penalised) <= 1
                if penalised:
                    (k,) = penalised
                    seen.add(k)
                    assert parts[k] == pytest.approx(terms["penalty"])
    assert {"safety_zone", "curvature_excess"} <= seen  # the test saw both kinds of penalty


def test_a_tiny_run_writes_its_tables_and_figure_and_reports_again(tmp_path):
    out = tmp_path / "shares"
    cmd = [sys.executable, str(SCRIPT), "--episodes", "2", "--seeds", "1", "--scenes", "1",
           "--egos", "nominal", "--opponents", "nominal,gap_acceptance", "--out", str(out)]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=REPO)
    assert res.returncode == 0, res.stderr[-2000:]
    result = json.loads((out / "term_shares.json").read_text())
    assert result["aggregates"]["tournament"]["n"] == 2 * 2 * 2  # episodes x pairs x players
    assert result["aggregates"]["shipped equilibria"]["n"] == 4
    assert "| I_safe (eq. 9) |" in (out / "term_shares.md").read_text()
    assert (out / "term_shares.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    again = tmp_path / "again"
    res = subprocess.run([sys.executable, str(SCRIPT), "--report", str(out / "term_shares.json"),
                          "--out", str(again)], capture_output=True, text=True, timeout=300,
                         cwd=REPO)  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    assert (again / "term_shares.md").read_text() == (out / "term_shares.md").read_text()


def test_bad_arguments_are_refused_in_one_line(tmp_path, capsys):
    ts = _module()
    for argv, message in (
        (["--episodes", "0"], "--episodes must be >= 1, got 0"),
        (["--first-scene", "-1"], "--first-scene must be >= 0, got -1"),
        (["--report", str(tmp_path / "nope.json")], "is not a file; expected a term_shares.json"),
    ):
        with pytest.raises(SystemExit) as exc:
            ts.main(argv)
        assert exc.value.code == 2 and message in capsys.readouterr().err


def test_zone_reach_smoke():
    script = REPO / "benchmarks" / "zone_reach.py"
    res = subprocess.run([sys.executable, str(script), "--scenes", "1", "--strategies", "4"],
                         capture_output=True, text=True, timeout=300, cwd=REPO)  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.count("player-pairs") == 2
