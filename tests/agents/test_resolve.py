"""The one agent resolver: names, shipped models and model files -> specs -> agents."""

from __future__ import annotations

from pathlib import Path

import pytest

from agents.registry import BY_NAME_ALONE
from agents.resolve import (
    MODEL_ALIASES,
    MODELS_ENV,
    build_agent,
    models_dir,
    names_help,
    registered_names,
    resolve_agent,
)


def test_resolve_agent_names_and_paths(tmp_path):
    assert resolve_agent("gtp", "ego", "one_shot") == {
        "label": "gtp",
        "kind": "registered",
        "name": "gtp",
    }
    spec = resolve_agent(f"mine={tmp_path / 'x.zip'}", "ego", "one_shot")
    assert spec["label"] == "mine" and spec["kind"] == "model"
    assert resolve_agent(str(tmp_path / "y.zip"), "opponent", "receding") == {
        "label": "y",
        "kind": "model",
        "path": str(tmp_path / "y.zip"),
    }
    with pytest.raises(ValueError, match="unknown agent"):
        resolve_agent("nope", "ego", "one_shot")
    with pytest.raises(ValueError, match="no shipped model for the opponent role"):
        resolve_agent("ppo_gtp", "opponent", "one_shot")


def test_sb3_is_not_offered_and_explains_paths():
    with pytest.raises(ValueError, match="unknown agent") as err:
        resolve_agent("nope", "ego", "one_shot")
    assert "sb3" not in str(err.value) and "nominal" in str(err.value)
    with pytest.raises(ValueError, match=r"'sb3' needs a model file.*path/to/model\.zip"):
        resolve_agent("sb3", "ego", "one_shot")


def test_registered_names_are_the_registry_s():
    """The names come from the registry (agents.registry holds the one list)."""
    assert set(BY_NAME_ALONE) <= set(registered_names())
    assert "sb3" not in registered_names()
    text = names_help()
    assert all(name in text for name in [*BY_NAME_ALONE, *MODEL_ALIASES])


@pytest.mark.parametrize("alias", sorted(MODEL_ALIASES))
def test_every_alias_names_a_shipped_one_shot_model(alias, monkeypatch):
    """Every alias resolves, in each of its roles, to a file of the installed shipped models."""
    monkeypatch.delenv(MODELS_ENV, raising=False)
    for role in MODEL_ALIASES[alias]:
        spec = resolve_agent(alias, role, "one_shot")
        assert spec["kind"] == "model" and spec["label"] == alias
        assert Path(spec["path"]).parent == models_dir() and Path(spec["path"]).is_file()


def test_models_env_replaces_the_shipped_models(tmp_path, monkeypatch):
    monkeypatch.setenv(MODELS_ENV, str(tmp_path))
    assert models_dir() == tmp_path
    with pytest.raises(ValueError, match=r"'ppo' as ego in one_shot mode needs .*which does not"):
        resolve_agent("ppo", "ego", "one_shot")
    (tmp_path / "ppo_oneshot_vs_nominal.zip").write_bytes(b"")
    assert resolve_agent("ppo", "ego", "one_shot")["path"] == str(
        tmp_path / "ppo_oneshot_vs_nominal.zip"
    )


def test_build_agent_gives_gtp_its_options_only():
    gtp = build_agent(resolve_agent("gtp", "ego", "receding"), budget_ms=20.0)
    assert gtp.config.budget_ms == 20.0
    nominal = build_agent(resolve_agent("nominal", "ego", "receding"), budget_ms=20.0)
    assert type(nominal).__name__ == "NominalAgent"
