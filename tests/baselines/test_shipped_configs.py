"""The hyper-parameter files still train what the shipped models were trained with.

Each shipped series' ``models/<name>/config.yml`` is the merged entry its run read
(:func:`baselines.hyperparams.load_hyperparams`); retraining it with ``gtp-udrive train``
(or ``python -m baselines.seeds``) on today's ``configs/baselines/`` must read the same
values, or the shipped figures no longer describe what the files train.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from baselines.hyperparams import load_hyperparams

MODELS = Path(__file__).resolve().parents[2] / "models"
CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "baselines"

SHIPPED = {
    # the series of models/README.md and the file each was trained with (None: the
    # algorithm's own configs/baselines/<algo>.yml)
    "ppo_oneshot_vs_gtp": None,
    "ppo_oneshot_vs_nominal": None,
    "ppo_oneshot_selfplay": None,
    "ppo_oneshot_population": None,
    "ppo_receding_vs_nominal": None,
    "ppo_receding_vs_gtp": None,
    "ppo_receding_selfplay": None,
    "sac_oneshot_vs_gtp": None,
    "sac_oneshot_vs_nominal": None,
    "sac_oneshot_selfplay": None,
    "sac_receding_vs_nominal": None,
    "sac_receding_vs_gtp": None,
    "dqn_oneshot_vs_nominal": None,
    "dqn_oneshot_vs_gtp": None,
    "dqn_oneshot_vs_gtp_capped": "dqn_capped.yml",
    "dqn_oneshot_vs_gtp_shielded": "dqn_capped.yml",
    "dqn_oneshot_population_shielded": "dqn_capped.yml",
}


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_configs_train_what_the_shipped_model_was_trained_with(name):
    folder = MODELS / name
    manifest = json.loads((folder / "seeds.json").read_text())
    ((env_id, shipped),) = yaml.safe_load((folder / "config.yml").read_text()).items()
    assert env_id == manifest["env_id"]
    config = SHIPPED[name] and CONFIGS / SHIPPED[name]
    today = load_hyperparams(manifest["algo"], env_id, manifest["opponent"], config)
    differ = {k: (today.get(k), shipped.get(k)) for k in set(today) | set(shipped)}
    differ = {k: v for k, v in differ.items() if v[0] != v[1]}
    assert not differ, f"{name}: (configs today, shipped) differ in {differ}"


def test_every_shipped_series_is_listed():
    """Every series trained by ``baselines.train`` (its manifest names the SB3 algorithm)
    is held to its config above."""
    trained = {
        p.parent.name
        for p in MODELS.glob("*/seeds.json")
        if json.loads(p.read_text()).get("algo") in ("ppo", "sac", "dqn")
        and (p.parent / "config.yml").is_file()
        and len(yaml.safe_load((p.parent / "config.yml").read_text())) == 1
    }
    assert trained - set(SHIPPED) == set()
