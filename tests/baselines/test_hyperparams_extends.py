"""A hyper-parameter file that ``extends:`` another holds only what it changes.

Variant files (a tuned learner, a wrapper) are trained like the shipped file they start
from except for the values they set (:func:`baselines.hyperparams.read_config`).
"""

from __future__ import annotations

import pytest
import yaml

from baselines.hyperparams import CONFIG_DIR, load_hyperparams

ONESHOT = "gtp_env/UnprotectedLeftTurnOneShot-v0"
RECEDING = "gtp_env/UnprotectedLeftTurn-v0"

BASE = {
    "default": {"learning_rate": 1.0e-3, "n_steps": 64, "policy_kwargs": {"net_arch": [64]}},
    ONESHOT: {
        "n_timesteps": 100,
        "opponents": {
            "gtp": {"scene_pool": 10, "n_timesteps": 500},
            "nominal": {"n_timesteps": 300},
        },
    },
}


def write(path, data):
    path.write_text(yaml.safe_dump(data))
    return path


def test_an_override_changes_only_the_values_it_sets(tmp_path):
    write(tmp_path / "base.yml", BASE)
    over = write(
        tmp_path / "over.yml",
        {
            "extends": "base.yml",
            "default": {"policy_kwargs": {"net_arch": [256]}},
            ONESHOT: {"opponents": {"gtp": {"learning_rate": 3.0e-4}}},
        },
    )
    gtp = load_hyperparams("ppo", ONESHOT, "gtp", over)
    assert gtp == {
        "learning_rate": 3.0e-4,  # the override's, for this opponent
        "n_steps": 64,
        "policy_kwargs": {"net_arch": [256]},  # a value is replaced whole
        "n_timesteps": 500,  # the base's gtp entry is kept under the override's
        "scene_pool": 10,
    }
    nominal = load_hyperparams("ppo", ONESHOT, "nominal", over)
    assert nominal == {
        "learning_rate": 1.0e-3,
        "n_steps": 64,
        "policy_kwargs": {"net_arch": [256]},
        "n_timesteps": 300,
    }
    # an env the override does not name is the base's
    assert load_hyperparams("ppo", RECEDING, "gtp", over)["learning_rate"] == 1.0e-3


def test_bases_chain_and_the_nearest_file_wins(tmp_path):
    write(tmp_path / "base.yml", BASE)
    write(tmp_path / "mid.yml", {"extends": "base.yml", "default": {"n_steps": 128}})
    top = write(tmp_path / "top.yml", {"extends": "mid.yml", "default": {"n_steps": 256}})
    assert load_hyperparams("ppo", ONESHOT, "gtp", top)["n_steps"] == 256
    assert load_hyperparams("ppo", ONESHOT, "gtp", tmp_path / "mid.yml")["n_steps"] == 128


def test_a_bare_name_extends_the_shipped_file(tmp_path):
    """A user's own variant of a shipped file, kept in their project."""
    mine = write(
        tmp_path / "mine.yml",
        {"extends": "ppo.yml", ONESHOT: {"opponents": {"gtp": {"n_epochs": 2}}}},
    )
    shipped = load_hyperparams("ppo", ONESHOT, "gtp", CONFIG_DIR / "ppo.yml")
    assert load_hyperparams("ppo", ONESHOT, "gtp", mine) == {**shipped, "n_epochs": 2}


def test_a_mapping_may_extend_a_shipped_file():
    hp = load_hyperparams("dqn", ONESHOT, "nominal", {"extends": "dqn.yml"})
    assert hp == load_hyperparams("dqn", ONESHOT, "nominal")


def test_a_missing_base_is_named(tmp_path):
    over = write(tmp_path / "over.yml", {"extends": "nowhere.yml", "default": {}})
    with pytest.raises(ValueError, match=r"extends 'nowhere.yml' not found"):
        load_hyperparams("ppo", ONESHOT, "gtp", over)
    bad = write(tmp_path / "bad.yml", {"extends": 3, "default": {}})
    with pytest.raises(ValueError, match=r"extends must name a YAML file, got 3"):
        load_hyperparams("ppo", ONESHOT, "gtp", bad)


def test_a_cycle_of_bases_is_refused(tmp_path):
    write(tmp_path / "a.yml", {"extends": "b.yml", "default": {}})
    write(tmp_path / "b.yml", {"extends": "a.yml", "default": {}})
    with pytest.raises(ValueError, match="extends cycle"):
        load_hyperparams("ppo", ONESHOT, "gtp", tmp_path / "a.yml")


@pytest.mark.parametrize("env_id", [ONESHOT, RECEDING])
@pytest.mark.parametrize("opponent", ["nominal", "gtp", "self"])
def test_the_band_file_is_sac_with_the_band(env_id, opponent):
    """``sac_band.yml`` sets the no-wait band and nothing else."""
    plain = load_hyperparams("sac", env_id, opponent)
    band = load_hyperparams("sac", env_id, opponent, CONFIG_DIR / "sac_band.yml")
    assert band == {**plain, "no_wait_band": 0.25}


@pytest.mark.parametrize(
    "name",
    [
        "dqn_capped.yml",
        "dqn_tuned.yml",
        "dqn_nominal_tuned.yml",
        "ppo_receding_tuned.yml",
        "ppo_receding_selfplay_tuned.yml",
        "sac_band.yml",
    ],
)
def test_the_variant_files_do_not_repeat_their_base(name):
    """A shipped variant file has no ``default:`` section of its own beyond what it changes."""
    data = yaml.safe_load((CONFIG_DIR / name).read_text())
    assert "extends" in data
    base = yaml.safe_load((CONFIG_DIR / data["extends"]).read_text())
    repeated = {
        key: value
        for key, value in (data.get("default") or {}).items()
        if base["default"].get(key) == value
    }
    assert not repeated, f"{name} repeats its base's default values {repeated}"
