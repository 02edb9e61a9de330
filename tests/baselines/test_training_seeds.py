"""``gtp-udrive evaluate --training-seeds``: seed k of the tournament plays training seed k
of each shipped model, so its confidence intervals cover the spread over training seeds."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from agents.resolve import MODELS_ENV, at_training_seed, resolve_agent, training_seed_models
from baselines import tournament_play
from baselines.tournament import run_tournament

REPO = Path(__file__).resolve().parents[2]
SHIPPED = REPO / "models"
FAST = dict(episodes=2, workers=1, br_budget=0, chunk=1, progress=False, base_seed=7)
"""A small one-shot run in this process (ppo decides once per episode: fast)."""


def _rows(out: Path) -> list[dict]:
    with open(out / "episodes.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture
def two_seed_models(tmp_path, monkeypatch) -> Path:
    """A models folder whose ``ppo`` ego ships two different training seeds (seed 0 is the
    shipped model), the shipped models' folder replaced by it."""
    models = tmp_path / "models"
    (models / "ppo_oneshot_vs_nominal" / "seeds").mkdir(parents=True)
    src = SHIPPED / "ppo_oneshot_vs_nominal" / "seeds"
    shutil.copyfile(src / "seed0.zip", models / "ppo_oneshot_vs_nominal.zip")
    for k in (0, 1):
        shutil.copyfile(
            src / f"seed{k}.zip", models / "ppo_oneshot_vs_nominal/seeds" / f"seed{k}.zip"
        )
    monkeypatch.setenv(MODELS_ENV, str(models))
    return models


def test_shipped_models_ship_their_training_seeds_and_the_alias_is_one_of_them():
    spec = resolve_agent("ppo_gtp", "ego", "one_shot")
    seeds = spec["training_seeds"]
    assert [m["seed"] for m in seeds] == [0, 1, 2]
    manifest = json.loads((SHIPPED / "ppo_oneshot_vs_gtp" / "seeds.json").read_text())
    chosen = seeds[manifest["chosen_seed"]]["path"]
    assert Path(chosen).read_bytes() == Path(spec["path"]).read_bytes()  # the median seed
    assert at_training_seed(spec, 2)["path"] == seeds[2]["path"]
    with pytest.raises(ValueError, match=r"'ppo_gtp' ships 3 training seeds.*number 4"):
        at_training_seed(spec, 3)
    gtp = resolve_agent("gtp", "opponent", "one_shot")
    assert at_training_seed(gtp, 2) == gtp  # a registered agent has no training seeds


def test_training_seed_folder_with_a_stray_file_is_refused(tmp_path):
    (tmp_path / "seeds").mkdir()
    (tmp_path / "seeds" / "seed0.zip").write_bytes(b"")
    assert [m["seed"] for m in training_seed_models(tmp_path)] == [0]
    (tmp_path / "seeds" / "best.zip").write_bytes(b"")
    with pytest.raises(ValueError, match=r"best\.zip: expected training seed models named"):
        training_seed_models(tmp_path)


def test_each_seed_plays_its_own_training_seed(tmp_path, two_seed_models):
    run_tournament(
        ["ppo"], ["nominal"], seeds=2, out_dir=tmp_path / "both", training_seeds=True, **FAST
    )
    meta = json.loads((tmp_path / "both" / "tournament.json").read_text())
    assert meta["training_seeds"] == ["ppo"]
    assert "training seed k of ppo" in (tmp_path / "both" / "results.md").read_text()
    played = _rows(tmp_path / "both")

    def cells(rows, k):  # seed k's episodes, without the timing
        return [{c: v for c, v in r.items() if c != "wall_time_s"} for r in rows if r["seed"] == k]

    alone = {}
    for k in ("0", "1"):  # each model given by its path plays both seeds' scenes
        path = two_seed_models / "ppo_oneshot_vs_nominal" / "seeds" / f"seed{k}.zip"
        run_tournament([f"ppo={path}"], ["nominal"], seeds=2, out_dir=tmp_path / k, **FAST)
        alone[k] = _rows(tmp_path / k)
    assert cells(played, "0") == cells(alone["0"], "0")
    assert cells(played, "1") == cells(alone["1"], "1")
    assert cells(played, "1") != cells(alone["0"], "1")  # the seeds' models drive differently


def test_more_seeds_than_training_seeds_fails_before_playing(
    tmp_path, two_seed_models, monkeypatch
):
    def fail(task):
        raise AssertionError("played")

    monkeypatch.setattr(tournament_play, "run_chunk", fail)
    with pytest.raises(ValueError, match=r"'ppo' ships 2 training seeds, fewer than --seeds \(3\)"):
        run_tournament(
            ["ppo"], ["nominal"], seeds=3, out_dir=tmp_path / "o", training_seeds=True, **FAST
        )
    with pytest.raises(ValueError, match="none of the agents ships its training seeds"):
        run_tournament(
            ["gtp"], ["nominal"], seeds=1, out_dir=tmp_path / "o", training_seeds=True, **FAST
        )
    assert not (tmp_path / "o" / "results.csv").exists()
