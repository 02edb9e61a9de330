"""The arguments of one training run: a typed, validated, frozen :class:`TrainArgs`.

The command line (``gtp-udrive train``) and the hyper-parameter file
(``configs/baselines/<algo>.yml``, :mod:`baselines.hyperparams`) meet in one place,
:meth:`TrainArgs.resolve`: it merges the two, checks every value (the message names
the option or config key, the bad value and what was expected) and returns the
arguments :func:`baselines.train.train` runs from, as cleanrl's ``Args``.
"""

from __future__ import annotations

import argparse
import inspect
import os
import shlex
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from baselines.envs import (
    VEC_ENVS,
    env_action_type,
    env_mode,
    env_short,
    make_opponent,
    resolve_env_id,
)
from baselines.hyperparams import (
    TRAIN_KEYS,
    config_count,
    config_mapping,
    load_hyperparams,
    opponent_key,
    split_hyperparams,
    with_schedules,
)
from baselines.wrappers import check_reward_transform

ALGOS = ("ppo", "sac", "dqn")
"""The algorithms with a config in ``configs/baselines/`` (and smoke-tested)."""
ACTION_TYPES = {"ppo": ("continuous", "discrete"), "sac": ("continuous",), "dqn": ("discrete",)}
"""The action types each algorithm supports (stable-baselines3)."""


