"""``FlatVecEnv``: the training env stack of :mod:`baselines.envs` as one in-process VecEnv.

:func:`baselines.envs.make_single_env` gives each env the stack
``UnprotectedLeftTurnEnv -> ScenePool -> Monitor -> LogPayoff``, and ``DummyVecEnv``
runs N of them. In one-shot mode every step is a whole episode, so the stack's
per-step Python calls (four wrappers, an auto-reset through all of them, a deep
copy of every info and observation) cost a large share of the environment's
time (``benchmarks/bench_rl.py``). ``FlatVecEnv`` does the same work in one loop over the
unwrapped envs:

- resets draw their scene seed as :class:`baselines.wrappers.ScenePool` does
  (when a pool is given), with ``VecEnv.seed`` seeds used once as in
  ``DummyVecEnv``;
- episode bookkeeping as SB3's ``Monitor``: ``info["episode"]`` (raw reward sum
  ``r``, length ``l``, time ``t``) and the same CSV rows (written through SB3's
  ``ResultsWriter``, flushed at most once a second as
  :class:`baselines.wrappers.PeriodicFlushMonitor`);
- ``info["is_success"]`` at each episode's end, as :class:`baselines.wrappers.ClearedSuccess`;
- the reward transform of :class:`baselines.wrappers.LogPayoff`
  (``info["raw_reward"]`` keeps the raw one);
- ``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]`` as ``DummyVecEnv``.

Observations, rewards and dones are those of the ``DummyVecEnv`` stack bit for
bit (a test holds them equal). Infos are the env's own dicts, not deep copies:
the env builds new ones at every step and their shared values (scene, payoff
terms) are immutable.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.monitor import ResultsWriter
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from baselines.wrappers import (
    LogPayoff,
    PeriodicFlushMonitor,
    PeriodicFlushWriter,
    ScenePool,
    check_reward_transform,
    cleared,
    transform_reward,
)
from gtp_env.envs.prepared import PreparedLayout


class FlatVecEnv(VecEnv):
    """N single-agent envs stepped in one loop, with the train stack's wrappers built in.

    Args:
        envs: the unwrapped single-agent envs (one object each).
        scene_seeds: the :class:`~baselines.wrappers.ScenePool` seeds, or None (each env's
            own generator draws its scenes).
        reward_transform: ``None``, ``"log1p"`` or ``"log_capped"``
            (:func:`gtp_env.envs.rewards.transform_reward`).
        monitor_files: one Monitor CSV path per env (``.monitor.csv`` appended as SB3
            does), or None for no files.
    """

    def __init__(
        self,
        envs: Sequence[gymnasium.Env],
        *,
        scene_seeds: Sequence[int] | None = None,
        reward_transform: str | None = None,
        monitor_files: Sequence[str | None] | None = None,
        preparers: Sequence[gymnasium.Env] | None = None,
    ) -> None:
        if not envs:
            raise ValueError("FlatVecEnv needs at least one env")
        if len({id(e) for e in [*envs, *(preparers or [])]}) != len(envs) + len(preparers or []):
            raise ValueError("FlatVecEnv needs a distinct env object per slot (and per preparer)")
        if preparers is not None:
            if len(preparers) != len(envs):
                raise ValueError(f"{len(preparers)} preparers for {len(envs)} envs; one each")
            modes = {e.par.mode for e in [*envs, *preparers]}
            if modes != {"one_shot"}:
                raise ValueError(f"preparers need one-shot envs, got modes {sorted(modes)}")
        self.preparers = None if preparers is None else list(preparers)
        self._ahead: list[collections.deque] = [collections.deque() for _ in envs]
        if monitor_files is not None and len(monitor_files) != len(envs):
            raise ValueError(f"monitor_files has {len(monitor_files)} paths for {len(envs)} envs")
        self.envs = list(envs)
        env = self.envs[0]
        super().__init__(len(self.envs), env.observation_space, env.action_space)
        self.metadata = env.metadata
        self._transform = check_reward_transform(reward_transform)
        # ScenePool's draw, one per env (the wrapper's own code: ScenePool.next_seed)
        self._pools = (
            [ScenePool(e, scene_seeds) for e in self.envs] if scene_seeds is not None else None
        )
        self._t_start = time.time()
        self._writers: list[Any] = []
        for i, e in enumerate(self.envs):
            path = None if monitor_files is None else monitor_files[i]
            spec = getattr(e, "spec", None)
            header = {"t_start": self._t_start, "env_id": str(spec and spec.id)}
            self._writers.append(
                None if path is None else PeriodicFlushWriter(ResultsWriter(path, header=header))
            )
        self._rewards: list[list[float]] = [[] for _ in self.envs]  # this episode's, per env
        self._obs = np.zeros(
            (self.num_envs, *env.observation_space.shape), dtype=env.observation_space.dtype
        )
        self._actions: np.ndarray | None = None
        # the opponent member of each env's episode (a mixture opponent: info["opponent_name"])
        self._names: list[str | None] = [None] * self.num_envs

    # ------------------------------------------------------------------ VecEnv API

    def _reset_one(self, i: int, seed: int | None) -> tuple[np.ndarray, dict[str, Any]]:
        options = self._options[i] or None
        if self.preparers is None:
            if self._pools is not None:
                seed = self._pools[i].next_seed(seed)
            obs, info = self.envs[i].reset(seed=seed, options=options)
            self._names[i] = getattr(self.envs[i].opponent, "member", None)
        else:
            # the next episode drawn is the oldest prepared one. A seed restarts the draws (the
            # queue is dropped; seeding makes the same draws again); with options the episodes
            # prepared ahead are dropped too, their draws spent (unlike without preparers)
            ahead = self._ahead[i]
            if ahead and seed is None and options is None:
                record = ahead.popleft()
            else:
                ahead.clear()
                record = self._prepare(i, seed, options)
            obs, info = self.envs[i].start_prepared(record)
        self._rewards[i] = []
        return obs, info

    def _prepare(self, i: int, seed: int | None = None, options: dict | None = None) -> np.ndarray:
        if self._pools is not None:
            seed = self._pools[i].next_seed(seed)
        return self.preparers[i].prepare_episode(seed=seed, options=options)

    def prepare_ahead(self) -> np.ndarray:
        """Prepare one more episode of every env (one-shot mode, with ``preparers``).

        Returns:
            The ego's reset observations of these episodes, ``(num_envs, obs_dim)``: each env's
            episodes start in the order they were prepared (after the ones queued before).
        """
        if self.preparers is None:
            raise ValueError("prepare_ahead needs FlatVecEnv(preparers=...)")
        obs = np.empty_like(self._obs)
        for i in range(self.num_envs):
            record = self._prepare(i)
            self._ahead[i].append(record)
            obs[i] = record[PreparedLayout.EGO_OBS]
        return obs

    @property
    def episodes_ahead(self) -> int:
        """Episodes prepared and not started yet, in the env with the fewest."""
        return min(len(q) for q in self._ahead)

    def queued_observations(self) -> list[list[np.ndarray]]:
        """Per env, the reset observations of the episodes prepared and not started yet."""
        return [[r[PreparedLayout.EGO_OBS].astype(self._obs.dtype) for r in q] for q in self._ahead]

    def reset(self) -> np.ndarray:
        for i in range(self.num_envs):
            self._obs[i], self.reset_infos[i] = self._reset_one(i, self._seeds[i])
        self._reset_seeds()
        self._reset_options()
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        rews = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos = []
        for i, env in enumerate(self.envs):
            obs, raw, terminated, truncated, info = env.step(self._actions[i])
            rewards = self._rewards[i]
            rewards.append(float(raw))
            done = terminated or truncated
            if done:  # ClearedSuccess.step, then Monitor.step
                info["is_success"] = cleared(info.get("outcome"))
                ep_rew = sum(rewards)
                ep_info = {
                    "r": round(ep_rew, 6),
                    "l": len(rewards),
                    "t": round(time.time() - self._t_start, 6),
                }
                if self._writers[i] is not None:
                    self._writers[i].write_row(ep_info)
                info["episode"] = ep_info
            if self._transform is not None:  # LogPayoff.step
                info["raw_reward"] = raw
                raw = transform_reward(self._transform, raw)
            rews[i], dones[i] = raw, done
            info["TimeLimit.truncated"] = truncated and not terminated
            if self._names[i] is not None:
                info["opponent_name"] = self._names[i]
            if done:
                info["terminal_observation"] = obs
                obs, self.reset_infos[i] = self._reset_one(i, None)
            self._obs[i] = obs
            infos.append(info)
        self._actions = None
        return self._obs.copy(), rews, dones, infos

    def close(self) -> None:
        for w in self._writers:
            if w is not None:
                w.close()
        self._writers = [None] * self.num_envs
        for e in [*self.envs, *(self.preparers or [])]:
            e.close()

    def _targets(self, indices: VecEnvIndices) -> list[gymnasium.Env]:
        return [self.envs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(e, attr_name) for e in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for e in self._targets(indices):
            setattr(e, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        return [
            getattr(e, method_name)(*method_args, **method_kwargs) for e in self._targets(indices)
        ]

    def env_is_wrapped(
        self, wrapper_class: type[gymnasium.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        # the built-in Monitor and LogPayoff count as wrappers
        built_in = (
            issubclass(PeriodicFlushMonitor, wrapper_class)
            or (self._transform is not None and issubclass(LogPayoff, wrapper_class))
            or (self._pools is not None and issubclass(ScenePool, wrapper_class))
        )
        return [built_in or isinstance(e, wrapper_class) for e in self._targets(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [e.render() for e in self.envs]
