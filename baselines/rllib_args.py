"""The arguments of one RLlib training run: a typed, validated, frozen :class:`RLlibArgs`.

The command line (``gtp-udrive train --backend rllib``) and the hyper-parameter file
(``configs/baselines/rllib_ppo.yml``, read by :func:`baselines.hyperparams.load_hyperparams`)
meet in :meth:`RLlibArgs.resolve`, which merges and checks them (the message names the
option or config key, the bad value and what was expected), as
:class:`baselines.train_args.TrainArgs` does for the stable-baselines3 runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import os
import shlex
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from baselines.envs import env_action_type, env_mode, env_short, resolve_env_id
from baselines.hyperparams import config_count, config_mapping, load_hyperparams
from baselines.rllib_env import POLICIES, module_ids
from gtp_env.envs.rewards import check_reward_transform

ALGO = "rllib_ppo"
"""The hyper-parameter file's stem (``configs/baselines/rllib_ppo.yml``) and run-name prefix."""

KEYS = (
    "n_timesteps",
    "policies",
    "num_env_runners",
    "num_envs_per_env_runner",
    "num_learners",
    "torch_threads",
    "reward_transform",
    "env_kwargs",
    "eval_freq",
    "n_eval_episodes",
    "log_std_init_per_dim",
    "action_mean_init_per_dim",
    "model",
)
"""Keys of a hyper-parameter entry read here; every other key goes to ``PPOConfig.training``."""


