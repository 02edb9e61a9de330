"""The GTP-UDrive parallel environment as an RLlib ``MultiAgentEnv``, and its policy mappings.

:class:`LeftTurnMultiAgentEnv` is what RLlib's env runners build (``config.environment(
LeftTurnMultiAgentEnv, env_config={...})``): the PettingZoo
:class:`~gtp_env.envs.parallel.UnprotectedLeftTurnParallelEnv` stepped as RLlib's own
``ParallelPettingZooEnv`` steps it (``"__all__"`` done flags), plus what training
needs and the wrapper lacks:

- the learner's reward ``-log(1 + Q)`` (``reward_transform: log1p``: the env argument,
  :mod:`gtp_env.envs.rewards`, the SB3 baselines' transform), the raw ``-Q`` kept in
  ``infos[agent]["raw_reward"]``;
- the env's numeric infos (``infos="numeric"``, :mod:`gtp_env.envs.infos`): fixed shapes,
  numbers only, where the default infos carry a ``Scene`` object per agent and step that
  RLlib would pickle into every episode an env runner sends back;
- with ``role_indicator`` (the shared-policy self-play variant) the one-hot role appended
  to each observation, as :mod:`baselines.selfplay` and :class:`agents.SB3Agent` do;
- the wall time spent inside the environment (:attr:`env_time` [s]), for the summary's
  share of the time in the environment.

Policy mappings (picklable, module-level): :func:`map_by_role` (independent learners:
module ``"ego"`` drives the ego, ``"opponent"`` the opponent) and :func:`map_shared`
(one module :data:`SHARED` drives both).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np
from ray.rllib.env.multi_agent_env import MultiAgentEnv

import gtp_env
from agents.sb3_agent import ROLE_INDICATOR

AGENTS = ("ego", "opponent")
SHARED = "shared"
"""The module id of the shared-policy (self-play) variant."""
POLICIES = ("independent", "shared")
"""``independent``: one module per agent (:func:`map_by_role`); ``shared``: one module for
both, with the role appended to the observation (:func:`map_shared`)."""


def map_by_role(agent_id: str, episode: Any = None, **kwargs: Any) -> str:
    """Independent learners: each agent has its own module, named after it."""
    return agent_id


def map_shared(agent_id: str, episode: Any = None, **kwargs: Any) -> str:
    """Shared-policy self-play: one module (:data:`SHARED`) drives both agents."""
    return SHARED


def module_ids(policies: str) -> tuple[str, ...]:
    """The module ids of a ``policies`` variant (:data:`POLICIES`)."""
    if policies not in POLICIES:
        raise ValueError(f"policies must be one of {POLICIES}, got {policies!r}")
    return AGENTS if policies == "independent" else (SHARED,)


def mapping_fn(policies: str):
    """The agent -> module mapping of a ``policies`` variant (:data:`POLICIES`)."""
    module_ids(policies)
    return map_by_role if policies == "independent" else map_shared


class LeftTurnMultiAgentEnv(MultiAgentEnv):
    """The parallel environment as an RLlib ``MultiAgentEnv`` (module docstring).

    Args:
        config: RLlib's ``env_config`` (an ``EnvContext``, a dict): ``mode``
            (``"one_shot"`` or ``"receding"``), ``action_type`` (``"continuous"`` or
            ``"discrete"``), ``env_kwargs`` (keyword arguments of
            :func:`gtp_env.parallel_env`: scenario, overrides, ...), ``reward_transform``
            (the env argument: ``"log1p"``, ``"none"`` or None) and ``role_indicator``
            (bool).

    Raises:
        ValueError: an unknown key or value (the message names it).
    """

    KEYS = ("mode", "action_type", "env_kwargs", "reward_transform", "role_indicator")
    """The keys of ``config``."""

    def __init__(self, config: Mapping[str, Any] | None = None) -> None:
        super().__init__()
        from baselines.wrappers import with_role_space

        config = dict(config or {})
        unknown = sorted(set(config) - set(self.KEYS))
        if unknown:
            raise ValueError(f"env_config: unknown keys {unknown}; expected {list(self.KEYS)}")
        self.role_indicator = bool(config.get("role_indicator", False))
        env_kwargs = dict(config.get("env_kwargs") or {})
        self.par = gtp_env.parallel_env(
            mode=config.get("mode", "one_shot"),
            action_type=config.get("action_type", "continuous"),
            infos="numeric",
            reward_transform=config.get("reward_transform"),
            **env_kwargs,
        )
        self.possible_agents = list(self.par.possible_agents)
        # both vehicles stay in the game until it ends, together: the agents are fixed
        # (as RLlib's ParallelPettingZooEnv keeps them; its env check reads them after a step)
        self.agents = list(self.possible_agents)
        obs = {a: self.par.observation_space(a) for a in self.possible_agents}
        if self.role_indicator:
            obs = {a: with_role_space(space) for a, space in obs.items()}
        self.observation_spaces = obs
        self.action_spaces = {a: self.par.action_space(a) for a in self.possible_agents}
        self._roles = {a: np.asarray(ROLE_INDICATOR[a], np.float32) for a in AGENTS}
        self.env_time = 0.0
        """Wall time inside the parallel environment's ``reset`` and ``step`` [s]."""
        self.env_steps = 0
        """Environment steps taken (one per joint action)."""

    def _obs(self, obs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        if not self.role_indicator:
            return dict(obs)
        return {a: np.concatenate([o, self._roles[a]]) for a, o in obs.items()}

    def reset(
        self, *, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        t0 = time.perf_counter()
        obs, infos = self.par.reset(seed=seed, options=options)
        self.env_time += time.perf_counter() - t0
        return self._obs(obs), infos

    def step(self, action_dict: Mapping[str, Any]):
        t0 = time.perf_counter()
        obs, rewards, terminated, truncated, infos = self.par.step(dict(action_dict))
        self.env_time += time.perf_counter() - t0
        self.env_steps += 1
        terminated = dict(terminated, __all__=all(terminated.values()))
        truncated = dict(truncated, __all__=all(truncated.values()))
        return self._obs(obs), dict(rewards), terminated, truncated, infos

    def close(self) -> None:
        self.par.close()
