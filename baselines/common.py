"""Shared pieces of the RL baselines: env ids, hyper-parameters, wrappers, opponents, callbacks.

- :data:`ENV_ALIASES` and :func:`resolve_env_id`: the four Gymnasium ids and
  their short names (``oneshot``, ``receding``, ``discrete``, ``oneshot_discrete``).
- :func:`load_hyperparams`: ``configs/baselines/<algo>.yml`` read the
  rl-baselines3-zoo way (keyed by env id, with a ``default:``).
- :class:`LogPayoff`: the monotone reward transform ``-Q -> -log(1 + Q)``.
- :class:`CachedAgent` and :func:`precompute_actions`: exact memoization of a
  deterministic agent's one-shot decision (the ``gtp`` opponent solves once
  per scene, and the table is computed once, on both cores).
- :class:`ScenePool`: resets drawn from a fixed list of scene seeds.
- :class:`PeriodicFlushMonitor`: SB3's ``Monitor`` writing its CSV to disk at most
  once a second (a one-shot episode is one step: a flush per step was a fifth of
  the wrappers' cost).
- :class:`VecEnvTimer`: wall time the learner spends waiting on the
  environment, and :class:`TqdmCallback`: a plain-tqdm progress bar (SB3's own
  needs ``rich``).
"""

from __future__ import annotations

import copy
import json
import multiprocessing
import os
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import yaml
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

import gtp_env
from agents.sb3_agent import ROLE_INDICATOR
from gtp_env.io import atomic_path

REPO_ROOT = Path(__file__).resolve().parents[1]
"""The repository (``configs/``, ``models/`` live there in a source checkout)."""
CONFIG_DIR = REPO_ROOT / "configs" / "baselines"
"""Default folder of the hyper-parameter files."""

ENV_ALIASES: dict[str, str] = {
    "oneshot": "gtp_env/UnprotectedLeftTurnOneShot-v0",
    "receding": "gtp_env/UnprotectedLeftTurn-v0",
    "discrete": "gtp_env/UnprotectedLeftTurnDiscrete-v0",
    "oneshot_discrete": "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0",
}
"""Short names of the Gymnasium ids (``--env oneshot``)."""

TRAIN_KEYS = (
    "n_timesteps",
    "policy",
    "n_envs",
    "vec_env",
    "pipeline_workers",
    "reward_transform",
    "env_kwargs",
    "opponent_kwargs",
    "scene_pool",
    "eval_freq",
    "n_eval_episodes",
    "save_freq",
    "torch_threads",
    "log_std_init_per_dim",
)
"""Keys of a hyper-parameter entry read by the training script; the others go to the algorithm."""


# --------------------------------------------------------------------------- #
# Environment ids and hyper-parameters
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
    """The short name of a Gymnasium id (``"gtp_env/UnprotectedLeftTurnOneShot-v0"`` -> ``"oneshot"``)."""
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


def opponent_key(opponent: str) -> str:
    """The name an opponent is known by in configs and run names (a model path -> its stem)."""
    return Path(opponent).stem if opponent.endswith(".zip") else opponent


def load_hyperparams(
    algo: str,
    env_id: str,
    opponent: str = "nominal",
    config: str | os.PathLike | Mapping | None = None,
) -> dict[str, Any]:
    """The hyper-parameters of one run, rl-baselines3-zoo style.

    The file (default ``configs/baselines/<algo>.yml``) maps Gymnasium ids to
    entries and has a ``default:`` entry. **[choice]** Unlike rl-zoo, which takes
    the env's entry *instead of* the default, the env's entry is merged *over*
    ``default`` (so each entry lists only what differs). An entry may hold
    ``opponents: {<name>: {...}}``, merged last for that opponent (e.g. fewer
    timesteps against the slow ``gtp``); an env entry's ``opponents`` replaces
    the default's.

    Args:
        algo: ``"ppo"``, ``"sac"`` or ``"dqn"``.
        env_id: a Gymnasium id.
        opponent: the opponent's name (``"self"`` for self-play).
        config: a YAML path, an already-loaded mapping, or None for the default file.

    Returns:
        A flat dict: training keys (:data:`TRAIN_KEYS`) and algorithm kwargs.

    Raises:
        ValueError: no ``default`` and no entry for ``env_id``, or a malformed file.
    """
    if config is None:
        config = CONFIG_DIR / f"{algo}.yml"
    if isinstance(config, Mapping):
        data = copy.deepcopy(dict(config))
        where = "<mapping>"
    else:
        where = str(config)
        try:
            with open(config, encoding="utf-8") as fh:
                data = yaml.safe_load(fh) or {}
        except (yaml.YAMLError, UnicodeDecodeError, IsADirectoryError) as err:
            raise ValueError(
                f"{where}: not a readable YAML file of hyper-parameters ({err})"
            ) from err
    if not isinstance(data, Mapping):
        raise ValueError(
            f"{where}: must map env ids to hyper-parameters, got {type(data).__name__}"
        )
    if "default" not in data and env_id not in data:
        raise ValueError(f"{where}: no entry for {env_id!r} and no 'default' entry")
    merged: dict[str, Any] = {}
    for key in ("default", env_id):
        entry = data.get(key) or {}
        if not isinstance(entry, Mapping):
            raise ValueError(f"{where}: {key} must be a mapping, got {type(entry).__name__}")
        merged.update(copy.deepcopy(dict(entry)))
    overrides = merged.pop("opponents", None) or {}
    if not isinstance(overrides, Mapping):
        raise ValueError(f"{where}: opponents must be a mapping of opponent names")
    merged.update(copy.deepcopy(dict(overrides.get(opponent_key(opponent), None) or {})))
    return merged


