"""Several training seeds of an RLlib pair (baselines.rllib_seeds): the median choice, the
refusals, and the shipped folder the resolver and ``--training-seeds`` read."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.resolve import MODELS_ENV, resolve_agent
from baselines.rllib_seeds import build_manifest, main, ship

SHIPPED = Path(__file__).resolve().parents[2] / "models" / "rllib_receding_independent"
MODULE_FILES = ("class_and_ctor_args.pkl", "metadata.json", "module_state.pkl")


def fake_run(root: Path, seed: int, ego: float, opp: float, policies="independent") -> Path:
    """A finished run folder: the shipped pair's modules, records saying ``seed`` and a last
    evaluation of mean -Q ``ego`` / ``opp`` over 4 scenes (its module state marked)."""
    run = root / f"rllib_ppo_receding_{policies}_seed{seed}"
    mods = run / "checkpoint" / "learner_group" / "learner" / "rl_module"
    mods.mkdir(parents=True)
    (run / "checkpoint" / "rllib_checkpoint.json").write_text("{}")
    for name in MODULE_FILES:
        shutil.copyfile(SHIPPED / name, mods / name)
    for module in ("ego", "opponent"):
        shutil.copytree(SHIPPED / module, mods / module)
    (mods / "ego" / "seed.txt").write_text(str(seed))  # which seed's modules a copy holds
    args = {"env_id": "gtp_env/UnprotectedLeftTurn-v0", "policies": policies, "timesteps": 500}
    (run / "args.yml").write_text(yaml.safe_dump({**args, "seed": seed}))
    (run / "summary.json").write_text(
        json.dumps({"num_timesteps": 512, "learn_time_s": 9.0, "steps_per_s": 56.9})
    )
    np.savez(
        run / "evaluations.npz",
        timesteps=np.array([256, 512]),
        results_ego=np.full((2, 4), ego),
        results_opponent=np.full((2, 4), opp),
        collision=np.zeros((2, 4)),
    )
    return run


def test_the_median_pair_is_shipped_with_every_seed(tmp_path, monkeypatch):
    runs = [
        fake_run(tmp_path, 0, -0.30, -0.30),  # the pair's final -Q: -0.30
        fake_run(tmp_path, 1, -0.20, -0.30),  # -0.25: the best, not chosen
        fake_run(tmp_path, 2, -0.40, -0.30),  # -0.35
    ]
    manifest = build_manifest(runs)
    assert manifest["chosen_seed"] == 0
    assert manifest["seeds"]["1"]["final_eval"] == pytest.approx(-0.25)
    assert manifest["name"] == "rllib_ppo_receding_independent"
    models = tmp_path / "models"
    (models / "rllib_receding_independent").mkdir(parents=True)
    (models / "rllib_receding_independent" / "stale.pkl").write_text("old")
    folder = ship(manifest, "rllib_receding_independent", models)
    assert not (folder / "stale.pkl").exists()  # the old folder replaced whole
    for k in (0, 1, 2):
        assert (folder / "seeds" / f"seed{k}" / "ego" / "seed.txt").read_text() == str(k)
        assert (folder / "seeds" / f"seed{k}" / "evaluations.npz").is_file()
    assert (folder / "ego" / "seed.txt").read_text() == "0"  # the chosen seed's modules
    assert json.loads((folder / "seeds.json").read_text())["chosen_seed"] == 0
    monkeypatch.setenv(MODELS_ENV, str(models))
    spec = resolve_agent("rllib_independent", "ego", "receding")
    assert [m["seed"] for m in spec["training_seeds"]] == [0, 1, 2]
    # the shipped folder's seeds are valid runs again (a fourth seed added later)
    again = build_manifest([*sorted((folder / "seeds").iterdir()), fake_run(tmp_path, 3, -1, -1)])
    assert sorted(again["seeds"]) == ["0", "1", "2", "3"]


def test_seeds_of_other_configurations_or_twice_are_refused(tmp_path, capsys):
    a = fake_run(tmp_path / "a", 0, -0.3, -0.3)
    b = fake_run(tmp_path / "b", 1, -0.3, -0.3, policies="shared")
    with pytest.raises(ValueError, match=r"differ from .*the seeds must be one configuration"):
        build_manifest([a, b])
    with pytest.raises(ValueError, match=r"each seed once: got seeds \[0, 0\]"):
        build_manifest([a, fake_run(tmp_path / "c", 0, -0.3, -0.3)])
    assert main([str(tmp_path / "nothing")]) == 2
    assert "no args.yml; not a finished RLlib training run" in capsys.readouterr().err
