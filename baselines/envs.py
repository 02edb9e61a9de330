"""The environments the baselines train on: Gymnasium ids, opponents, env stacks, VecEnvs.

- :data:`ENV_ALIASES` and :func:`resolve_env_id`: the four Gymnasium ids and their
  short names (``oneshot``, ``receding``, ``discrete``, ``oneshot_discrete``);
- :func:`make_opponent`: the fixed opponent the ego learns against;
- :func:`make_single_env`: one single-agent env with the training stack of
  :mod:`baselines.wrappers` (ScenePool -> Monitor -> LogPayoff);
- :func:`make_vec_env`: the training VecEnv of ``vec_env`` kind ``flat``
  (:class:`~baselines.flat_vec_env.FlatVecEnv`), ``pipelined``
  (:class:`~baselines.pipeline.PipelinedVecEnv`), ``dummy`` or ``subproc``. Self-play
  has its own VecEnv (:mod:`baselines.selfplay`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

import gtp_env
from agents.cached import CachedAgent
from agents.mixture import MixtureAgent
from baselines.mixture import OpponentName
from baselines.wrappers import (
    ClearedSuccess,
    LogPayoff,
    PeriodicFlushMonitor,
    RoleIndicator,
    ScenePool,
    check_reward_transform,
)
from gtp_env.envs.single import UnprotectedLeftTurnEnv

ENV_ALIASES: dict[str, str] = {
    "oneshot": "gtp_env/UnprotectedLeftTurnOneShot-v0",
    "receding": "gtp_env/UnprotectedLeftTurn-v0",
    "discrete": "gtp_env/UnprotectedLeftTurnDiscrete-v0",
    "oneshot_discrete": "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0",
}
"""Short names of the Gymnasium ids (``--env oneshot``)."""

VEC_ENVS = ("flat", "dummy", "subproc", "pipelined")
"""The kinds of training VecEnv (``vec_env``; ``pipelined``: PPO on one-shot envs)."""


# --------------------------------------------------------------------------- #
# Environment ids
# --------------------------------------------------------------------------- #


def resolve_env_id(name: str) -> str:
    """A Gymnasium id from a short name (:data:`ENV_ALIASES`) or the id itself.

    Raises:
        ValueError: not one of the registered GTP-UDrive ids.
    """
    env_id = ENV_ALIASES.get(name, name)
    if env_id not in gtp_env.ENV_IDS:
        raise ValueError(
            f"unknown environment {name!r}; expected one of {sorted(ENV_ALIASES)} "
            f"or {sorted(gtp_env.ENV_IDS)}"
        )
    return env_id


def env_short(env_id: str) -> str:
    """The short name of a Gymnasium id (``"gtp_env/UnprotectedLeftTurnOneShot-v0"`` ->
    ``"oneshot"``)."""
    for short, full in ENV_ALIASES.items():
        if full == env_id:
            return short
    return env_id.replace("/", "_")


def env_mode(env_id: str) -> str:
    """``"one_shot"`` or ``"receding"``."""
    return gtp_env.ENV_IDS[env_id]["mode"]


def env_action_type(env_id: str) -> str:
    """``"continuous"`` or ``"discrete"``."""
    return gtp_env.ENV_IDS[env_id]["action_type"]


# --------------------------------------------------------------------------- #
# Single-agent environments
# --------------------------------------------------------------------------- #


def make_opponent(name: str, kwargs: Mapping[str, Any] | None = None) -> Any:
    """An opponent policy: ``"nominal"`` (kept as the string: the env plays it itself),
    a registered agent name (``gtp_env.registry``), or a ``.zip`` SB3 model (an
    opponent-role policy, e.g. a self-play model)."""
    kwargs = dict(kwargs or {})
    if name == "nominal" and not kwargs:
        return "nominal"
    if name.endswith(".zip"):
        from agents.sb3_agent import SB3Agent

        return SB3Agent(name, **kwargs)
    from gtp_env.registry import make_agent

    return make_agent(name, **kwargs)


def make_base_env(
    env_id: str, opponent: Any, env_kwargs: Mapping[str, Any], cache: Mapping[str, Any] | None
):
    """The unwrapped single-agent environment against ``opponent``: a spec
    ``{"name", "kwargs"}`` (:func:`make_opponent`) or an agent; ``cache``: a
    :class:`~agents.cached.CachedAgent` table the opponent's actions are looked up in."""
    opp = (
        make_opponent(opponent["name"], opponent.get("kwargs"))
        if isinstance(opponent, dict)
        else opponent
    )
    kwargs = dict(env_kwargs)
    # a discrete policy (a DQN model) answers with a lattice index
    kwargs.setdefault("opponent_action_type", getattr(opp, "action_type", "continuous"))
    if cache is not None and isinstance(opp, MixtureAgent):
        opp.use_cache(cache)  # its gtp member looks its decisions up (baselines.mixture)
    elif cache is not None and not isinstance(opp, str):
        opp = CachedAgent(opp, cache)
    # the class itself rather than gymnasium.make: make deep-copies its kwargs into the spec,
    # which a live policy object (self-play evaluation) cannot be
    return UnprotectedLeftTurnEnv(**gtp_env.ENV_IDS[env_id], opponent=opp, **kwargs)


