"""Self-play on the parallel environment: both agents learn, with one shared policy.

**[choice: selfplay-sharing]** **Parameter sharing** (not alternating best responses):
one SB3 policy drives both vehicles. :class:`SelfPlayVecEnv` turns ``n`` PettingZoo parallel
environments into a VecEnv of ``2 n`` slots (slot ``2 i`` is the ego of
environment ``i``, slot ``2 i + 1`` its opponent), the way SuperSuit's
``pettingzoo_env_to_vec_env_v1`` does (SuperSuit is not installed here). Each
observation gets the one-hot role appended (ego = (1, 0), opponent = (0, 1),
SuperSuit's ``agent_indicator``), since the two roles drive different routes
with different strategy boxes; the observations are otherwise already
symmetric (each agent sees itself in its own canonical frame). Both agents
keep their own general-sum reward (never averaged).

Why sharing: a single learner sees twice the data per simulated crossing and
needs no schedule of frozen opponents; alternating best responses would need
several full trainings per round on this 2-core machine. The cost: the policy
trains against its current self, so it may cycle instead of converging to an
equilibrium of the game; the tournament's best-response gap measures how far
from a best response it ends up.

Train with ``gtp-udrive train --algo ppo --env oneshot --opponent self``
(:func:`baselines.train.train` builds its VecEnv here). The trained
model plays either role through :class:`agents.SB3Agent` (it appends the role).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

import gtp_env
from agents.sb3_agent import ROLE_INDICATOR
from baselines.wrappers import check_reward_transform, transform_reward, with_role_space

AGENTS = ("ego", "opponent")


class SelfPlayVecEnv(VecEnv):
    """``n`` parallel environments as ``2 n`` single-agent slots (ego, opponent, ego, ...).

    Args:
        env_fns: factories of :class:`gtp_env.envs.parallel.UnprotectedLeftTurnParallelEnv`.
        reward_transform: ``None``, ``"none"``, ``"log1p"`` or ``"log_capped"``
            (:func:`gtp_env.envs.rewards.transform_reward`).

    Raises:
        ValueError: the two agents' action spaces differ (one policy cannot drive both), or
            an unknown ``reward_transform``.
    """

    def __init__(
        self, env_fns: Sequence[Callable[[], Any]], reward_transform: str | None = None
    ) -> None:
        self._transform = check_reward_transform(reward_transform)  # before the envs: fail fast
        self.envs = [fn() for fn in env_fns]
        par = self.envs[0]
        if par.action_space("ego") != par.action_space("opponent"):
            raise ValueError(
                "self-play with one shared policy needs equal action spaces, got "
                f"{par.action_space('ego')} and {par.action_space('opponent')}"
            )
        super().__init__(
            2 * len(self.envs),
            with_role_space(par.observation_space("ego")),
            par.action_space("ego"),
        )
        self.reward_transform = reward_transform
        self._flags = {a: np.asarray(ROLE_INDICATOR[a], np.float32) for a in AGENTS}
        self._obs = np.zeros((self.num_envs, *self.observation_space.shape), np.float32)
        self._actions: np.ndarray | None = None
        self._returns = np.zeros(self.num_envs)
        self._lengths = np.zeros(self.num_envs, dtype=int)
        self._t0 = time.time()
        self.render_mode = None

    # ------------------------------------------------------------------ VecEnv API

    def _put(self, i: int, obs: dict[str, np.ndarray]) -> None:
        for k, a in enumerate(AGENTS):
            self._obs[2 * i + k] = np.concatenate([obs[a], self._flags[a]])

    def _reset_env(self, i: int) -> None:
        seed = self._seeds[2 * i]
        obs, _ = self.envs[i].reset(seed=seed, options=self._options[2 * i] or None)
        self._put(i, obs)

    def reset(self) -> np.ndarray:
        for i in range(len(self.envs)):
            self._reset_env(i)
        self._reset_seeds()
        self._reset_options()
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        rewards = np.zeros(self.num_envs, np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i, env in enumerate(self.envs):
            acts = {a: self._action(self._actions[2 * i + k]) for k, a in enumerate(AGENTS)}
            obs, rew, term, trunc, inf = env.step(acts)
            done = bool(term["ego"] or trunc["ego"])
            for k, a in enumerate(AGENTS):
                j = 2 * i + k
                raw = float(rew[a])
                rewards[j] = transform_reward(self._transform, raw)
                self._returns[j] += raw
                self._lengths[j] += 1
                info = dict(inf[a])
                info["raw_reward"] = raw
                dones[j] = done
                if done:
                    info["TimeLimit.truncated"] = bool(trunc[a] and not term[a])
                    info["terminal_observation"] = np.concatenate([obs[a], self._flags[a]])
                    info["episode"] = {
                        "r": float(self._returns[j]),
                        "l": int(self._lengths[j]),
                        "t": round(time.time() - self._t0, 6),
                    }
                    self._returns[j], self._lengths[j] = 0.0, 0
                infos[j] = info
            if done:
                self._reset_env(i)
            else:
                self._put(i, obs)
        return self._obs.copy(), rewards, dones, infos

    def _action(self, action: np.ndarray) -> Any:
        if hasattr(self.action_space, "n"):
            return int(np.asarray(action).reshape(()))
        return np.asarray(action, dtype=np.float32)

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.envs[j // 2], attr_name) for j in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        for j in self._get_indices(indices):
            setattr(self.envs[j // 2], attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list:
        return [
            getattr(self.envs[j // 2], method_name)(*args, **kwargs)
            for j in self._get_indices(indices)
        ]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]


def make_selfplay_venv(
    env_id: str, n_envs: int, env_kwargs: dict[str, Any], reward_transform: str | None
) -> SelfPlayVecEnv:
    """``n_envs`` parallel environments of ``env_id``'s mode and action type (``2 n_envs`` slots)."""
    spec = gtp_env.ENV_IDS[env_id]

    def make() -> Any:
        return gtp_env.parallel_env(
            mode=spec["mode"], action_type=spec["action_type"], **env_kwargs
        )

    return SelfPlayVecEnv([make for _ in range(n_envs)], reward_transform)


class LivePolicy:
    """The policy being trained, as an agent playing ``role`` (for self-play evaluation).

    Args:
        model: the SB3 model (its current parameters are used at every call).
        deterministic: act with the policy's mode.
    """

    def __init__(self, model: Any, deterministic: bool = True) -> None:
        self.model = model
        self.deterministic = deterministic

    def reset(self, seed: int | None = None) -> None:
        """Nothing to reset."""

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> Any:
        flag = np.asarray(ROLE_INDICATOR[info["agent"]], np.float32)
        obs = np.concatenate([np.asarray(observation, np.float32), flag])
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        if hasattr(self.model.action_space, "n"):
            return int(np.asarray(action).reshape(()))
        return np.asarray(action, dtype=np.float32)
