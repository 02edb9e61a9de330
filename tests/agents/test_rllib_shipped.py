"""The shipped RLlib policies (``models/rllib_receding_*``, issue 18 item 6) by their short
names: each loads without a Ray session, plays a receding episode in both roles with legal
actions, the same actions for the same scene, and its files go into the wheel."""

from __future__ import annotations

import fnmatch
from pathlib import Path

import numpy as np
import pytest

from agents.resolve import RLLIB_ALIASES, build_agent, models_dir, resolve_agent

pytest.importorskip("ray.rllib")

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")

REPO = Path(__file__).resolve().parents[2]
MODULES = {"rllib_independent": {"ego": "ego", "opponent": "opponent"}}
"""Which module of a shipped folder plays which role (else the one ``"shared"`` module)."""


def _episode(alias: str, seed: int) -> tuple[list[dict[str, np.ndarray]], dict]:
    """One receding episode of ``alias`` as the ego against ``alias`` as the opponent: the
    joint actions of every decision and the last infos."""
    import gtp_env

    agents = {
        role: build_agent(resolve_agent(alias, role, "receding")) for role in ("ego", "opponent")
    }
    env = gtp_env.parallel_env(mode="receding")
    obs, infos = env.reset(seed=seed)
    for agent in agents.values():
        agent.reset(seed=seed)
    actions_log = []
    while env.agents:
        actions = {a: agents[a].act(obs[a], infos[a]) for a in env.agents}
        for a, action in actions.items():
            assert env.action_space(a).contains(action), (alias, a, action)
        actions_log.append(actions)
        obs, _, _, _, infos = env.step(actions)
    env.close()
    return actions_log, infos


@pytest.mark.parametrize("alias", sorted(RLLIB_ALIASES))
def test_shipped_policy_plays_a_receding_episode(alias: str) -> None:
    spec = resolve_agent(alias, "ego", "receding")
    assert spec["kind"] == "rllib" and spec["label"] == alias
    assert Path(spec["path"]) == models_dir() / RLLIB_ALIASES[alias].format(mode="receding")
    agent = build_agent(spec)
    for role in ("ego", "opponent"):
        assert agent.module_for(role) == MODULES.get(alias, {}).get(role, "shared")
    first, infos = _episode(alias, seed=3)
    again, _ = _episode(alias, seed=3)
    assert len(first) >= 1 and infos["ego"]["outcome"] in ("collision", "cleared", "timeout")
    assert len(first) == len(again)
    for a, b in zip(first, again, strict=True):
        assert a.keys() == b.keys()
        for role in a:
            np.testing.assert_array_equal(a[role], b[role])
    other, _ = _episode(alias, seed=4)  # another scene: other observations, other actions
    assert not np.array_equal(first[0]["ego"], other[0]["ego"])


@pytest.mark.parametrize("alias", sorted(RLLIB_ALIASES))
def test_shipped_policy_is_receding_only(alias: str) -> None:
    stem = RLLIB_ALIASES[alias].format(mode="oneshot")
    with pytest.raises(ValueError, match=f"{alias!r} in one_shot mode needs .*{stem}"):
        resolve_agent(alias, "ego", "one_shot")


def test_shipped_folders_are_package_data() -> None:
    """Every file of a shipped RLlib folder matches a package-data glob of ``agents.models``
    (the wheel carries it), and no Algorithm state (optimizer, env runner) is shipped."""
    globs = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"
    ]["agents.models"]
    models = REPO / "models"
    for alias, stem in RLLIB_ALIASES.items():
        folder = models / stem.format(mode="receding")
        files = [p.relative_to(models).as_posix() for p in folder.rglob("*") if p.is_file()]
        assert {"class_and_ctor_args.pkl", "metadata.json", "module_state.pkl"} <= {
            Path(f).name for f in files
        }, alias
        for f in files:
            depth = f.count("/")
            assert any(fnmatch.fnmatch(f, g) and g.count("/") == depth for g in globs), f
        assert not any(
            Path(f).name in ("algorithm_state.pkl", "rllib_checkpoint.json") for f in files
        )