def make_single_env(
    env_id: str,
    opponent: Any,
    env_kwargs: Mapping[str, Any],
    *,
    seeds: list[int] | None = None,
    cycle: bool = False,
    reward_transform: str | None = None,
    monitor_file: str | None = None,
    cache: Mapping[str, Any] | None = None,
    role_indicator: bool = False,
):
    """One single-agent environment: make -> ScenePool -> Monitor (raw -Q) -> LogPayoff, with
    ``info["opponent_name"]`` (a mixture's member) and ``info["is_success"]`` (cleared) in
    its infos."""
    env = make_base_env(env_id, opponent, env_kwargs, cache)
    env = ClearedSuccess(OpponentName(gymnasium.wrappers.OrderEnforcing(env)))
    if seeds is not None:
        env = ScenePool(env, seeds, cycle=cycle)
    env = PeriodicFlushMonitor(env, monitor_file)
    transform = check_reward_transform(reward_transform)
    if transform is not None:
        env = LogPayoff(env, transform)
    if role_indicator:
        env = RoleIndicator(env, "ego")
    return env


class EnvFactory:
    """A picklable factory of :func:`make_single_env` (for Dummy/SubprocVecEnv)."""

    def __init__(self, **kwargs: Any) -> None:
        self.kwargs = kwargs

    def __call__(self):
        return make_single_env(**self.kwargs)


class FlatVecEnvFactory:
    """A picklable factory of the training :class:`~baselines.flat_vec_env.FlatVecEnv`; with
    ``prepared``, one-shot envs with twins that prepare episodes ahead (the worker of
    :class:`baselines.pipeline.PipelinedVecEnv`). One env per Monitor file."""

    def __init__(
        self,
        *,
        env_id: str,
        opponent: Any,
        env_kwargs: Mapping[str, Any],
        cache: Mapping[str, Any] | None,
        scene_seeds: list[int] | None,
        reward_transform: str | None,
        monitor_files: list[str],
        prepared: bool = False,
    ) -> None:
        self.kwargs = dict(locals())
        del self.kwargs["self"]

    def __call__(self):
        from baselines.flat_vec_env import FlatVecEnv

        k = self.kwargs

        def envs() -> list:
            return [
                make_base_env(k["env_id"], k["opponent"], k["env_kwargs"], k["cache"])
                for _ in k["monitor_files"]
            ]

        return FlatVecEnv(
            envs(),
            scene_seeds=k["scene_seeds"],
            reward_transform=k["reward_transform"],
            monitor_files=k["monitor_files"],
            preparers=envs() if k["prepared"] else None,
        )


# --------------------------------------------------------------------------- #
# The training VecEnv
# --------------------------------------------------------------------------- #


def make_vec_env(
    kind: str,
    env_id: str,
    opponent: Any,
    env_kwargs: Mapping[str, Any],
    n_envs: int,
    *,
    monitor_dir: Path,
    scene_seeds: list[int] | None = None,
    reward_transform: str | None = None,
    cache: Mapping[str, Any] | None = None,
    pipeline_workers: int = 1,
):
    """The training VecEnv of ``n_envs`` environments against ``opponent``.

    Args:
        kind: one of :data:`VEC_ENVS`. ``flat`` and ``dummy`` give the same transitions;
            ``pipelined`` (one-shot envs) runs the envs in ``pipeline_workers`` worker
            processes, a step ahead of the learner; ``subproc`` with one env is ``dummy``.
        env_id: a Gymnasium id of :data:`gtp_env.ENV_IDS`.
        opponent: an opponent spec ``{"name", "kwargs"}`` (:func:`make_opponent`).
        env_kwargs: the environment's keyword arguments.
        n_envs: environments in parallel.
        monitor_dir: folder of the per-env Monitor CSVs (``<i>.monitor.csv``).
        scene_seeds: the :class:`~baselines.wrappers.ScenePool` seeds, or None.
        reward_transform: ``None``, ``"none"`` or ``"log1p"``.
        cache: a :class:`~agents.cached.CachedAgent` table of the opponent, or None.
        pipeline_workers: worker processes of ``pipelined``.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    monitor_files = [str(monitor_dir / str(i)) for i in range(n_envs)]
    if kind in ("flat", "pipelined"):

        def flat_factory(envs: list[int]) -> FlatVecEnvFactory:
            return FlatVecEnvFactory(
                env_id=env_id,
                opponent=opponent,
                env_kwargs=env_kwargs,
                cache=cache,
                scene_seeds=scene_seeds,
                reward_transform=reward_transform,
                monitor_files=[monitor_files[i] for i in envs],
                prepared=kind == "pipelined",
            )

        if kind == "flat":
            return flat_factory(list(range(n_envs)))()
        from baselines.pipeline import PipelinedVecEnv

        slices = np.array_split(np.arange(n_envs), min(pipeline_workers, n_envs))
        return PipelinedVecEnv([flat_factory(s.tolist()) for s in slices])
    fns = [
        EnvFactory(
            env_id=env_id,
            opponent=opponent,
            env_kwargs=env_kwargs,
            seeds=scene_seeds,
            reward_transform=reward_transform,
            monitor_file=monitor_files[i],
            cache=cache,
        )
        for i in range(n_envs)
    ]
    return SubprocVecEnv(fns) if kind == "subproc" and n_envs > 1 else DummyVecEnv(fns)
