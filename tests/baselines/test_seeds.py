"""Several training seeds of one configuration (baselines.seeds) and their learning
curves (baselines.curves): the median-seed choice, resuming a series, shipping."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from test_train_smoke import TINY as SMOKE  # the smoke tests' tiny settings

from baselines.curves import band, load_curve, on_common_wall, plot_learning_curves
from baselines.heldout import check_disjoint, evaluate_series, heldout_seeds, run_scene_seeds
from baselines.seeds import median_seed, parse_seeds, run_seeds, series_name, ship

TINY = {
    "default": {
        **SMOKE["default"],
        "eval_freq": 64,
        "save_freq": 1000,
        "n_steps": 32,
        "batch_size": 32,
        "n_epochs": 1,
    }
}


def test_median_seed_is_the_middle_final_evaluation_not_the_best():
    records = {0: {"final_eval": -0.30}, 1: {"final_eval": -0.20}, 2: {"final_eval": -0.25}}
    assert median_seed(records) == 2
    # even count: the worse of the two middle ones; ties by seed
    records[3] = {"final_eval": -0.40}
    assert median_seed(records) == 0
    assert (
        median_seed({6: {"final_eval": -1.0}, 5: {"final_eval": -1.0}, 4: {"final_eval": -1.0}})
        == 5
    )
    with pytest.raises(ValueError, match="no finished seeds"):
        median_seed({})


def test_parse_seeds_names_the_bad_value():
    assert parse_seeds("0,1,2") == [0, 1, 2]
    for bad in ("0,x", "", "1,1", "-1"):
        with pytest.raises(ValueError, match="--seeds"):
            parse_seeds(bad)


def test_band_is_students_t_over_seeds():
    y = np.array([[0.0, 1.0], [2.0, 1.0], [4.0, 1.0]])
    mean, half = band(y)
    np.testing.assert_allclose(mean, [2.0, 1.0])
    np.testing.assert_allclose(half, [4.303 * 2.0 / math.sqrt(3), 0.0])
    assert band(y[:1])[1].tolist() == [0.0, 0.0]


def test_wall_grid_stops_at_the_shortest_run():
    a = {"steps": np.array([1, 2]), "wall_s": np.array([0.0, 10.0]), "mean": np.array([0.0, 1.0])}
    b = {"steps": np.array([1, 2]), "wall_s": np.array([0.0, 5.0]), "mean": np.array([0.0, 1.0])}
    grid, ys = on_common_wall([a, b], points=3)
    np.testing.assert_allclose(grid, [0.0, 2.5, 5.0])
    np.testing.assert_allclose(ys, [[0.0, 0.25, 0.5], [0.0, 0.5, 1.0]])
    b["wall_s"] = np.full(2, np.nan)
    assert on_common_wall([a, b]) is None


def test_seeds_series_resumes_ships_the_median_and_draws_curves(tmp_path: Path):
    cfg = tmp_path / "tiny.yml"
    cfg.write_text(yaml.safe_dump(TINY))
    out = tmp_path / "runs"
    kw = dict(out_dir=out, timesteps=256, config=cfg, progress=False)
    manifest = run_seeds("ppo", "oneshot", "nominal", [0, 1, 2], **kw)
    name = series_name("ppo", "oneshot", "nominal")
    assert name == "ppo_oneshot_vs_nominal"
    assert json.loads((out / f"{name}_seeds.json").read_text()) == manifest
    assert sorted(manifest["seeds"]) == ["0", "1", "2"]
    finals = {int(s): r["final_eval"] for s, r in manifest["seeds"].items()}
    assert len(set(finals.values())) == 3  # the seeds train different policies
    assert manifest["chosen_seed"] == sorted(finals, key=lambda s: -finals[s])[1]
    for rec in manifest["seeds"].values():
        assert rec["num_timesteps"] >= 256 and rec["steps_per_s"] > 0
        curve = load_curve(rec["run_dir"])
        assert len(curve["steps"]) == len(curve["wall_s"]) >= 3
        assert np.all(np.diff(curve["wall_s"]) > 0)
    # a second call keeps the finished runs (no new run folders) and the same manifest
    again = run_seeds("ppo", "oneshot", "nominal", [0, 1, 2], **kw)
    assert again == manifest
    assert len([p for p in out.glob(f"{name}_seed*") if p.is_dir()]) == 3
    models = tmp_path / "models"
    target = ship(manifest, "ppo_test", models, reference_agent="nominal")
    chosen = Path(manifest["seeds"][str(manifest["chosen_seed"])]["run_dir"])
    assert target.read_bytes() == (chosen / "model.zip").read_bytes()
    for f in ("curves.png", "seeds.json", "summary.json", "evaluations.npz", "eval_clock.npz"):
        assert (models / "ppo_test" / f).stat().st_size > 0
    # every seed's final model beside it, for evaluate --training-seeds; a stale one removed
    (models / "ppo_test" / "seeds" / "seed7.zip").write_bytes(b"old")
    ship(manifest, "ppo_test", models)
    shipped = sorted(p.name for p in (models / "ppo_test" / "seeds").iterdir())
    assert shipped == ["seed0.zip", "seed1.zip", "seed2.zip"]
    for seed, rec in manifest["seeds"].items():
        copy = models / "ppo_test" / "seeds" / f"seed{seed}.zip"
        assert copy.read_bytes() == (Path(rec["run_dir"]) / "model.zip").read_bytes()
    # held-out: every seed's final model and a reference on the tournament's scenes
    doc = evaluate_series(
        out / f"{name}_seeds.json",
        "nominal",
        tmp_path / "heldout",
        references=["nominal"],
        episodes=3,
        sets=1,
        progress=False,
    )
    assert sorted(doc["per_seed"]) == ["seed0", "seed1", "seed2"]
    qs = [v["Q_ego"] for v in doc["per_seed"].values()]
    assert doc["median_over_seeds"]["Q_ego"] == pytest.approx(float(np.median(qs)))
    assert np.isfinite(doc["references"]["nominal"]["Q_ego"])
    assert 0.0 <= doc["references"]["nominal"]["cleared"] <= 1.0
    assert json.loads((tmp_path / "heldout" / "heldout.json").read_text()) == doc


def test_cleared_rate_counts_clears_before_the_censor_without_collision(tmp_path: Path):
    from baselines.heldout import cleared_rate

    rows = ["ego,clear_time,collision", "a,6.0,0.0", "a,30.0,0.0", "a,7.0,1.0", "b,5.0,0.0"]
    (tmp_path / "e.csv").write_text("\n".join(rows) + "\n")
    assert cleared_rate(tmp_path / "e.csv", 30.0) == {"a": pytest.approx(1 / 3), "b": 1.0}


def test_heldout_scenes_must_miss_the_runs_scenes(tmp_path: Path):
    from baselines.train import EVAL_SEED0

    run = tmp_path / "run"
    run.mkdir()
    (run / "args.yml").write_text(yaml.safe_dump({"seed": 3}))
    entry = {"scene_pool": 5, "n_eval_episodes": 4}
    (run / "config.yml").write_text(
        yaml.safe_dump({"gtp_env/UnprotectedLeftTurnOneShot-v0": entry})
    )
    seeds = run_scene_seeds(run)
    pool = {int(s) for s in np.random.default_rng(3).integers(0, 2**31 - 1, 5)}
    assert seeds == pool | set(range(EVAL_SEED0, EVAL_SEED0 + 4))
    check_disjoint([run], heldout_seeds(100, 2))  # the default held-out scenes miss them
    with pytest.raises(ValueError, match=rf"\[{EVAL_SEED0 + 2}\] were used by the run"):
        check_disjoint([run], [1, EVAL_SEED0 + 2])


def test_scene_reference_plays_the_runs_evaluation_scenes(tmp_path: Path):
    import gtp_env
    from baselines.curves import scene_reference
    from baselines.train import EVAL_SEED0

    run = tmp_path / "run"
    run.mkdir()
    (run / "args.yml").write_text(yaml.safe_dump({"opponent": "nominal", "seed": 0}))
    entry = {"n_eval_episodes": 2}
    (run / "config.yml").write_text(
        yaml.safe_dump({"gtp_env/UnprotectedLeftTurnOneShot-v0": entry})
    )
    from gtp_env.registry import make_agent

    env, nominal = gtp_env.parallel_env(mode="one_shot"), make_agent("nominal")
    qs = []
    for seed in (EVAL_SEED0, EVAL_SEED0 + 1):  # the run's two evaluation scenes
        obs, infos = env.reset(seed=seed)
        *_, infos = env.step({a: nominal.act(obs[a], infos[a]) for a in env.agents})
        qs.append(infos["ego"]["payoff_terms"]["Q"])
    assert scene_reference(run, "nominal") == pytest.approx(-np.mean(qs))
    (run / "args.yml").write_text(yaml.safe_dump({"opponent": "self", "seed": 0}))
    with pytest.raises(ValueError, match="self-play run"):
        scene_reference(run, "nominal")


def test_curves_refuse_a_folder_that_is_not_a_run(tmp_path: Path):
    with pytest.raises(FileNotFoundError, match="evaluations.npz"):
        plot_learning_curves([tmp_path], tmp_path / "c.png")
    with pytest.raises(ValueError, match="at least one"):
        plot_learning_curves([], tmp_path / "c.png")
