"""``agents.RLlibAgent`` and the resolver's RLlib names, without a Ray session.

The checkpoints here are MultiRLModules built and saved directly (no training): what the
agent loads from a trained run's ``checkpoint/learner_group/learner/rl_module`` folder.
A trained run playing as an agent: ``tests/baselines/test_rllib_train.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents.resolve import build_agent, resolve_agent

pytest.importorskip("ray.rllib")


def _save_modules(folder: Path, module_ids: tuple[str, ...], obs_dim: int = 16) -> Path:
    """A MultiRLModule of default PPO modules (16 x 16), saved to ``folder``."""
    import gymnasium
    import torch
    from ray.rllib.algorithms.ppo.torch.default_ppo_torch_rl_module import (
        DefaultPPOTorchRLModule,
    )
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    torch.manual_seed(0)
    obs = gymnasium.spaces.Box(-1.0, 1.0, (obs_dim,), np.float32)
    act = gymnasium.spaces.Box(-1.0, 1.0, (6,), np.float32)
    spec = MultiRLModuleSpec(
        rl_module_specs={
            mid: RLModuleSpec(
                module_class=DefaultPPOTorchRLModule,
                observation_space=obs,
                action_space=act,
                model_config={"fcnet_hiddens": [16, 16], "free_log_std": True},
            )
            for mid in module_ids
        }
    )
    module = spec.build()
    module.save_to_path(str(folder.resolve()))
    return folder


@pytest.fixture(scope="module")
def modules(tmp_path_factory) -> Path:
    return _save_modules(tmp_path_factory.mktemp("rllib") / "rl_module", ("ego", "opponent"))


def test_plays_each_role_with_its_module(modules: Path) -> None:
    import gtp_env
    from agents import RLlibAgent

    agent = RLlibAgent(modules)
    env = gtp_env.parallel_env(mode="one_shot")
    obs, infos = env.reset(seed=0)
    ego = agent.act(obs["ego"], infos["ego"])
    opp = agent.act(obs["opponent"], infos["opponent"])
    assert ego.dtype == np.float32 and ego.shape == (6,) and env.action_space("ego").contains(ego)
    assert not np.array_equal(ego, opp)
    assert agent.module_for("ego") == "ego" and agent.module_for("opponent") == "opponent"
    # one module for every role
    only = RLlibAgent(modules, policy="ego")
    np.testing.assert_array_equal(
        only.act(obs["opponent"], infos["opponent"]), agent.act(obs["opponent"], {"agent": "ego"})
    )


def test_single_module_folder_and_shared_role(tmp_path: Path) -> None:
    """A module's own folder loads as that module; a shared module (18 inputs) gets the role."""
    from agents import RLlibAgent

    shared = _save_modules(tmp_path / "m", ("shared",), obs_dim=18)
    agent = RLlibAgent(shared / "shared")
    assert list(agent.modules) == ["shared"] and agent.role_indicator["shared"]
    obs = np.zeros(16, np.float32)
    ego, opp = agent.act(obs, {"agent": "ego"}), agent.act(obs, {"agent": "opponent"})
    assert not np.array_equal(ego, opp)  # the role entries differ
    with pytest.raises(ValueError, match="info\\['agent'\\] must be one of"):
        agent.act(obs, {"agent": "pedestrian"})


def test_bad_checkpoints_are_refused(modules: Path, tmp_path: Path) -> None:
    from agents import RLlibAgent

    with pytest.raises(FileNotFoundError, match="RLlib checkpoint folder not found"):
        RLlibAgent(tmp_path / "nowhere")
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(ValueError, match="is a folder, not a file"):
        RLlibAgent(tmp_path / "file.txt")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="not an RLlib checkpoint"):
        RLlibAgent(tmp_path / "empty")
    with pytest.raises(
        ValueError, match=r"policy 'shared' is not a module .* \['ego', 'opponent'\]"
    ):
        RLlibAgent(modules, policy="shared")
    with pytest.raises(ValueError, match="deterministic must be True or False"):
        RLlibAgent(modules, deterministic="yes")


def test_resolver_names(modules: Path, tmp_path: Path, monkeypatch) -> None:
    """``rllib:<folder>``, ``label=<folder>`` and a bare folder resolve to RLlib specs; a
    registered name wins over a folder of the same name; ``rllib`` alone needs a folder."""
    run = modules.parent
    spec = resolve_agent(f"rllib:{modules}", "ego", "one_shot")
    assert spec == {"label": "rl_module", "kind": "rllib", "path": str(modules.resolve())}
    assert resolve_agent(f"mine={modules}", "opponent", "receding")["label"] == "mine"
    assert resolve_agent(f"mine=rllib:{modules}", "ego", "one_shot")["kind"] == "rllib"
    assert resolve_agent(str(modules), "ego", "one_shot")["kind"] == "rllib"
    (run / "checkpoint").mkdir()
    assert resolve_agent(f"rllib:{run / 'checkpoint'}", "ego", "one_shot")["label"] == run.name
    monkeypatch.chdir(tmp_path)
    (tmp_path / "nominal").mkdir()
    assert resolve_agent("nominal", "ego", "one_shot")["kind"] == "registered"
    with pytest.raises(ValueError, match="'rllib' needs a checkpoint folder"):
        resolve_agent("rllib", "ego", "one_shot")
    with pytest.raises(ValueError, match="needs its folder"):
        resolve_agent("rllib:", "ego", "one_shot")
    agent = build_agent(resolve_agent(f"rllib:{modules}", "ego", "one_shot"))
    assert type(agent).__name__ == "RLlibAgent"