def split_hyperparams(hp: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(training keys, algorithm kwargs) of a merged entry."""
    train = {k: v for k, v in hp.items() if k in TRAIN_KEYS}
    algo = {k: v for k, v in hp.items() if k not in TRAIN_KEYS}
    return train, algo


# --------------------------------------------------------------------------- #
# Reward transform, scene pool
# --------------------------------------------------------------------------- #


class LogPayoff(gymnasium.Wrapper):
    """Reward ``-Q -> -log(1 + Q)``: a monotone map of the payoff (``Q >= 0``, eq. 15).

    Rewards span about ``[-1e4, 0]`` (the penalty ``lambda max(C, 0)`` with lambda = 1e3;
    an infeasible path has C = 10)
    while the interesting differences are a few hundredths (``I_safe``,
    ``I_eff``). The log keeps both visible to a value function. With a
    deterministic opponent the one-shot game is a contextual bandit and the
    receding game with ``reward="terminal"`` pays one terminal reward, so a
    monotone transform leaves the optimal (deterministic) policy unchanged.
    A dense reward (differences of Q) is mapped by ``-sign(d) log(1 + |d|)``.
    The raw reward stays in ``info["raw_reward"]``.
    """

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["raw_reward"] = reward
        return obs, log_payoff(reward), terminated, truncated, info


def uses_log1p(reward_transform: str | None) -> bool:
    """Whether ``reward_transform`` (``"log1p"``, ``None`` or ``"none"``) asks for
    :func:`log_payoff`; ValueError for anything else."""
    if reward_transform not in (None, "none", "log1p"):
        raise ValueError(f"reward_transform must be 'log1p' or None, got {reward_transform!r}")
    return reward_transform == "log1p"


def log_payoff(reward: float) -> float:
    """``-sign(-r) log(1 + |r|)``: ``-log(1 + Q)`` for a reward ``r = -Q <= 0``."""
    return float(np.sign(reward) * np.log1p(abs(reward)))


class ScenePool(gymnasium.Wrapper):
    """Each reset starts from a scene seed of a fixed list.

    Args:
        env: the environment.
        seeds: scene seeds (``env.reset(seed=s)`` draws the initial scene from ``s``).
        cycle: go through the seeds in order (evaluation) instead of at random.
    """

    def __init__(self, env: gymnasium.Env, seeds: Iterable[int], cycle: bool = False) -> None:
        super().__init__(env)
        self.seeds = [int(s) for s in seeds]
        if not self.seeds:
            raise ValueError("ScenePool needs at least one seed")
        self.cycle = cycle
        self._rng = np.random.default_rng()
        self._next = 0

    def next_seed(self, seed: int | None = None) -> int:
        """The scene seed of the next reset (``seed`` reseeds the draw, as ``reset(seed=)``)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            self._next = 0
        if self.cycle:
            s = self.seeds[self._next % len(self.seeds)]
            self._next += 1
        else:
            s = self.seeds[int(self._rng.integers(len(self.seeds)))]
        return s

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        return self.env.reset(seed=self.next_seed(seed), options=options)


class PeriodicFlushWriter:
    """SB3's Monitor ``ResultsWriter`` (wrapped) flushing at most every ``seconds`` [s]
    and on close."""

    def __init__(self, writer: Any, seconds: float = 1.0) -> None:
        self._writer, self._seconds = writer, seconds
        self._flushed = time.monotonic()

    def write_row(self, epinfo: dict[str, float]) -> None:
        self._writer.logger.writerow(epinfo)
        now = time.monotonic()
        if now - self._flushed >= self._seconds:
            self._writer.file_handler.flush()
            self._flushed = now

    def close(self) -> None:
        self._writer.close()  # closing flushes


class PeriodicFlushMonitor(Monitor):
    """``stable_baselines3.common.monitor.Monitor`` whose CSV (when it has one) reaches
    the disk at most once every ``flush_seconds`` [s] and on ``close``.

    SB3's writer flushes after every episode: with one-step one-shot episodes that
    was a system call per environment step. The rows, their format and
    ``load_results`` are SB3's; a crash loses at most the last ``flush_seconds``.
    """

    def __init__(self, env: gymnasium.Env, filename: str | None = None,
                 flush_seconds: float = 1.0, **kwargs: Any) -> None:  # fmt: skip
        super().__init__(env, filename, **kwargs)
        if self.results_writer is not None:
            self.results_writer = PeriodicFlushWriter(self.results_writer, flush_seconds)


class RoleIndicator(gymnasium.ObservationWrapper):
    """Appends the one-hot role of :data:`ROLE_INDICATOR` to the ego's observation.

    Lets a parameter-sharing self-play policy (:mod:`baselines.selfplay`) play
    the single-agent (ego) environment.
    """

    def __init__(self, env: gymnasium.Env, role: str = "ego") -> None:
        super().__init__(env)
        self._flag = np.asarray(ROLE_INDICATOR[role], dtype=np.float32)
        self.observation_space = with_role_space(env.observation_space)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return np.concatenate([observation, self._flag]).astype(np.float32)


def with_role_space(space: gymnasium.spaces.Box) -> gymnasium.spaces.Box:
    """The observation space with the two role entries in [0, 1] appended."""
    low = np.concatenate([space.low, np.zeros(2, np.float32)])
    high = np.concatenate([space.high, np.ones(2, np.float32)])
    return gymnasium.spaces.Box(low, high, dtype=np.float32)


# --------------------------------------------------------------------------- #
# Cached one-shot decisions
# --------------------------------------------------------------------------- #


def scene_key(info: Mapping[str, Any]) -> str:
    """A JSON key of (role, scene): exact floats, so equal scenes give equal keys."""
    scene = info["state"]
    veh = [
        [v.s, v.v, None if v.waypoints is None else list(v.waypoints)]
        for v in (scene.ego, scene.opponent)
    ]
    return json.dumps([info["agent"], scene.config.name, scene.time, veh])


class CachedAgent:
    """Memoizes a deterministic agent's actions by (role, scene).

    Exact for an agent whose action is a function of the scene alone (the
    GTP-UDrive agent in fast mode at the first decision: its solver is
    deterministic and seed-independent, and there is no warm start at t = 0),
    which is every decision of the one-shot game. Do not use it in receding mode.

    Args:
        agent: the wrapped agent (``reset`` / ``act``).
        table: known actions, ``{scene_key: action list}``.
    """

    def __init__(self, agent: Any, table: Mapping[str, Any] | None = None) -> None:
        self.agent = agent
        self.table: dict[str, Any] = dict(table or {})
        self.hits = 0
        self.misses = 0

    def reset(self, seed: int | None = None) -> None:
        self.agent.reset(seed=seed)

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> Any:
        key = scene_key(info)
        if key in self.table:
            self.hits += 1
            return _as_action(self.table[key])
        self.misses += 1
        action = self.agent.act(observation, info)
        self.table[key] = _to_jsonable(action)
        return action

    def save(self, path: str | os.PathLike) -> None:
        """Write the table as JSON (atomically)."""
        with atomic_path(path) as tmp:
            Path(tmp).write_text(json.dumps(self.table))

    @staticmethod
    def load_table(path: str | os.PathLike) -> dict[str, Any]:
        """Read a table written by :meth:`save`."""
        return json.loads(Path(path).read_text())


def _to_jsonable(action: Any) -> Any:
    a = np.asarray(action)
    return int(a) if a.dtype.kind in "iu" and a.ndim == 0 else [float(x) for x in a.ravel()]


def _as_action(value: Any) -> Any:
    return value if isinstance(value, int) else np.asarray(value, dtype=np.float32)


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
    return gtp_env.registry.make_agent(name, **kwargs)


def _precompute_one(job: tuple[str, dict, str, dict, int, str]) -> tuple[str, Any]:
    name, kwargs, env_id, env_kwargs, seed, role = job
    agent = _worker_agent(name, kwargs)
    spec = gtp_env.ENV_IDS[env_id]
    par = gtp_env.parallel_env(mode=spec["mode"], **env_kwargs)
    obs, infos = par.reset(seed=seed)
    agent.reset(seed=seed)
    return scene_key(infos[role]), _to_jsonable(agent.act(obs[role], infos[role]))


_WORKER_AGENTS: dict[str, Any] = {}


def _worker_agent(name: str, kwargs: dict) -> Any:
    key = json.dumps([name, kwargs], sort_keys=True)
    if key not in _WORKER_AGENTS:
        _WORKER_AGENTS[key] = gtp_env.registry.make_agent(name, **kwargs)
    return _WORKER_AGENTS[key]


def precompute_actions(
    name: str,
    env_id: str,
    seeds: Iterable[int],
    *,
    agent_kwargs: Mapping[str, Any] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    role: str = "opponent",
    processes: int = 2,
    progress: bool = True,
    known: Mapping[str, Any] | None = None,
    save_to: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """The first-decision actions of agent ``name`` playing ``role`` from each seed's scene.

    Runs in a ``spawn`` process pool (one agent per worker).

    Args:
        name: a registered agent name (e.g. ``"gtp"``).
        env_id: the Gymnasium id whose environment draws the scenes.
        seeds: scene seeds.
        agent_kwargs: the agent's constructor arguments.
        env_kwargs: the environment's keyword arguments (scenario, overrides).
        role: ``"ego"`` or ``"opponent"``.
        processes: worker processes (1 = in this process).
        progress: show a progress bar.
        known: a table already computed: its scenes are skipped.
        save_to: write ``known`` + the new entries here every :data:`SAVE_EVERY`
            decisions and at the end (atomically).

    Returns:
        A table for :class:`CachedAgent`: the new entries only.
    """
    from tqdm.auto import tqdm

    known = known or {}
    jobs = [
        (name, dict(agent_kwargs or {}), env_id, dict(env_kwargs or {}), int(s), role)
        for s in seeds
    ]
    if known:
        spec = gtp_env.ENV_IDS[env_id]
        par = gtp_env.parallel_env(mode=spec["mode"], **dict(env_kwargs or {}))
        jobs = [j for j in jobs if scene_key(par.reset(seed=j[4])[1][role]) not in known]
    bar = tqdm(total=len(jobs), desc=f"pre-solving {name} ({role})", disable=not progress)
    table: dict[str, Any] = {}

    def add(k: str, a: Any) -> None:
        table[k] = a
        bar.update()
        if save_to is not None and len(table) % SAVE_EVERY == 0:  # an interrupted run keeps these
            CachedAgent(None, {**known, **table}).save(save_to)

    if processes <= 1:
        for job in jobs:
            add(*_precompute_one(job))
    else:
        ctx = multiprocessing.get_context("spawn")
        with ctx.Pool(processes, initializer=_quiet_worker) as pool:
            for k, a in pool.imap_unordered(_precompute_one, jobs, chunksize=4):
                add(k, a)
    bar.close()
    if save_to is not None and table:
        CachedAgent(None, {**known, **table}).save(save_to)
    return table


SAVE_EVERY = 50
"""Pre-solved decisions between two saves of the table."""


def _quiet_worker() -> None:
    """Worker initializer: one torch thread per process (two workers on two cores)."""
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover - torch is a dependency of the rl extra
        pass


# --------------------------------------------------------------------------- #
# Timing and progress
# --------------------------------------------------------------------------- #


class VecEnvTimer(VecEnvWrapper):
    """Accumulates the wall time the learner waits on the vectorized environment [s].

    Measured in the learner's process around ``reset`` and ``step_async`` +
    ``step_wait``: with ``SubprocVecEnv`` it is the time blocked on the workers.
    ``first_reset_time`` is the first ``reset`` alone (it loads the compiled
    kernels, a one-time cost of a few tenths of a second, also in ``env_time``).
    """

    def __init__(self, venv: VecEnv) -> None:
        super().__init__(venv)
        self.env_time = 0.0
        self.env_steps = 0
        self.first_reset_time: float | None = None

    def reset(self) -> Any:
        t0 = time.perf_counter()
        obs = self.venv.reset()
        dt = time.perf_counter() - t0
        self.env_time += dt
        if self.first_reset_time is None:
            self.first_reset_time = dt
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        t0 = time.perf_counter()
        self.venv.step_async(actions)
        self.env_time += time.perf_counter() - t0

    def next_observations(self) -> Any:
        """:meth:`baselines.pipeline.PipelinedVecEnv.next_observations`, timed."""
        t0 = time.perf_counter()
        obs = self.venv.next_observations()
        self.env_time += time.perf_counter() - t0
        return obs

    def step_wait(self) -> Any:
        t0 = time.perf_counter()
        out = self.venv.step_wait()
        self.env_time += time.perf_counter() - t0
        self.env_steps += self.num_envs
        return out


class TqdmCallback(BaseCallback):
    """Progress bar over the environment steps of this ``learn`` call (plain tqdm)."""

    def __init__(self, desc: str = "training") -> None:
        super().__init__()
        self.desc = desc
        self.pbar = None

    def _on_training_start(self) -> None:
        from tqdm.auto import tqdm

        total = self.locals["total_timesteps"] - self.model.num_timesteps
        self.pbar = tqdm(total=total, desc=self.desc, unit="step", dynamic_ncols=True)

    def _on_step(self) -> bool:
        self.pbar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        if self.pbar is not None:
            self.pbar.refresh()
            self.pbar.close()
