"""baselines.table_critic: a safety critic fitted on payoff tables, its threshold
cross-validated on them, attached to a DQN that then plays through it."""

from __future__ import annotations

import json

import gymnasium
import numpy as np
import pytest

from baselines.lattice_oracle import payoff_table, save_table

LATTICE = {"ego": {"waypoints": [[0.4, 3.9, -4.5, 5.8]], "v_c": [4.0, 9.0, 13.0], "tau": [0.0]}}


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """Two tables of two scenes each against ``nominal``, and a DQN of their lattice."""
    from stable_baselines3 import DQN

    tmp = tmp_path_factory.mktemp("tables")
    paths = []
    for name, seeds in (("a", [3, 11]), ("b", [42, 5])):
        t = payoff_table(seeds, LATTICE, opponent="nominal", reference="nominal", processes=1)
        save_table(t, tmp / f"{name}.npz")
        paths.append(tmp / f"{name}.npz")
    env = gymnasium.make(
        "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0", opponent="nominal", lattice=LATTICE
    )
    model = DQN("MlpPolicy", env, seed=0)
    model.lattice = LATTICE  # as baselines.train stores it
    model.save(tmp / "seed1.zip")
    return paths, tmp / "seed1.zip"


def test_tables_with_a_shared_scene_or_another_lattice_are_refused(tables, tmp_path):
    from baselines.table_critic import load_tables

    paths, _ = tables
    with pytest.raises(ValueError, match="is in both"):
        load_tables([paths[0], paths[0]])
    with np.load(paths[1]) as f:
        other = {k: f[k] for k in f.files}
    other["lattice"] = np.array(json.dumps({"ego": {**LATTICE["ego"], "v_c": [5.0, 9.0, 13.0]}}))
    np.savez(tmp_path / "other.npz", **other)
    with pytest.raises(ValueError, match="another lattice"):
        load_tables([paths[0], tmp_path / "other.npz"])
    with pytest.raises(ValueError, match="at least one"):
        load_tables([])


def test_cross_validation_scores_each_left_out_table_as_the_rows_picked(tables):
    from agents.safety import shielded_rows
    from baselines.table_critic import (
        cross_validate,
        fit_on_tables,
        load_dqn,
        load_tables,
        q_values,
    )

    paths, model = tables
    loaded = load_tables(paths)
    result = cross_validate(loaded, [model], thresholds=(0.5, 1.0), epochs=2)
    assert [f["table"] for f in result["folds"]] == [0, 1]
    # fold 0: a critic on table b (the model's seed 1), the model played on table a
    critic = fit_on_tables([loaded[1]], 1, 1.0, 2)
    q = q_values(load_dqn(model, loaded[0]), loaded[0]["obs"])
    rows = shielded_rows(q, critic.unsafe_probability(loaded[0]["obs"]), 0.5)
    picked = loaded[0]["Q"][np.arange(2), rows]
    assert result["folds"][0]["0.5"]["Q_mean"] == pytest.approx(picked.mean())
    # threshold 1.0 refuses no row: the DQN's own argmax
    unshielded = loaded[0]["Q"][np.arange(2), q.argmax(axis=1)].mean()
    assert result["folds"][0]["1.0"]["Q_mean"] == pytest.approx(unshielded)
    total = result["total"]["0.5"]
    assert total["unsafe"] == sum(f["0.5"]["unsafe"] for f in result["folds"])
    by = {
        t: (result["total"][str(t)]["unsafe"], result["total"][str(t)]["Q_mean"])
        for t in (0.5, 1.0)
    }
    assert result["chosen"] == min(by, key=by.get)  # the fewest unsafe picks, then mean Q
    with pytest.raises(ValueError, match="at least 2 tables"):
        cross_validate(loaded[:1], [model])


def test_cross_validation_compares_shield_penalties_too(tables, tmp_path, capsys):
    """With penalties, each (threshold, penalty) pair is scored as the rows its shield
    picks; penalty 0 keeps the threshold's plain key; the command line takes the list and
    names a bad one."""
    from agents.safety import shielded_rows
    from baselines.table_critic import (
        cross_validate,
        cv_key,
        fit_on_tables,
        load_dqn,
        load_tables,
        main,
        q_values,
    )

    paths, model = tables
    loaded = load_tables(paths)
    result = cross_validate(loaded, [model], (0.5,), epochs=2, penalties=(0.0, 1e6))
    assert set(result["total"]) == {"0.5", "0.5@1e+06"} == {cv_key(0.5), cv_key(0.5, 1e6)}
    critic = fit_on_tables([loaded[1]], 1, 0.5, 2)
    q = q_values(load_dqn(model, loaded[0]), loaded[0]["obs"])
    p = critic.unsafe_probability(loaded[0]["obs"])
    rows = shielded_rows(q, p, 0.5, 1e6)  # a huge penalty: the safest row let through
    picked = loaded[0]["Q"][np.arange(2), rows].mean()
    assert result["folds"][0]["0.5@1e+06"]["Q_mean"] == pytest.approx(picked)
    assert result["chosen"] == 0.5 and result["chosen_penalty"] in (0.0, 1e6)
    with pytest.raises(ValueError, match="penalty must be"):
        cross_validate(loaded, [model], (0.5,), epochs=2, penalties=(-1.0,))
    args = ["cv", "--tables", *map(str, paths), "--models", str(model), "--epochs", "2"]
    assert main([*args, "--thresholds", "0.5", "--penalties", "0,10"]) == 0
    assert '"chosen_penalty"' in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main([*args, "--penalties", "0,lots"])
    assert "--penalties '0,lots'" in capsys.readouterr().err


