"""baselines.safety_critic: a critic trained on a DQN run's scenes, stored in its model."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.baselines.test_train_smoke import _config, _train


@pytest.fixture(scope="module")
def dqn_run(tmp_path_factory):
    """A tiny one-shot DQN run against ``gtp`` on a pool of 3 scenes (their answers cached)."""
    tmp = tmp_path_factory.mktemp("critic")
    cfg = _config(tmp, "dqn", scene_pool=3, n_envs=1)
    return _train(tmp, "--algo dqn --env oneshot_discrete --opponent gtp --timesteps 100", cfg)


def test_the_critic_scenes_are_the_pool_then_new_ones_of_the_seed(dqn_run):
    from baselines.safety_critic import critic_scenes, run_setup

    setup = run_setup(dqn_run)
    assert len(setup["pool"]) == 3 and setup["opponent"] == "gtp"
    seeds = critic_scenes(setup, 2)
    assert seeds[:3] == setup["pool"] and len(set(seeds)) == 5
    assert critic_scenes(setup, 2) == seeds  # drawn from the training seed
    with pytest.raises(ValueError, match="extra scenes must be >= 0, got -1"):
        critic_scenes(setup, -1)


def test_the_cli_writes_a_shielded_run_folder_that_plays_the_env(dqn_run, tmp_path):
    import gymnasium

    from agents.sb3_agent import SB3Agent
    from baselines.heldout import run_scene_seeds
    from baselines.safety_critic import main, shielded_name

    args = [str(dqn_run), "--out", str(tmp_path), "--extra-scenes", "2", "--epochs", "2"]
    assert main([*args, "--processes", "1", "--no-progress"]) == 0
    folder = tmp_path / shielded_name(dqn_run)
    record = json.loads((folder / "critic.json").read_text())
    assert record["scenes"] == 5 and record["pool_scenes"] == 3 and len(record["scene_seeds"]) == 5
    # the held-out check counts the critic's scenes among the run's
    assert set(record["scene_seeds"]) <= run_scene_seeds(folder)
    assert run_scene_seeds(dqn_run) < run_scene_seeds(folder)
    agent = SB3Agent(folder / "model.zip")
    assert agent.safety.threshold == 0.02 and agent.safety.info["scenes"] == 5
    env = gymnasium.make("gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0", opponent="nominal")
    obs, info = env.reset(seed=0)
    row = agent.act(obs, info)
    assert 0 <= row < env.action_space.n
    p = agent.safety.unsafe_probability(obs)
    assert p[row] < 0.02 or row == int(np.argmin(p))
    assert main([str(folder), "--out", str(tmp_path)]) == 2  # not twice


def test_a_series_is_shielded_seed_by_seed_with_its_chosen_seed(dqn_run, tmp_path):
    from baselines.safety_critic import shield_series

    manifest = tmp_path / "x_seeds.json"
    manifest.write_text(
        json.dumps({"name": "x", "seeds": {"0": {"run_dir": str(dqn_run)}}, "chosen_seed": 0})
    )
    out = shield_series(manifest, tmp_path / "out", extra=0, epochs=1, processes=1, progress=False)
    doc = json.loads(out.read_text())
    assert out.name == "x_shielded_seeds.json" and doc["chosen_seed"] == 0
    assert (Path(doc["seeds"]["0"]["run_dir"]) / "model.zip").is_file()
    assert doc["seeds"]["0"]["critic"]["scenes"] == 3
    # the CLI ships the chosen seed with its critic's record and the DQN's curves
    from baselines.safety_critic import main

    models = tmp_path / "models"
    args = ["--out", str(tmp_path / "cli"), "--extra-scenes", "0", "--epochs", "1"]
    args += ["--processes", "1", "--no-progress", "--ship", "x_shielded", "--models", str(models)]
    assert main([str(manifest), *args]) == 0
    assert (models / "x_shielded.zip").is_file()
    for name in ("critic.json", "seeds.json", "curves.png", "evaluations.npz"):
        assert (models / "x_shielded" / name).is_file(), name


def test_the_cli_names_a_folder_that_is_not_a_run(tmp_path, capsys):
    from baselines.safety_critic import main

    assert main([str(tmp_path), "--out", str(tmp_path / "m.zip")]) == 2
    assert "args.yml not found: expected a one-shot DQN run folder" in capsys.readouterr().err


def test_against_a_mixture_the_critic_learns_the_union_of_its_members(tmp_path):
    from baselines.safety_critic import experience, run_setup

    members = {"nominal": 1, "cautious": 1, "random": 0}
    cfg = _config(tmp_path, "dqn", scene_pool=4, n_envs=1, opponent_kwargs={"members": members})
    run = _train(
        tmp_path, "--algo dqn --env oneshot_discrete --opponent mixture --timesteps 100", cfg
    )
    seeds = run_setup(run)["pool"]
    data = experience(run, seeds, processes=1, progress=False)
    assert sorted(data["per_opponent"]) == ["cautious", "nominal"]  # weight 0: left out
    from agents.safety import unsafe_rows
    from baselines.lattice_oracle import payoff_table

    each = [
        payoff_table(seeds, None, opponent=m, reference=None, processes=1)
        for m in ("nominal", "cautious")
    ]
    union = np.logical_or(*[unsafe_rows(t["Q"], t["collision"]) for t in each])
    np.testing.assert_array_equal(data["unsafe"], union)
    both = experience(run, seeds, processes=1, progress=False, label="both")
    union = np.logical_or(
        *[unsafe_rows(t["Q"], t["collision"], t["opponent_safety_zone"]) for t in each]
    )
    np.testing.assert_array_equal(both["unsafe"], union)
    assert both["unsafe"].sum() >= data["unsafe"].sum()
    with pytest.raises(ValueError, match=r"label must be one of \('ego', 'both'\), got 'x'"):
        experience(run, seeds, processes=1, progress=False, label="x")
