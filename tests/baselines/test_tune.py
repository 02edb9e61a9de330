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

from baselines.tune import run_study, shipped_params, suggest  # noqa: E402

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


SHIPPED = {  # every tuned key set, as a shipped entry does, on values of the search space
    "sac": {"learning_rate": 1e-3, "batch_size": 64, "tau": 0.01, "gradient_steps": 1,
            "learning_starts": 500},
    "dqn": {"learning_rate": 1e-3, "batch_size": 32, "train_freq": 4,
            "target_update_interval": 250, "exploration_fraction": 0.3,
            "exploration_final_eps": 0.05},
}  # fmt: skip


@pytest.mark.parametrize("algo, env", [("sac", "oneshot"), ("dqn", "oneshot_discrete")])
def test_sac_and_dqn_studies_score_the_shipped_values_first_and_record_what_they_ran(
    tmp_path: Path, algo, env
):
    entry = {**SMOKE["default"], **ALGO_TINY[algo], **SHIPPED[algo], "eval_freq": 64}
    entry["policy_kwargs"] = {"net_arch": [64, 64]}
    cfg = tmp_path / "tiny.yml"
    cfg.write_text(yaml.safe_dump({"default": entry}))
    study = run_study(
        algo, env, "nominal", 2, 192, tmp_path / "study", config=cfg,
        records_dir=tmp_path / "records", startup=1,
    )  # fmt: skip
    first, second = study.trials
    doc = yaml.safe_load((tmp_path / "records" / f"{algo}_{env}_vs_nominal.yml").read_text())
    # the first trial is the shipped entry, so the record says what the shipped values score
    assert first.params == {**SHIPPED[algo], "width": 64}
    assert doc["shipped"] == {"trial": 0, "value": pytest.approx(first.value, abs=1e-5)}
    # each trial's run trained with exactly the values the search gave it
    for trial in (first, second):
        run = Path(trial.user_attrs["run_dir"])
        (ran,) = yaml.safe_load((run / "config.yml").read_text()).values()
        for key in SHIPPED[algo]:
            assert ran[key] == trial.params[key], key
        assert ran["policy_kwargs"]["net_arch"] == [trial.params["width"]] * 2
    assert set(doc["chosen"]) == {*SHIPPED[algo], "policy_kwargs"}


def test_shipped_values_outside_the_space_are_not_enqueued():
    entry = {**SHIPPED["sac"], "policy_kwargs": {"net_arch": [64, 64]}}
    assert shipped_params("sac", entry) == {**SHIPPED["sac"], "width": 64}
    assert shipped_params("sac", {**entry, "tau": 0.3}) is None  # not a choice
    assert shipped_params("sac", {**entry, "learning_rate": 0.1}) is None  # out of range
    assert shipped_params("sac", {k: v for k, v in entry.items() if k != "tau"}) is None


def test_bad_arguments_are_named(tmp_path: Path):
    import optuna

    with pytest.raises(ValueError, match="no search space for algo 'a2c'"):
        suggest(optuna.trial.FixedTrial({}), "a2c", {})
    with pytest.raises(ValueError, match="no search space for algo 'a2c'"):
        shipped_params("a2c", {})
    with pytest.raises(ValueError, match="--trials and --timesteps"):
        run_study("ppo", "oneshot", "nominal", 0, 100, tmp_path)
    # a trial shorter than the config's eval_freq would have no evaluation to score it
    with pytest.raises(ValueError, match=r"--timesteps 2000: .* eval_freq \(10000 steps\)"):
        run_study("ppo", "oneshot", "self", 1, 2000, tmp_path / "short")
    assert not (tmp_path / "short" / "study.db").exists()
    assert not (tmp_path / "short").exists()  # refused before anything is written


def test_a_decayed_learning_rate_is_tuned_as_its_start():
    """The shipped receding self-play entry decays its rate (``lin_5.0e-4``): its first
    trial scores that entry, and every trial keeps the decay, from the sampled start."""
    import optuna

    base = {"learning_rate": "lin_5.0e-4", "n_steps": 64, "batch_size": 64, "n_epochs": 10,
            "clip_range": 0.2, "policy_kwargs": {"net_arch": [64, 64]}}  # fmt: skip
    params = shipped_params("ppo", base)
    assert params["learning_rate"] == 5.0e-4
    values = suggest(optuna.trial.FixedTrial(params), "ppo", base)
    assert values["learning_rate"] == "lin_0.0005"
    from baselines.hyperparams import with_schedules

    schedule = with_schedules(values)["learning_rate"]
    assert schedule(1.0) == pytest.approx(5.0e-4) and schedule(0.0) == 0.0
    # a constant rate stays a constant; a rate that is neither is not enqueued
    assert suggest(optuna.trial.FixedTrial(params), "ppo", {**base, "learning_rate": 1e-3})[
        "learning_rate"
    ] == pytest.approx(5.0e-4)
    assert shipped_params("ppo", {**base, "learning_rate": "cosine"}) is None