def test_fit_attaches_a_critic_that_the_agent_plays(tables, tmp_path, capsys):
    from agents.sb3_agent import SB3Agent
    from baselines.table_critic import main

    paths, model = tables
    args = ["fit", "--tables", *map(str, paths), "--models", str(model), "--epochs", "2"]
    assert main([*args, "--threshold", "0.3", "--out", str(tmp_path)]) == 0
    agent = SB3Agent(tmp_path / "seed1_shielded.zip")
    assert agent.safety.threshold == 0.3 and agent.safety.info["scenes"] == 4
    record = json.loads((tmp_path / "seed1_shielded_critic.json").read_text())
    assert sorted(record["scene_seeds"]) == [3, 5, 11, 42] and record["seed"] == 1
    env = gymnasium.make(
        "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0", opponent="nominal", lattice=LATTICE
    )
    obs, info = env.reset(seed=0)
    row = agent.act(obs, info)
    p = agent.safety.unsafe_probability(obs)
    assert p[row] < 0.3 or row == int(np.argmin(p))
    # fit without its threshold, a model of another lattice: named errors
    with pytest.raises(SystemExit):
        main(args + ["--out", str(tmp_path)])
    assert "fit needs --threshold and --out" in capsys.readouterr().err
    from stable_baselines3 import DQN

    DQN("MlpPolicy", env, seed=0).save(tmp_path / "default.zip")
    bad = ["fit", "--tables", *map(str, paths), "--models", str(tmp_path / "default.zip")]
    assert main([*bad, "--threshold", "0.3", "--out", str(tmp_path)]) == 2
    assert "trained on the lattice" in capsys.readouterr().err


def test_unsure_scenes_are_those_where_no_row_is_clearly_safe():
    from agents.safety import SafetyCritic
    from baselines.table_critic import unsure_scenes

    def flat(p: float) -> SafetyCritic:  # the same unsafe probability p for every row
        logit = float(np.log(p / (1 - p)))
        w = (np.zeros((16, 3), np.float32),)
        return SafetyCritic(w, (np.full(3, logit, np.float32),), 0.5, {})

    drawn = unsure_scenes(flat(0.5), LATTICE, 25, stream=3, below=0.4)
    assert len(drawn) == 25 and drawn == unsure_scenes(flat(0.5), LATTICE, 25, 3, 0.4)
    assert drawn != unsure_scenes(flat(0.5), LATTICE, 25, stream=4, below=0.4)
    assert unsure_scenes(flat(0.5), LATTICE, 25, stream=3, below=0.6) == []
    with pytest.raises(ValueError, match="candidates must be >= 1, got 0"):
        unsure_scenes(flat(0.5), LATTICE, 0, stream=3)
    with pytest.raises(ValueError, match=r"below must be in \(0, 1\], got 0"):
        unsure_scenes(flat(0.5), LATTICE, 5, stream=3, below=0.0)


def test_mine_solves_the_unsure_scenes_into_a_table(tables, tmp_path, monkeypatch):
    import baselines.table_critic as tc

    paths, model = tables
    loaded = tc.load_tables(paths)
    picked = [7, 3]  # 3 is in table a already: left out
    monkeypatch.setattr(tc, "unsure_scenes", lambda *a, **k: picked)
    calls = {}

    def fake_table(seeds, lattice, opponent, reference, processes, progress):
        calls.update(seeds=seeds, opponent=opponent, reference=reference, lattice=lattice)
        return {"seeds": np.array(seeds)}

    monkeypatch.setattr("baselines.lattice_oracle.payoff_table", fake_table)
    out = tc.mine(loaded, model, candidates=10, stream=1, epochs=1, progress=False)
    assert calls["seeds"] == [7] and calls["opponent"] == "gtp" and calls["reference"] is None
    assert calls["lattice"] == LATTICE and out["seeds"].tolist() == [7]
    tc.mine(loaded, model, candidates=10, stream=1, epochs=1, progress=False, exclude=[9])
    assert calls["seeds"] == [7]
    picked.append(9)  # a held-out scene is never solved
    tc.mine(loaded, model, candidates=10, stream=1, epochs=1, progress=False, exclude=[9])
    assert calls["seeds"] == [7]
    monkeypatch.setattr(tc, "unsure_scenes", lambda *a, **k: [3])
    with pytest.raises(ValueError, match="no scene of 10 candidates is unsure"):
        tc.mine(loaded, model, candidates=10, stream=1, epochs=1, progress=False)


def test_a_critics_seed_is_its_models_training_seed_from_the_file_name():
    from baselines.table_critic import model_seed

    assert model_seed("models/dqn_oneshot_vs_gtp_capped/seeds/seed2.zip") == 2
    assert model_seed("runs/h18k/dqn_oneshot_discrete_vs_gtp_seed1/model.zip") == 1
    assert model_seed("models/dqn_oneshot_vs_gtp_capped.zip") == 0
