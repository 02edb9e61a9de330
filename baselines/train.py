"""Train a stable-baselines3 baseline (PPO, SAC, DQN) on a GTP-UDrive environment.

::

    gtp-udrive train --algo ppo --env oneshot --opponent nominal --seed 0 --out runs
    gtp-udrive train --algo sac --env receding --opponent gtp --timesteps 6000
    gtp-udrive train --algo dqn --env discrete --opponent gap_acceptance
    gtp-udrive train --algo ppo --env oneshot --opponent self     # self-play
    gtp-udrive train --algo ppo --env oneshot --resume runs/ppo_oneshot_vs_nominal_seed0/checkpoints/rl_model_10000_steps.zip

The ego learns against a fixed opponent (``nominal``, ``gap_acceptance``,
``cautious``, ``aggressive``, ``gtp``, ``random``, or an opponent-role model
``.zip``); ``--opponent mixture`` against a member of those drawn per episode
from its seed (:mod:`baselines.mixture`); ``--opponent self`` trains both agents with
one shared policy (:mod:`baselines.selfplay`). Hyper-parameters come from
``configs/baselines/<algo>.yml`` (rl-baselines3-zoo layout: keyed by env id,
with a ``default:``; see :func:`baselines.hyperparams.load_hyperparams`); the
command line and the file are merged and checked into one
:class:`~baselines.train_args.TrainArgs`.

Each run folder ``<out>/<algo>_<env>_vs_<opponent>_seed<seed>[_<k>]`` holds:
``model.zip`` (final), ``best_model.zip`` (best evaluation), ``config.yml``
(the merged hyper-parameters), ``args.yml`` (the arguments and a command to
reproduce), ``command.txt`` (the exact command line that ran), ``tb/``
(TensorBoard), ``monitor/`` (per-env episode CSVs), ``checkpoints/``,
``evaluations.npz`` and ``evaluations.png`` (the evaluation curve), and
``summary.json`` (wall time, steps per second, share of time in the
environment, versions).

One-shot PPO trains with ``vec_env: pipelined`` (:mod:`baselines.pipeline`): the
environments run in a worker process on the second core, a step ahead of the
learner, and give the model ``flat`` gives, bit for bit.

``--resume CHECKPOINT.zip`` loads the model (and its replay buffer, for SAC and
DQN, when saved next to it) and continues the step count
(``reset_num_timesteps=False``) up to ``--timesteps`` in total, in a new run folder.

Opponent ``gtp`` (an equilibrium solve per decision): in one-shot mode
with ``scene_pool: N`` in the config, training starts from N fixed scenes whose
GTP decisions are solved once, on both cores, before training
(:func:`agents.cached.precompute_actions`); exact, since the one-shot
decision depends on the scene alone (the ``gtp`` member of a mixture too). In receding mode the config gives the
solver a small per-decision budget (``opponent_kwargs: {budget_ms: ...}``).

``gtp-udrive train`` is the entry point (one-line errors); ``python -m baselines.train``
runs the same :func:`main`.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import platform
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.envs import env_short, make_vec_env
from baselines.hyperparams import opponent_key, with_schedules
from baselines.mixture import cached_member
from baselines.run_folder import (
    make_run_dir,
    reproduce_command,
    versions,
    write_json,
    write_yaml,
)
from baselines.train_args import TrainArgs, build_parser

EVAL_SEED0 = 1_000_000_007
"""First scene seed of the evaluation episodes (disjoint from training seeds in practice)."""


def train(
    algo: str,
    env_id: str,
    opponent: str = "nominal",
    timesteps: int | None = None,
    seed: int = 0,
    out_dir: str | os.PathLike = "runs",
    config: str | os.PathLike | dict[str, Any] | None = None,
    resume: str | os.PathLike | None = None,
    n_envs: int | None = None,
    progress: bool = True,
    *,
    vec_env: str | None = None,
    command: str | None = None,
) -> Path:
    """Train one baseline and return its run folder (contents: module docstring).

    Args:
        algo: ``"ppo"``, ``"sac"`` (continuous actions) or ``"dqn"`` (discrete).
        env_id: Gymnasium id or short name (``oneshot``, ``receding``, ``discrete``,
            ``oneshot_discrete``).
        opponent: a registered agent name, an opponent-role model ``.zip``, or ``"self"``.
        timesteps: total environment steps (None: the config's ``n_timesteps``); with
            ``resume`` the run continues up to this total.
        seed: seed of the policy, the vectorized environments and the scene pool.
        out_dir: parent folder of the run folder.
        config: hyper-parameter file or mapping (None: ``configs/baselines/<algo>.yml``).
        resume: a checkpoint (``.zip``) to continue from.
        n_envs: environments in parallel (None: the config's ``n_envs``, 2 by default).
        progress: show progress bars.
        vec_env: ``"flat"`` (:class:`baselines.flat_vec_env.FlatVecEnv`: the same
            transitions as ``"dummy"``, faster), ``"dummy"``, ``"subproc"`` or
            ``"pipelined"`` (PPO on one-shot envs only: :mod:`baselines.pipeline`, the envs
            in a worker process a step ahead, the same model as ``"flat"``; a script that
            calls ``train`` must then guard it with ``if __name__ == "__main__":``; with one
            core it trains ``"flat"``, the same model) (None:
            the config's ``vec_env``, ``"flat"`` if it has none; self-play has its own).
        command: the command line to record (None: ``sys.argv``).

    Returns:
        The run folder.

    Raises:
        ValueError: a bad argument or config value (checked before the run folder is made;
            a failure while setting up the run removes the folder), or nothing left to train.
        FileNotFoundError: ``config`` or ``resume`` does not exist.
        KeyboardInterrupt: after saving ``model.zip`` and ``summary.json`` (``"interrupted":
            true``) of the steps learnt so far.
    """
    t_start = time.perf_counter()
    args = TrainArgs.resolve(
        algo,
        env_id,
        opponent,
        timesteps,
        seed,
        out_dir,
        config,
        resume,
        n_envs,
        progress,
        vec_env=vec_env,
        command=command,
    )
    return run(args, t_start)


def run(args: TrainArgs, t_start: float | None = None) -> Path:
    """Train from checked arguments (:meth:`TrainArgs.resolve`); the run folder.

    Args:
        args: the run's arguments.
        t_start: :func:`time.perf_counter` when the run was asked for (None: now); the
            summary's ``total_time_s`` counts from it.
    """
    import torch
    from stable_baselines3.common.utils import set_random_seed

    t_start = time.perf_counter() if t_start is None else t_start
    torch.set_num_threads(args.torch_threads)
    run_dir = make_run_dir(Path(args.out_dir), args.run_name)
    try:
        # ---------------------------------------------------------------- run folder
        _record(args, run_dir)
        set_random_seed(args.seed)

        # ---------------------------------------------------------------- opponent and scenes
        scenes = _scenes(args, run_dir)

        # ---------------------------------------------------------------- vectorized envs
        venv = _train_venv(args, run_dir, scenes)

        # ---------------------------------------------------------------- model
        model = _model(args, venv, run_dir)
        start_steps = int(model.num_timesteps)

        # ---------------------------------------------------------------- evaluation env
        eval_env, callbacks = _evaluation(args, model, venv.num_envs, run_dir, scenes)

        # ---------------------------------------------------------------- learn
        t0 = time.perf_counter()
        interrupted = False
        try:
            model.learn(
                total_timesteps=args.timesteps - start_steps,
                callback=callbacks,
                reset_num_timesteps=not args.resume,
                tb_log_name=args.algo.upper(),
            )
        except KeyboardInterrupt:  # keep what was learnt: model.zip and summary.json
            interrupted = True
        learn_time = time.perf_counter() - t0
        model.save(run_dir / "model.zip")
        if (run_dir / "evaluations.npz").exists():
            from baselines.callbacks import plot_evaluations

            plot_evaluations(run_dir / "evaluations.npz", run_dir / "evaluations.png", _title(args))

        # ---------------------------------------------------------------- summary
        summary = _summary(
            args,
            run_dir,
            model,
            venv,
            scenes,
            start_steps,
            learn_time,
            total_time=time.perf_counter() - t_start,
            interrupted=interrupted,
        )
        write_json(run_dir / "summary.json", summary)
        with contextlib.suppress(Exception) if interrupted else contextlib.nullcontext():
            venv.close()  # (workers of SubprocVecEnv got the interrupt too)
            eval_env.close()
        if interrupted:
            raise KeyboardInterrupt
        return run_dir
    except BaseException:
        if not (run_dir / "model.zip").exists():  # nothing learnt: leave no half-made run folder
            shutil.rmtree(run_dir, ignore_errors=True)
        raise


# --------------------------------------------------------------------------- #
# The steps of a run
# --------------------------------------------------------------------------- #


def _record(args: TrainArgs, run_dir: Path) -> None:
    """``args.yml`` (the arguments, a command to reproduce, the folder it ran in),
    ``config.yml``, ``command.txt`` and the ``monitor/`` folder."""
    record = args.record()
    record["reproduce"] = reproduce_command(record)
    record["cwd"] = os.getcwd()
    write_yaml(run_dir / "args.yml", record)
    write_yaml(run_dir / "config.yml", args.config_record())
    (run_dir / "command.txt").write_text(f"# cwd: {os.getcwd()}\n{args.command}\n")
    (run_dir / "monitor").mkdir()


@dataclass(frozen=True)
class Scenes:
    """The scenes a run trains and evaluates on, and its opponent's pre-solved decisions."""

    train_seeds: list[int] | None
    """The scene pool's seeds (None: every training episode draws a new scene)."""
    eval_seeds: list[int]
    """The evaluation episodes' scene seeds."""
    cache: dict[str, Any] | None
    """The opponent's decisions by scene (:class:`agents.cached.CachedAgent`), or None."""
    precompute_time: float
    """Wall time spent pre-solving them [s]."""


def _scenes(args: TrainArgs, run_dir: Path) -> Scenes:
    """The scene seeds, and the ``gtp`` opponent's one-shot decisions solved once on them
    when they are exact (a scene pool, no time budget); ``opponent_cache.json`` then."""
    from agents.cached import CachedAgent, precompute_actions

    rng = np.random.default_rng(args.seed)
    train_seeds = (
        None
        if args.scene_pool is None
        else [int(s) for s in rng.integers(0, 2**31 - 1, int(args.scene_pool))]
    )
    eval_seeds = list(range(EVAL_SEED0, EVAL_SEED0 + args.n_eval_episodes))
    # gtp, or a mixture's gtp member (baselines.mixture), without a time budget
    member = None if args.selfplay else cached_member(args.opponent, args.opponent_kwargs)
    if member is None or args.mode != "one_shot" or train_seeds is None:
        return Scenes(train_seeds, eval_seeds, None, 0.0)
    name, kwargs = member
    # a table shared by the runs of one output folder: keys are exact (role, scene), so a
    # hit is always the same decision (delete the folder's .cache/ when the solver changes)
    digest = hashlib.sha1(
        json.dumps([args.env_id, args.env_kwargs, kwargs], sort_keys=True).encode()
    ).hexdigest()[:12]
    shared = Path(args.out_dir) / ".cache" / f"{name}_{args.mode}_{digest}.json"
    cache = CachedAgent.load_table(shared) if shared.exists() else {}
    t0 = time.perf_counter()
    new = precompute_actions(
        name,
        args.env_id,
        train_seeds + eval_seeds,
        agent_kwargs=kwargs,
        env_kwargs=args.env_kwargs,
        processes=max(args.n_envs, 1),
        progress=args.progress,
        known=cache,
        save_to=shared,
    )
    precompute_time = time.perf_counter() - t0
    cache.update(new)
    CachedAgent(None, cache).save(run_dir / "opponent_cache.json")
    return Scenes(train_seeds, eval_seeds, cache, precompute_time)


def _opponent_spec(args: TrainArgs) -> dict[str, Any]:
    """The picklable opponent of the training envs (:func:`baselines.envs.make_opponent`)."""
    return {"name": args.opponent, "kwargs": args.opponent_kwargs}


def _train_venv(args: TrainArgs, run_dir: Path, scenes: Scenes):
    """The training VecEnv (self-play: :mod:`baselines.selfplay`'s), timed and seeded."""
    from baselines.wrappers import VecEnvTimer

    if args.selfplay:
        from baselines.selfplay import make_selfplay_venv

        venv = make_selfplay_venv(args.env_id, args.n_envs, args.env_kwargs, args.reward_transform)
    else:
        venv = make_vec_env(
            args.vec_env,
            args.env_id,
            _opponent_spec(args),
            args.env_kwargs,
            args.n_envs,
            monitor_dir=run_dir / "monitor",
            scene_seeds=scenes.train_seeds,
            reward_transform=args.reward_transform,
            cache=scenes.cache,
            pipeline_workers=args.pipeline_workers,
        )
    venv = VecEnvTimer(_with_action_map(args, venv))
    venv.seed(args.seed)
    return venv


def _with_action_map(args: TrainArgs, venv: Any) -> Any:
    """``venv`` playing the policy's actions as residuals (``action_residual``), through a
    no-wait band (``no_wait_band``), or as they are."""
    if args.no_wait_band is not None:
        from baselines.wrappers import NoWaitBandVecEnv

        return NoWaitBandVecEnv(venv, args.no_wait_band)
    if args.action_residual is None:
        return venv
    from agents.residual import ResidualAction
    from baselines.wrappers import ResidualActionVecEnv

    return ResidualActionVecEnv(venv, ResidualAction.from_spec(args.action_residual))


def _algorithm_class(args: TrainArgs) -> type:
    """The stable-baselines3 class of ``args.algo`` (``PipelinedPPO`` for ``pipelined``)."""
    if args.vec_env == "pipelined" and not args.selfplay:
        from baselines.pipeline import PipelinedPPO

        return PipelinedPPO
    import stable_baselines3

    return getattr(stable_baselines3, args.algo.upper())


def _model(args: TrainArgs, venv: Any, run_dir: Path) -> Any:
    """A new model, or the ``resume`` checkpoint (with its replay buffer when saved)."""
    algo_class = _algorithm_class(args)
    tb_dir = str(run_dir / "tb")
    if not args.resume:
        model = algo_class(
            args.policy,
            venv,
            seed=args.seed,
            device="cpu",
            tensorboard_log=tb_dir,
            verbose=0,
            **with_schedules(args.algo_kwargs),
        )
        if args.log_std_init_per_dim is not None:
            _init_log_std(model, args.log_std_init_per_dim)
        if args.action_mean_init_per_dim is not None:
            _init_action_mean(model, args.action_mean_init_per_dim)
        # saved with the model: agents.sb3_agent.SB3Agent plays the residual, and indexes
        # the lattice, as trained
        model.action_residual = args.action_residual
        model.no_wait_band = args.no_wait_band
        model.lattice = args.env_kwargs.get("lattice")
        return model
    model = algo_class.load(args.resume, env=venv, device="cpu", tensorboard_log=tb_dir)
    checkpoint = Path(args.resume)
    buffer = checkpoint.with_name(
        checkpoint.name.replace("rl_model_", "rl_model_replay_buffer_")
    ).with_suffix(".pkl")
    if hasattr(model, "load_replay_buffer") and buffer.exists():
        model.load_replay_buffer(buffer)
    saved = getattr(model, "action_residual", None)
    if saved != args.action_residual:
        raise ValueError(
            f"the checkpoint {args.resume} was trained with action_residual {saved!r}, the "
            f"config asks for {args.action_residual!r}"
        )
    if getattr(model, "no_wait_band", None) != args.no_wait_band:
        raise ValueError(
            f"the checkpoint {args.resume} was trained with no_wait_band "
            f"{getattr(model, 'no_wait_band', None)!r}, the config asks for {args.no_wait_band!r}"
        )
    if getattr(model, "lattice", None) != args.env_kwargs.get("lattice"):
        raise ValueError(
            f"the checkpoint {args.resume} was trained on the lattice "
            f"{getattr(model, 'lattice', None)!r}, the config asks for "
            f"{args.env_kwargs.get('lattice')!r}"
        )
    if args.timesteps <= model.num_timesteps:
        raise ValueError(
            f"--timesteps {args.timesteps} is the total step count and the checkpoint is "
            f"already at {model.num_timesteps}: nothing left to train"
        )
    return model


def _init_action_mean(model: Any, values: Any) -> None:
    """Set a Gaussian policy's initial mean action per dimension (the action head's bias).

    The head's weights start near 0 (SB3's orthogonal init with gain 0.01), so the mean
    action starts at ``values`` in every state. With the default 0 the wait ``tau``
    starts mid-box: every car stops at its line at every decision, and in self-play
    neither ever sees the no-wait face ``tau = 0`` (below -1 the action is clipped onto
    it).
    """
    import torch

    head = getattr(model.policy, "action_net", None)
    if head is None or getattr(head, "bias", None) is None:
        raise ValueError(
            f"action_mean_init_per_dim needs an on-policy Gaussian policy with an action "
            f"head (PPO, A2C); {type(model).__name__} has none"
        )
    v = torch.as_tensor(np.asarray(values, dtype=np.float32))
    if v.shape != head.bias.shape:
        raise ValueError(
            f"action_mean_init_per_dim must have {tuple(head.bias.shape)} values, got "
            f"{tuple(v.shape)}"
        )
    with torch.no_grad():
        head.bias.copy_(v)


def _init_log_std(model: Any, values: Any) -> None:
    """Set a Gaussian policy's initial log standard deviation per action dimension.

    The waypoint dimensions of the left turn are feasible in a narrow band (a
    curvature or lane violation costs ``lambda C`` ~ 1e2-1e3), the speed-plan ones
    almost everywhere: they deserve different exploration noise.
    """
    import torch

    log_std = getattr(model.policy, "log_std", None)
    if log_std is None:
        raise ValueError(
            f"log_std_init_per_dim needs a state-independent Gaussian policy "
            f"(PPO, A2C without gSDE); {type(model).__name__} has none"
        )
    v = torch.as_tensor(np.asarray(values, dtype=np.float32))
    if v.shape != log_std.shape:
        raise ValueError(
            f"log_std_init_per_dim must have {tuple(log_std.shape)} values, got {tuple(v.shape)}"
        )
    with torch.no_grad():
        log_std.copy_(v)


def _title(args: TrainArgs) -> str:
    """The evaluation curve's title."""
    opponent = opponent_key(args.opponent)
    return f"{args.algo.upper()} {env_short(args.env_id)} vs {opponent}, seed {args.seed}"


def _evaluation(
    args: TrainArgs, model: Any, num_envs: int, run_dir: Path, scenes: Scenes
) -> tuple[Any, list]:
    """The evaluation env (fixed scenes, in order) and the callbacks: evaluation with
    ``best_model.zip`` and the curve, checkpoints, progress bar. ``num_envs``: the
    training VecEnv's (the frequencies are in environment steps)."""
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import DummyVecEnv

    from baselines.callbacks import PlotEvaluations, TqdmCallback
    from baselines.envs import EnvFactory
    from baselines.wrappers import VecEnvTimer

    eval_opponent: Any = _opponent_spec(args)
    if args.selfplay:
        from baselines.selfplay import LivePolicy

        eval_opponent = LivePolicy(model)
    eval_fn = EnvFactory(
        env_id=args.env_id,
        opponent=eval_opponent,
        env_kwargs=args.env_kwargs,
        seeds=scenes.eval_seeds,
        cycle=True,
        cache=scenes.cache,
        monitor_file=str(run_dir / "monitor" / "eval"),
        role_indicator=args.selfplay,
    )
    # the same wrapper type as training: no SB3 warning
    eval_env = VecEnvTimer(_with_action_map(args, DummyVecEnv([eval_fn])))
    callbacks = [
        EvalCallback(
            eval_env,
            n_eval_episodes=args.n_eval_episodes,
            eval_freq=max(args.eval_freq // num_envs, 1),
            log_path=str(run_dir),
            best_model_save_path=str(run_dir),
            deterministic=True,
            verbose=0,
            callback_after_eval=PlotEvaluations(run_dir, _title(args)),
        ),
        CheckpointCallback(
            max(args.save_freq // num_envs, 1),
            str(run_dir / "checkpoints"),
            name_prefix="rl_model",
            save_replay_buffer=hasattr(model, "replay_buffer"),
        ),
    ]
    if args.progress:
        callbacks.append(TqdmCallback(desc=args.run_name))
    return eval_env, callbacks


def _summary(
    args: TrainArgs,
    run_dir: Path,
    model: Any,
    venv: Any,
    scenes: Scenes,
    start_steps: int,
    learn_time: float,
    *,
    total_time: float,
    interrupted: bool,
) -> dict[str, Any]:
    """``summary.json``: steps, wall times [s], the env's share of the time, the machine."""
    import torch

    steps = int(model.num_timesteps) - start_steps
    first_reset = venv.first_reset_time or 0.0
    steady = learn_time > first_reset
    return {
        "run_dir": str(run_dir),
        "num_timesteps": int(model.num_timesteps),
        "steps_this_run": steps,
        "learn_time_s": round(learn_time, 2),
        "precompute_time_s": round(scenes.precompute_time, 2),
        "total_time_s": round(total_time, 2),
        "steps_per_s": round(steps / learn_time, 1) if learn_time > 0 else None,
        "env_time_s": round(venv.env_time, 2),
        "env_time_share": round(venv.env_time / learn_time, 4) if learn_time > 0 else None,
        # the first reset loads the compiled kernels (a one-time cost); the steady share
        # leaves it out of both the env time and the wall time
        "env_first_reset_s": round(first_reset, 3),
        "env_time_share_steady": (
            round((venv.env_time - first_reset) / (learn_time - first_reset), 4) if steady else None
        ),
        "n_envs": args.n_envs,
        "vec_env": "selfplay" if args.selfplay else args.vec_env,
        "torch_threads": torch.get_num_threads(),
        "cpu_count": os.cpu_count(),
        "cpu": platform.processor() or platform.machine(),
        "versions": versions(),
        "resumed_from": args.resume,
        "start_timesteps": start_steps,
        "interrupted": interrupted,
    }


# --------------------------------------------------------------------------- #
# Command line
# --------------------------------------------------------------------------- #


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``gtp-udrive train``; prints the run folder."""
    run_dir = train(**vars(build_parser().parse_args(argv)))
    summary = json.loads((run_dir / "summary.json").read_text())
    print(
        f"{run_dir}  ({summary['num_timesteps']} steps, {summary['learn_time_s']} s, "
        f"{summary['steps_per_s']} steps/s, "
        f"env {100 * summary['env_time_share']:.0f}% of the time)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