@dataclass(frozen=True, kw_only=True)
class RLlibArgs:
    """Everything one RLlib run is given; build it with :meth:`resolve`.

    Each field says where it comes from: a command-line option, a config key, or both
    (the option wins).
    """

    # --- the run (command line)
    env_id: str
    """``--env``: the Gymnasium id whose mode and action type the parallel env takes."""
    policies: str = "independent"
    """``--policies`` / ``policies``: ``independent`` (one module per agent, each learning
    its own general-sum reward) or ``shared`` (one module drives both agents, the role
    appended to its observation: parameter-sharing self-play)."""
    seed: int = 0
    """``--seed``: RLlib's seed (env runners, modules, sampling), in [0, 2**31 - 1]."""
    out_dir: str = "runs"
    """``--out``: parent folder of the run folder."""
    config: str | None = None
    """``--config``: the hyper-parameter file given (None: the default file or a mapping)."""
    resume: str | None = None
    """``--resume``: an Algorithm checkpoint folder to continue from (its step count), or
    None."""
    ray_address: str | None = None
    """``--ray-address``: an existing Ray cluster (``host:port`` or ``auto``); None: a
    local Ray session on this machine's cores."""
    progress: bool = True
    """Not ``--no-progress``: show a progress bar."""
    command: str
    """The command line recorded in ``command.txt``."""

    # --- budget and workers (command line over config)
    timesteps: int
    """``--timesteps`` / ``n_timesteps``: total environment steps (one per joint action);
    RLlib stops at the first iteration that reaches it."""
    num_env_runners: int | None = None
    """``--num-env-runners`` / ``num_env_runners``: remote env runners (0: sample in the
    driver; None: the free cores, the Ray session's CPUs minus one when that is 2 or more,
    else 0: :func:`baselines.rllib_train.default_env_runners`)."""
    num_envs_per_env_runner: int = 16
    """``--envs-per-runner`` / ``num_envs_per_env_runner``: envs each runner steps together."""
    num_learners: int = 0
    """``--num-learners`` / ``num_learners``: remote learners (0: the learner in the driver)."""

    # --- training keys of the config
    torch_threads: int = 1
    """``torch_threads``: torch threads of the driver process."""
    reward_transform: str | None = "log1p"
    """``reward_transform``: the env argument, ``"log1p"`` (``-Q -> -log(1 + Q)``) or None
    (``"none"``: the raw ``-Q``)."""
    env_kwargs: dict[str, Any]
    """``env_kwargs``: keyword arguments of :func:`gtp_env.parallel_env` (scenario, ...)."""
    eval_freq: int
    """``eval_freq``: environment steps between evaluations (each saves a checkpoint)."""
    n_eval_episodes: int = 20
    """``n_eval_episodes``: episodes per evaluation (fixed scenes, both modules playing)."""
    log_std_init_per_dim: list[float] | None = None
    """``log_std_init_per_dim``: initial log standard deviation per action dimension
    (needs ``model.free_log_std``), or None (RLlib's)."""
    action_mean_init_per_dim: list[float] | None = None
    """``action_mean_init_per_dim``: initial mean action per dimension (normalized units;
    needs ``model.free_log_std``), or None (RLlib's)."""
    model: dict[str, Any]
    """``model``: fields of RLlib's ``DefaultModelConfig`` (``fcnet_hiddens``, ...)."""
    training: dict[str, Any]
    """Every other config key: keyword arguments of ``PPOConfig.training``."""
    hyperparams: dict[str, Any]
    """The merged config entry as read (``config.yml`` records it)."""

    @property
    def mode(self) -> str:
        """The env's mode: ``"one_shot"`` or ``"receding"``."""
        return env_mode(self.env_id)

    @property
    def action_type(self) -> str:
        """``"continuous"`` or ``"discrete"``."""
        return env_action_type(self.env_id)

    @property
    def module_ids(self) -> tuple[str, ...]:
        """The RLModules trained: ``("ego", "opponent")`` or ``("shared",)``."""
        return module_ids(self.policies)

    @property
    def run_name(self) -> str:
        """``rllib_ppo_<env>_<policies>_seed<seed>``: the run folder's name."""
        return f"{ALGO}_{env_short(self.env_id)}_{self.policies}_seed{self.seed}"

    def env_config(self) -> dict[str, Any]:
        """The ``env_config`` of :class:`baselines.rllib_env.LeftTurnMultiAgentEnv`."""
        return {
            "mode": self.mode,
            "action_type": self.action_type,
            "env_kwargs": dict(self.env_kwargs),
            "reward_transform": self.reward_transform,
            "role_indicator": self.policies == "shared",
        }

    def record(self) -> dict[str, Any]:
        """The command-line arguments, as ``args.yml`` holds them (before ``reproduce``)."""
        return {
            "backend": "rllib",
            "env_id": self.env_id,
            "policies": self.policies,
            "timesteps": self.timesteps,
            "seed": self.seed,
            "out_dir": self.out_dir,
            "config": self.config,
            "resume": self.resume,
            "ray_address": self.ray_address,
            "num_env_runners": self.num_env_runners,
            "num_envs_per_env_runner": self.num_envs_per_env_runner,
            "num_learners": self.num_learners,
            "progress": self.progress,
        }

    def reproduce(self) -> str:
        """A ``gtp-udrive train --backend rllib`` command that reruns this run."""
        cmd = ["gtp-udrive", "train", "--backend", "rllib", "--env", self.env_id]
        cmd += ["--policies", self.policies, "--timesteps", str(self.timesteps)]
        cmd += ["--seed", str(self.seed), "--out", self.out_dir]
        for option, value in (
            ("--config", self.config),
            ("--resume", self.resume),
            ("--ray-address", self.ray_address),
            ("--num-env-runners", self.num_env_runners),
        ):
            if value is not None:
                cmd += [option, str(value)]
        cmd += ["--envs-per-runner", str(self.num_envs_per_env_runner)]
        return shlex.join(cmd)

    def config_record(self) -> dict[str, Any]:
        """The merged entry with the values this run used, as ``config.yml`` holds it."""
        return {
            self.env_id: {
                **self.hyperparams,
                "n_timesteps": self.timesteps,
                "policies": self.policies,
                "num_env_runners": self.num_env_runners,
                "num_envs_per_env_runner": self.num_envs_per_env_runner,
                "num_learners": self.num_learners,
            }
        }

    @classmethod
    def resolve(
        cls,
        env_id: str = "oneshot",
        policies: str | None = None,
        timesteps: int | None = None,
        seed: int = 0,
        out_dir: str | os.PathLike = "runs",
        config: str | os.PathLike | Mapping[str, Any] | None = None,
        resume: str | os.PathLike | None = None,
        ray_address: str | None = None,
        num_env_runners: int | None = None,
        num_envs_per_env_runner: int | None = None,
        num_learners: int | None = None,
        progress: bool = True,
        *,
        command: str | None = None,
    ) -> RLlibArgs:
        """The arguments of :func:`baselines.rllib_train.train_rllib`, merged and checked.

        Raises:
            ValueError: a bad argument or config value, naming it.
            FileNotFoundError: ``config`` or ``resume`` does not exist.
        """
        from gtp_env.checks import check_out_dir

        # ---- the env and the config entry
        env_id = resolve_env_id(env_id)
        if config is not None and not isinstance(config, Mapping) and not Path(config).is_file():
            raise FileNotFoundError(
                f"--config {config}: no such file (a YAML file of hyper-parameters)"
            )
        default_policies = "independent" if policies is None else str(policies)
        hp = load_hyperparams(ALGO, env_id, default_policies, config)
        if policies is None and "policies" in hp:  # the config names the variant
            hp = load_hyperparams(ALGO, env_id, str(hp["policies"]), config)
        own = {k: v for k, v in hp.items() if k in KEYS}
        training = {k: v for k, v in hp.items() if k not in KEYS}

        # ---- the run (option over config)
        policies = str(policies if policies is not None else own.get("policies", "independent"))
        if policies not in POLICIES:
            raise ValueError(f"--policies (policies) must be one of {POLICIES}, got {policies!r}")
        timesteps = config_count(
            "--timesteps (n_timesteps)",
            timesteps if timesteps is not None else own.get("n_timesteps", 20_000),
        )
        seed = config_count("--seed", seed, low=0, high=2**31 - 1)
        runners = num_env_runners if num_env_runners is not None else own.get("num_env_runners")
        if runners is not None:
            runners = config_count("--num-env-runners (num_env_runners)", runners, low=0)
        envs_per_runner = config_count(
            "--envs-per-runner (num_envs_per_env_runner)",
            num_envs_per_env_runner
            if num_envs_per_env_runner is not None
            else own.get("num_envs_per_env_runner", 16),
        )
        learners = config_count(
            "--num-learners (num_learners)",
            num_learners if num_learners is not None else own.get("num_learners", 0),
            low=0,
        )
        if ray_address is not None and (not isinstance(ray_address, str) or not ray_address):
            raise ValueError(
                f"--ray-address must be host:port, ray://host:port or auto, got {ray_address!r}"
            )

        # ---- the config's own keys
        reward_transform = check_reward_transform(own.get("reward_transform", "log1p"))
        env_kwargs = config_mapping("env_kwargs", own.get("env_kwargs"))
        eval_freq = config_count("eval_freq", own.get("eval_freq", max(timesteps // 5, 1)))
        n_eval = config_count("n_eval_episodes", own.get("n_eval_episodes", 20), low=0)
        torch_threads = config_count("torch_threads", own.get("torch_threads", 1))
        model = _check_model(config_mapping("model", own.get("model")))
        log_std = _check_per_dim(
            "log_std_init_per_dim", own.get("log_std_init_per_dim"), model, env_id
        )
        mean = _check_per_dim(
            "action_mean_init_per_dim", own.get("action_mean_init_per_dim"), model, env_id
        )
        _check_training(training)

        # ---- files
        if resume is not None:
            _check_resume(resume)
        check_out_dir(out_dir)
        import gtp_env

        gtp_env.parallel_env(**{"mode": env_mode(env_id), **env_kwargs})  # bad env_kwargs fail here
        return cls(
            env_id=env_id,
            policies=policies,
            seed=seed,
            out_dir=str(out_dir),
            config=None if isinstance(config, Mapping) else (str(config) if config else None),
            resume=str(Path(resume).resolve()) if resume else None,
            ray_address=ray_address,
            progress=bool(progress),
            command=command or shlex.join([sys.executable, *sys.argv]),
            timesteps=timesteps,
            num_env_runners=runners,
            num_envs_per_env_runner=envs_per_runner,
            num_learners=learners,
            torch_threads=torch_threads,
            reward_transform=reward_transform,
            env_kwargs=env_kwargs,
            eval_freq=eval_freq,
            n_eval_episodes=n_eval,
            log_std_init_per_dim=log_std,
            action_mean_init_per_dim=mean,
            model=model,
            training=training,
            hyperparams=hp,
        )


# --------------------------------------------------------------------------- #
# Command line
# --------------------------------------------------------------------------- #

DESCRIPTION = (
    "Train RLlib multi-agent PPO on the GTP-UDrive parallel environment: one policy per "
    "agent (independent learners) or one shared policy (self-play), on a local Ray session "
    "or an existing Ray cluster (--ray-address)."
)
"""The first line of ``gtp-udrive train --backend rllib --help``."""


def build_parser(prog: str = "gtp-udrive train --backend rllib") -> argparse.ArgumentParser:
    """The options of ``gtp-udrive train --backend rllib``: those of :meth:`RLlibArgs.resolve`."""
    p = argparse.ArgumentParser(prog=prog, description=DESCRIPTION)
    p.add_argument(
        "--backend",
        choices=("rllib",),
        default="rllib",
        help="rllib (this trainer; sb3, the default of gtp-udrive train, has its own options)",
    )
    p.add_argument(
        "--env",
        "--env-id",
        dest="env_id",
        default="oneshot",
        help="Gymnasium id or short name: oneshot, receding, discrete, oneshot_discrete",
    )
    p.add_argument(
        "--policies",
        choices=POLICIES,
        default=None,
        help="independent (one module per agent) or shared (one module for both, self-play) "
        "(default: the config's, else independent)",
    )
    p.add_argument(
        "-n", "--timesteps", type=int, default=None, help="total env steps (default: config)"
    )
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument(
        "-f", "--out", dest="out_dir", default="runs", help="parent folder of the run folder"
    )
    p.add_argument(
        "-c",
        "--config",
        default=None,
        help="hyper-parameter YAML (default: configs/baselines/rllib_ppo.yml)",
    )
    p.add_argument(
        "--resume", default=None, metavar="CHECKPOINT", help="Algorithm checkpoint to continue"
    )
    p.add_argument(
        "--ray-address",
        default=None,
        help="an existing Ray cluster (host:port, ray://host:port or auto); default: a local "
        "Ray session on this machine",
    )
    p.add_argument(
        "--num-env-runners",
        type=int,
        default=None,
        help="remote env runners (0: sample in the driver; default: the config's, else the "
        "free cores, the session's CPUs minus one when that is 2 or more, else 0)",
    )
    p.add_argument(
        "--envs-per-runner",
        dest="num_envs_per_env_runner",
        type=int,
        default=None,
        help="envs per env runner (default: config)",
    )
    p.add_argument(
        "--num-learners",
        type=int,
        default=None,
        help="remote learners (0, the default: the learner in the driver)",
    )
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    return p


# --------------------------------------------------------------------------- #
# Checks
# --------------------------------------------------------------------------- #


def _check_model(model: dict[str, Any]) -> dict[str, Any]:
    """``model``'s keys are fields of RLlib's ``DefaultModelConfig``."""
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    fields = {f.name for f in dataclasses.fields(DefaultModelConfig)}
    unknown = sorted(set(model) - fields)
    if unknown:
        raise ValueError(
            f"model: unknown key(s) {unknown}; expected fields of ray.rllib's "
            f"DefaultModelConfig such as fcnet_hiddens, fcnet_activation, free_log_std"
        )
    return model


def _check_per_dim(
    key: str, values: Any, model: Mapping[str, Any], env_id: str
) -> list[float] | None:
    """``key``: one number in (-20, 20) per action dimension, with a free log std (the
    policy head then outputs the means alone)."""
    if values is None:
        return None
    from gtp_env.model.strategy import STRATEGY_DIM

    if env_action_type(env_id) != "continuous" or not model.get("free_log_std"):
        raise ValueError(
            f"{key} needs continuous actions and model.free_log_std: true "
            f"(env {env_id}, free_log_std {model.get('free_log_std')!r}); set it to null"
        )
    ok = isinstance(values, list | tuple) and len(values) == STRATEGY_DIM
    if not ok or not all(isinstance(v, int | float) and abs(v) < 20 for v in values):
        raise ValueError(f"{key} must be {STRATEGY_DIM} numbers in (-20, 20), got {values!r}")
    return [float(v) for v in values]


def _check_training(training: Mapping[str, Any]) -> None:
    """Every other key is an argument of ``PPOConfig.training`` (a typo would otherwise
    reach RLlib as a TypeError or be ignored)."""
    from ray.rllib.algorithms.algorithm_config import AlgorithmConfig
    from ray.rllib.algorithms.ppo import PPOConfig

    params = set(inspect.signature(PPOConfig.training).parameters)
    params |= set(inspect.signature(AlgorithmConfig.training).parameters)
    params -= {"self", "kwargs"}
    unknown = sorted(set(training) - params)
    if unknown:
        raise ValueError(
            f"unknown config key(s) {unknown} for rllib PPO: neither keys {list(KEYS)} nor "
            "arguments of ray.rllib PPOConfig.training"
        )


def _check_resume(resume: str | os.PathLike) -> None:
    """``resume`` is an RLlib Algorithm checkpoint folder."""
    from agents.rllib_agent import CHECKPOINT_FILE

    path = Path(resume)
    if not (path / CHECKPOINT_FILE).is_file():
        raise FileNotFoundError(
            f"--resume {resume}: not an RLlib Algorithm checkpoint folder (no {CHECKPOINT_FILE})"
        )
