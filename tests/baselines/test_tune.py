"""Optuna studies (baselines.tune): trials are real training runs, the study resumes, and
its records (chosen values, every trial) are written."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
import yaml

pytest.importorskip("optuna")

from test_train_smoke import ALGO_TINY  # noqa: E402 (the smoke tests' tiny settings)
from test_train_smoke import TINY as SMOKE  # noqa: E402

from baselines.tune import run_study, suggest  # noqa: E402

TINY = {
    "default": {
        **SMOKE["default"],
        "eval_freq": 64,
        "save_freq": 1000,
        "log_std_init_per_dim": [-3.0, -3.0, -2.0, -2.0, -1.0, -1.0],
    }
}


def test_study_trains_each_trial_resumes_and_records(tmp_path: Path):
    cfg = tmp_path / "tiny.yml"
    cfg.write_text(yaml.safe_dump(TINY))
    kw = dict(config=cfg, records_dir=tmp_path / "records", startup=1)
    study = run_study("ppo", "oneshot", "nominal", 2, 192, tmp_path / "study", **kw)
    assert len(study.trials) == 2
    # the same command with a larger total adds trials to the stored study
    study = run_study("ppo", "oneshot", "nominal", 3, 192, tmp_path / "study", **kw)
    assert [t.number for t in study.trials] == [0, 1, 2]
    runs = {t.user_attrs["run_dir"] for t in study.trials}
    assert len(runs) == 3 and all((Path(r) / "evaluations.npz").exists() for r in runs)
    doc = yaml.safe_load((tmp_path / "records" / "ppo_oneshot_vs_nominal.yml").read_text())
    assert doc["trials_complete"] == 3 and doc["best_value"] == pytest.approx(
        study.best_value, abs=1e-5
    )
    assert doc["base_config"] == str(cfg)
    shift = study.best_params["log_std_shift"]
    assert doc["chosen"]["log_std_init_per_dim"][0] == pytest.approx(-3.0 + shift, abs=1e-4)
    assert doc["chosen"]["batch_size"] <= doc["chosen"]["n_steps"] * 2
    with open(tmp_path / "records" / "ppo_oneshot_vs_nominal_trials.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["number"] for r in rows] == ["0", "1", "2"]
    assert {"value", "params_learning_rate", "user_attrs_run_dir"} <= set(rows[0])


@pytest.mark.parametrize("algo, env", [("sac", "oneshot"), ("dqn", "oneshot_discrete")])
def test_sac_and_dqn_studies_train_with_the_values_they_record(tmp_path: Path, algo, env):
    tiny = {"default": {**SMOKE["default"], **ALGO_TINY[algo], "eval_freq": 64}}
    cfg = tmp_path / "tiny.yml"
    cfg.write_text(yaml.safe_dump(tiny))
    study = run_study(
        algo, env, "nominal", 1, 192, tmp_path / "study", config=cfg,
        records_dir=tmp_path / "records", startup=1,
    )  # fmt: skip
    (trial,) = study.trials
    doc = yaml.safe_load((tmp_path / "records" / f"{algo}_{env}_vs_nominal.yml").read_text())
    chosen = doc["chosen"]
    assert "learning_rate" in chosen and chosen["policy_kwargs"]["net_arch"][0] in (64, 128, 256)
    # the trial's run trained with exactly the values the record gives as chosen
    (entry,) = yaml.safe_load(
        (Path(trial.user_attrs["run_dir"]) / "config.yml").read_text()
    ).values()
    for key, value in chosen.items():
        assert entry[key] == value, key


def test_bad_arguments_are_named(tmp_path: Path):
    import optuna

    with pytest.raises(ValueError, match="no search space for algo 'a2c'"):
        suggest(optuna.trial.FixedTrial({}), "a2c", {})
    with pytest.raises(ValueError, match="--trials and --timesteps"):
        run_study("ppo", "oneshot", "nominal", 0, 100, tmp_path)