@dataclass(frozen=True, kw_only=True)
class TrainArgs:
    """Everything one training run is given; build it with :meth:`resolve`.

    Each field says where it comes from: a command-line option, a key of the
    hyper-parameter entry (config), or both (the option wins).
    """

    # --- the run (command line)
    algo: str
    """``--algo``: ``"ppo"``, ``"sac"`` (continuous actions) or ``"dqn"`` (discrete)."""
    env_id: str
    """``--env``: the Gymnasium id (a short name such as ``oneshot`` resolved)."""
    opponent: str = "nominal"
    """``--opponent``: a registered agent name, an opponent-role model ``.zip``, or
    ``"self"`` (self-play: one policy drives both vehicles)."""
    seed: int = 0
    """``--seed``: seed of the policy, the vectorized envs and the scene pool, in
    [0, 2**32 - 1]."""
    out_dir: str = "runs"
    """``--out``: parent folder of the run folder."""
    config: str | None = None
    """``--config``: the hyper-parameter file given (None: the default file, or a
    mapping was given)."""
    resume: str | None = None
    """``--resume``: a checkpoint ``.zip`` saved by ``algo`` to continue from (keeps its
    step count), or None."""
    progress: bool = True
    """Not ``--no-progress``: show progress bars."""
    command: str
    """The command line recorded in ``command.txt`` (default: this process's)."""

    # --- budget and vectorized envs (command line over config)
    timesteps: int
    """``--timesteps`` / ``n_timesteps`` (default 10,000): total environment steps; with
    ``resume`` the run continues up to this total."""
    n_envs: int = 2
    """``--n-envs`` / ``n_envs``: environments in parallel (self-play: 2 slots each)."""
    vec_env: str = "flat"
    """``--vec-env`` / ``vec_env``: one of :data:`baselines.envs.VEC_ENVS`; ``pipelined``
    is for PPO on one-shot envs and trains ``flat`` (the same model) on one core."""

    # --- training keys of the config (baselines.hyperparams.TRAIN_KEYS)
    policy: str = "MlpPolicy"
    """``policy``: the stable-baselines3 policy name."""
    reward_transform: str | None = None
    """``reward_transform``: ``"log1p"`` (``-Q -> -log(1 + Q)``), ``"log_capped"``
    (:func:`gtp_env.envs.rewards.log_capped_payoff`), ``"none"`` or None."""
    env_kwargs: dict[str, Any]
    """``env_kwargs``: keyword arguments of the environment (scenario, overrides)."""
    opponent_kwargs: dict[str, Any]
    """``opponent_kwargs``: keyword arguments of the opponent agent (e.g. ``budget_ms``
    [ms] of ``gtp``)."""
    scene_pool: int | None = None
    """``scene_pool``: train on this many fixed scenes (drawn from ``seed``), or None
    (every episode a new scene)."""
    n_eval_episodes: int = 20
    """``n_eval_episodes``: episodes per evaluation (fixed scenes)."""
    eval_freq: int
    """``eval_freq``: environment steps between evaluations (default ``timesteps // 10``)."""
    save_freq: int
    """``save_freq``: environment steps between checkpoints (default ``timesteps // 5``)."""
    torch_threads: int = 1
    """``torch_threads``: torch threads of the learner."""
    pipeline_workers: int = 1
    """``pipeline_workers``: worker processes of ``vec_env: pipelined``."""
    log_std_init_per_dim: list[float] | None = None
    """``log_std_init_per_dim``: initial log standard deviation of a Gaussian policy per
    action dimension, or None (the algorithm's)."""
    action_mean_init_per_dim: list[float] | None = None
    """``action_mean_init_per_dim``: initial mean of a Gaussian policy per action dimension
    (normalized action units; the action head's bias), or None (the algorithm's: 0)."""
    action_residual: dict[str, Any] | None = None
    """``action_residual``: ``{"scale": [6 numbers], "anchor": "nominal"}``, the policy's
    action a correction around the nominal strategy (:mod:`agents.residual`), or None."""
    no_wait_band: float | None = None
    """``no_wait_band``: the share in (0, 1) of the wait action's range played as "do not
    stop" (:mod:`agents.wait_band`: SAC's squashed actions never reach the no-wait face),
    or None."""

    # --- the rest of the config
    algo_kwargs: dict[str, Any]
    """Every other config key: keyword arguments of the stable-baselines3 algorithm."""
    hyperparams: dict[str, Any]
    """The merged config entry as read (``config.yml`` records it)."""

    @property
    def selfplay(self) -> bool:
        """Whether both vehicles are driven by the policy being trained."""
        return self.opponent == "self"

    @property
    def mode(self) -> str:
        """The env's mode: ``"one_shot"`` or ``"receding"``."""
        return env_mode(self.env_id)

    @property
    def run_name(self) -> str:
        """``<algo>_<env>_vs_<opponent>_seed<seed>``: the run folder's name."""
        env, opponent = env_short(self.env_id), opponent_key(self.opponent)
        return f"{self.algo}_{env}_vs_{opponent}_seed{self.seed}"

    def record(self) -> dict[str, Any]:
        """The command-line arguments, as ``args.yml`` holds them (before ``reproduce``)."""
        return {
            "algo": self.algo,
            "env_id": self.env_id,
            "opponent": self.opponent,
            "timesteps": self.timesteps,
            "seed": self.seed,
            "out_dir": self.out_dir,
            "config": self.config,
            "resume": self.resume,
            "n_envs": self.n_envs,
            "vec_env": self.vec_env,
            "progress": self.progress,
        }

    def config_record(self) -> dict[str, Any]:
        """The merged entry with the values this run used, as ``config.yml`` holds it."""
        return {
            self.env_id: {
                **self.hyperparams,
                "n_timesteps": self.timesteps,
                "n_envs": self.n_envs,
                "vec_env": self.vec_env,
            }
        }

    @classmethod
    def resolve(
        cls,
        algo: str,
        env_id: str,
        opponent: str = "nominal",
        timesteps: int | None = None,
        seed: int = 0,
        out_dir: str | os.PathLike = "runs",
        config: str | os.PathLike | Mapping[str, Any] | None = None,
        resume: str | os.PathLike | None = None,
        n_envs: int | None = None,
        progress: bool = True,
        *,
        vec_env: str | None = None,
        command: str | None = None,
    ) -> TrainArgs:
        """The arguments of :func:`baselines.train.train`, merged with the config and checked.

        Also builds the opponent once (a bad name, model path or kwargs fail here) and
        checks the output folder, so that nothing bad reaches the run folder.

        Raises:
            ValueError: a bad argument or config value, naming it.
            FileNotFoundError: ``config`` or ``resume`` does not exist.
        """
        # ---- the algorithm, the env, the config entry
        algo = str(algo).lower()
        if algo not in ALGOS:
            raise ValueError(f"unknown algo {algo!r}; expected one of {list(ALGOS)}")
        env_id = resolve_env_id(env_id)
        opponent = str(opponent)
        if config is not None and not isinstance(config, Mapping) and not Path(config).is_file():
            raise FileNotFoundError(
                f"--config {config}: no such file (a YAML file of hyper-parameters)"
            )
        hp = load_hyperparams(algo, env_id, opponent, config)
        train_hp, algo_kwargs = split_hyperparams(hp)
        # ---- budget, vectorized envs and the config's training keys (option over config)
        timesteps = config_count(
            "--timesteps (n_timesteps)",
            timesteps if timesteps is not None else train_hp.get("n_timesteps", 10_000),
        )
        seed = config_count("--seed", seed, low=0, high=2**32 - 1)
        n_envs = config_count(
            "--n-envs (n_envs)", n_envs if n_envs is not None else train_hp.get("n_envs", 2)
        )
        vec_env = vec_env or train_hp.get("vec_env", "flat")
        if vec_env not in VEC_ENVS:
            raise ValueError(f"vec_env must be one of {list(VEC_ENVS)}, got {vec_env!r}")
        reward_transform = train_hp.get("reward_transform")
        env_kwargs = config_mapping("env_kwargs", train_hp.get("env_kwargs"))
        # ValueError for an unknown transform, or log_capped on a dense reward
        check_reward_transform(
            reward_transform, None if env_mode(env_id) == "one_shot" else env_kwargs.get("reward")
        )
        opp_kwargs = config_mapping("opponent_kwargs", train_hp.get("opponent_kwargs"))
        pool_size = train_hp.get("scene_pool")
        if pool_size is not None:
            pool_size = config_count("scene_pool", pool_size)
        n_eval = config_count("n_eval_episodes", train_hp.get("n_eval_episodes", 20))
        eval_freq = config_count("eval_freq", train_hp.get("eval_freq", max(timesteps // 10, 1)))
        save_freq = config_count("save_freq", train_hp.get("save_freq", max(timesteps // 5, 1)))
        torch_threads = config_count("torch_threads", train_hp.get("torch_threads", 1))
        pipeline_workers = config_count("pipeline_workers", train_hp.get("pipeline_workers", 1))
        policy = train_hp.get("policy", "MlpPolicy")
        # ---- the algorithm fits the env, its kwargs and the machine
        _check_algo(algo, env_id, algo_kwargs, policy)
        with_schedules(algo_kwargs)  # ValueError for a bad 'lin_' value
        selfplay = opponent == "self"
        if vec_env == "pipelined" and not selfplay:
            if algo != "ppo" or env_mode(env_id) != "one_shot":
                raise ValueError(
                    f"vec_env 'pipelined' is for PPO on one-shot envs (every step ends its "
                    f"episode), not {algo} on {env_id}; use 'flat'"
                )
            if opponent == "mixture":
                raise ValueError(
                    "vec_env 'pipelined' does not track the member of the episodes it prepares "
                    "ahead (info['opponent_name']); use 'flat' with --opponent mixture"
                )
            if (os.cpu_count() or 1) < 2:
                vec_env = "flat"  # no second core to run the worker on: the same model in-process
        residual = _residual(train_hp.get("action_residual"), env_id, vec_env, selfplay)
        band = _wait_band(train_hp.get("no_wait_band"), env_id, vec_env, selfplay, residual)
        # ---- files and the opponent
        if resume:
            _check_resume(resume, algo)
        if not selfplay:
            make_opponent(opponent, opp_kwargs)  # a bad name, model path or kwargs fail here
        from gtp_env.checks import check_out_dir

        check_out_dir(out_dir)
        return cls(
            algo=algo,
            env_id=env_id,
            opponent=opponent,
            seed=int(seed),
            out_dir=str(out_dir),
            config=None if isinstance(config, Mapping) else (str(config) if config else None),
            resume=str(resume) if resume else None,
            progress=bool(progress),
            command=command or shlex.join([sys.executable, *sys.argv]),
            timesteps=timesteps,
            n_envs=n_envs,
            vec_env=vec_env,
            policy=policy,
            reward_transform=reward_transform,
            env_kwargs=env_kwargs,
            opponent_kwargs=opp_kwargs,
            scene_pool=pool_size,
            n_eval_episodes=n_eval,
            eval_freq=eval_freq,
            save_freq=save_freq,
            torch_threads=torch_threads,
            pipeline_workers=pipeline_workers,
            log_std_init_per_dim=train_hp.get("log_std_init_per_dim"),
            action_mean_init_per_dim=train_hp.get("action_mean_init_per_dim"),
            action_residual=residual,
            no_wait_band=band,
            algo_kwargs=algo_kwargs,
            hyperparams=hp,
        )


# --------------------------------------------------------------------------- #
# Command line
# --------------------------------------------------------------------------- #

DESCRIPTION = "Train a stable-baselines3 baseline (PPO, SAC, DQN) on a GTP-UDrive environment."
"""The first line of ``gtp-udrive train --help``."""


def build_parser(prog: str = "gtp-udrive train") -> argparse.ArgumentParser:
    """The options of ``gtp-udrive train``: the arguments of :meth:`TrainArgs.resolve`."""
    p = argparse.ArgumentParser(
        prog=prog,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--algo", required=True, choices=ALGOS, help="RL algorithm")
    p.add_argument(
        "--env",
        "--env-id",
        dest="env_id",
        default="oneshot",
        help="Gymnasium id or short name: oneshot, receding, discrete, oneshot_discrete",
    )
    p.add_argument(
        "--opponent",
        default="nominal",
        help="nominal, gap_acceptance, cautious, aggressive, gtp, random, 'mixture' (a member "
        "of those per episode, baselines.mixture), an opponent-role model .zip, or 'self' "
        "(self-play)",
    )
    p.add_argument(
        "-n",
        "--timesteps",
        type=int,
        default=None,
        help="total environment steps (default: n_timesteps of the config; PPO rounds it up "
        "to whole rollouts of n_steps x n_envs)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument(
        "-f", "--out", dest="out_dir", default="runs", help="parent folder of the run folder"
    )
    p.add_argument(
        "-c",
        "--config",
        default=None,
        help="hyper-parameter YAML (default: configs/baselines/<algo>.yml)",
    )
    p.add_argument(
        "--resume",
        default=None,
        metavar="PATH",
        help="checkpoint .zip to continue from (keeps the step count)",
    )
    p.add_argument(
        "--n-envs", type=int, default=None, help="parallel environments (default: config)"
    )
    p.add_argument(
        "--vec-env",
        choices=VEC_ENVS,
        default=None,
        help="vectorized env class: flat (in-process, no per-env wrappers), dummy, subproc, or "
        "pipelined (PPO on one-shot envs: the envs in a worker process a step ahead, the same "
        "model as flat) (default: the config's, else flat)",
    )
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    return p


# --------------------------------------------------------------------------- #
# Checks
# --------------------------------------------------------------------------- #


def _check_fixed_opponent_ego(key: str, env_id: str, selfplay: bool) -> None:
    """ValueError unless the config key ``key`` (an action map) trains a continuous ego
    against a fixed opponent."""
    if env_action_type(env_id) != "continuous" or selfplay:
        raise ValueError(
            f"{key} is for a continuous ego against a fixed opponent, not "
            f"{'self-play' if selfplay else env_id}"
        )


def _residual(spec: Any, env_id: str, vec_env: str, selfplay: bool) -> dict[str, Any] | None:
    """The checked ``action_residual`` entry (:class:`agents.residual.ResidualAction`) as its
    spec, or None; ValueError where it cannot apply."""
    from agents.residual import ResidualAction

    residual = ResidualAction.from_spec(spec)
    if residual is None:
        return None
    _check_fixed_opponent_ego("action_residual", env_id, selfplay)
    if vec_env == "pipelined":
        raise ValueError(
            "action_residual reads each env's scene as it steps; vec_env 'pipelined' prepares "
            "episodes ahead: use 'flat'"
        )
    return residual.spec()


def _wait_band(
    band: Any, env_id: str, vec_env: str, selfplay: bool, residual: dict[str, Any] | None
) -> float | None:
    """The checked ``no_wait_band`` share (:func:`agents.wait_band.check_band`), or None;
    ValueError where it cannot apply."""
    if band is None:
        return None
    from agents.wait_band import check_band

    band = check_band(band)
    _check_fixed_opponent_ego("no_wait_band", env_id, selfplay)
    if residual is not None:
        raise ValueError(
            "no_wait_band and action_residual do not combine (a residual's anchor already "
            "plays the no-wait face): give one"
        )
    if vec_env == "pipelined":
        raise ValueError("no_wait_band maps the actions of a VecEnv that steps them: use 'flat'")
    return band


def _check_algo(algo: str, env_id: str, algo_kwargs: Mapping[str, Any], policy: Any) -> None:
    """The algorithm fits the env's actions, and every other config key is one of its
    keyword arguments (a typo would otherwise reach stable-baselines3 as a TypeError)."""
    import stable_baselines3

    kind = env_action_type(env_id)
    if kind not in ACTION_TYPES[algo]:
        fits = [a for a, kinds in ACTION_TYPES.items() if kind in kinds]
        raise ValueError(
            f"{algo} does not support the {kind} actions of {env_id}; use one of {fits}"
        )
    algo_class = getattr(stable_baselines3, algo.upper())
    params = inspect.signature(algo_class.__init__).parameters
    unknown = sorted(set(algo_kwargs) - set(params) - {"self"})
    if unknown:
        raise ValueError(
            f"unknown config key(s) {unknown} for {algo}: neither training keys "
            f"{list(TRAIN_KEYS)} nor arguments of stable_baselines3.{algo_class.__name__}"
        )
    if not isinstance(policy, str):
        raise ValueError(f"policy must be a policy name such as 'MlpPolicy', got {policy!r}")


def _check_resume(resume: str | os.PathLike, algo: str) -> None:
    """``resume`` is a checkpoint file saved by ``algo``."""
    from agents.sb3_agent import check_saved_by

    path = Path(resume)
    if not path.is_file():
        raise FileNotFoundError(f"--resume {resume}: no such checkpoint file (.zip)")
    check_saved_by(path, algo, label=f"--resume {resume}")
