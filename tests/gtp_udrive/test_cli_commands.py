"""The command-line tools do what the README says: ``payoffs`` prints both players' terms,
``demo`` writes the three scenes' figures and summaries, ``simulate --mode receding``
reports the first decision's strategies."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gtp_env import evaluate, initial_scene, load_scenario
from gtp_udrive.cli import TERMS, main
from gtp_udrive.simulate import simulate

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_payoffs_prints_each_players_terms(capsys):
    assert main(["payoffs", "--scenario", "nominal"]) == 0
    out = capsys.readouterr().out
    assert "collision: True" in out and "at t = 7.85 s" in out
    scene = initial_scene(load_scenario("nominal"), 0)
    pay, _, _ = evaluate(scene, scene.nominal("ego"), scene.nominal("opponent"))
    rows = {ln.split()[0]: ln.split()[1:] for ln in out.splitlines()[3:]}
    assert list(rows) == list(TERMS)
    for k in TERMS:
        ego, opp = (float(x) for x in rows[k])
        assert ego == pytest.approx(float(pay.terms("ego")[k]), abs=5e-5)
        assert opp == pytest.approx(float(pay.terms("opponent")[k]), abs=5e-5)
    assert float(rows["Q"][0]) != float(rows["Q"][1])  # the columns are not one player twice


def test_demo_writes_three_scenes(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--certify-budget", "0"]) == 0
    printed = capsys.readouterr().out
    for scene in ("nominal", "case1", "case2"):
        folder = tmp_path / scene
        for fig in ("trajectories", "gtc", "speeds"):
            assert (folder / f"{fig}.png").read_bytes()[:8] == PNG_MAGIC, (scene, fig)
        summary = json.loads((folder / "summary.json").read_text())
        assert summary["scenario"] == scene and f"{scene} (" in printed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case1", "case2", "nominal"]


def test_simulate_receding_reports_the_first_decision(tmp_path):
    import gtp_env
    from gtp_env.registry import make_agent

    summary = simulate("case2", out=tmp_path, mode="receding", certify_budget=0)
    assert summary["decisions"] > 1
    # replay the first decision independently: GTP vs GTP from the same seed
    env = gtp_env.parallel_env("case2", mode="receding")
    obs, infos = env.reset(seed=0)
    agents = {a: make_agent("gtp") for a in env.possible_agents}
    actions = {}
    for a, agent in agents.items():
        agent.reset(seed=0)
        actions[a] = agent.act(obs[a], infos[a])
    _, _, _, _, infos = env.step(actions)
    for a in env.possible_agents:
        np.testing.assert_allclose(summary["strategies"][a], infos[a]["strategy"], atol=1e-4)
