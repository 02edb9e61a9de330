"""Train RLlib multi-agent PPO on the GTP-UDrive parallel environment (the scale-out path).

::

    gtp-udrive train --backend rllib --env oneshot --policies independent --seed 0
    gtp-udrive train --backend rllib --env receding --policies shared --timesteps 40000
    gtp-udrive train --backend rllib --env oneshot --ray-address head-node:6379 \\
        --num-env-runners 32

Both agents learn at once, each from its own general-sum reward: ``--policies
independent`` gives each agent its own RLModule (``"ego"``, ``"opponent"``:
independent learners); ``--policies shared`` has one module (``"shared"``) drive both,
with the one-hot role appended to its observation (parameter-sharing self-play, as
:mod:`baselines.selfplay` for SB3). The environment is
:class:`baselines.rllib_env.LeftTurnMultiAgentEnv` (the PettingZoo parallel env, the
learner's reward ``-log(1 + Q)``). Ray runs locally on this machine (env runners on the
free cores (:func:`default_env_runners`), the learner in this process) unless
``--ray-address`` names an existing
cluster, whose nodes then need this package installed (``docs/marl.md``).
Hyper-parameters: ``configs/baselines/rllib_ppo.yml`` (:mod:`baselines.rllib_args`).

The run folder ``<out>/rllib_ppo_<env>_<policies>_seed<seed>[_<k>]`` follows the
stable-baselines3 runs' conventions (:mod:`baselines.run_folder`): ``checkpoint/`` (the
final Algorithm checkpoint; ``agents.RLlibAgent(run folder)`` plays it), ``config.yml``,
``args.yml`` (the arguments and a command to reproduce), ``command.txt``,
``checkpoints/step_<n>/`` (a checkpoint per evaluation), ``progress.csv`` (one row per
iteration: steps, wall time, each module's mean training return),
``evaluations.npz`` / ``evaluations.png`` (the modules playing each other on
``n_eval_episodes`` fixed scenes, raw ``-Q`` per agent) and ``summary.json`` (wall
time, steps per second, the share of the env runners' time spent in the environment,
versions). A failed run leaves no half-made folder; Ctrl-C keeps a checkpoint and the
summary of what was learnt (``"interrupted": true``).

``gtp-udrive train --backend rllib`` is the entry point (one-line errors); ``python -m
baselines.rllib_train`` runs the same :func:`main`.
"""

from __future__ import annotations

import csv
import io
import json
import os
import platform
import shutil
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from baselines.ray_session import ray_session
from baselines.rllib_args import RLlibArgs, build_parser
from baselines.run_folder import make_run_dir, versions, write_json, write_yaml
from gtp_env.io import atomic_path

EVAL_SEED0 = 1_000_000_007
"""First scene seed of the evaluation episodes (the SB3 runs' ``baselines.train.EVAL_SEED0``)."""


def train_rllib(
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
    backend: str = "rllib",
) -> Path:
    """Train one RLlib run and return its run folder (contents: module docstring).

    Args: those of :meth:`baselines.rllib_args.RLlibArgs.resolve`; ``backend`` must be
    ``"rllib"`` (the command line's ``--backend``).

    Raises:
        ValueError: a bad argument or config value (before the run folder is made).
        FileNotFoundError: ``config`` or ``resume`` does not exist.
        KeyboardInterrupt: after saving a checkpoint and ``summary.json`` of the steps
            learnt so far.
    """
    t_start = time.perf_counter()
    if backend != "rllib":
        raise ValueError(f"--backend must be 'rllib' here, got {backend!r}")
    args = RLlibArgs.resolve(
        env_id,
        policies,
        timesteps,
        seed,
        out_dir,
        config,
        resume,
        ray_address,
        num_env_runners,
        num_envs_per_env_runner,
        num_learners,
        progress,
        command=command,
    )
    return run(args, t_start)


def run(args: RLlibArgs, t_start: float | None = None) -> Path:
    """Train from checked arguments (:meth:`RLlibArgs.resolve`); the run folder."""
    import torch

    t_start = time.perf_counter() if t_start is None else t_start
    torch.set_num_threads(args.torch_threads)
    run_dir = make_run_dir(Path(args.out_dir), args.run_name)
    try:
        # ---------------------------------------------------------------- run folder
        _record(args, run_dir)
        with ray_session(args.ray_address) as session:
            # ------------------------------------------------------------ algorithm
            runners = (
                default_env_runners(session["cpus"])
                if args.num_env_runners is None
                else args.num_env_runners
            )
            algo = build_algorithm(args, runners)
            try:
                return _learn(args, algo, run_dir, runners, session, t_start)
            finally:
                algo.stop()
    except BaseException:
        if not (run_dir / "checkpoint").exists():  # nothing learnt: no half-made run folder
            shutil.rmtree(run_dir, ignore_errors=True)
        raise


def default_env_runners(cpus: int) -> int:
    """Remote env runners on the free cores: the session's CPUs minus the driver's when that
    leaves two or more, else 0 (the driver samples). PPO samples, then learns: one runner
    beside the driver runs alone and adds the shipping of its episodes
    (``benchmarks/bench_rl.py --rllib 0,1``: the driver sampling was faster on 2 cores)."""
    return cpus - 1 if cpus >= 3 else 0


def ppo_config(args: RLlibArgs, num_env_runners: int) -> Any:
    """The ``PPOConfig`` of a run: the multi-agent env, its modules and mapping, the runners."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    from baselines.rllib_env import LeftTurnMultiAgentEnv, mapping_fn

    return (
        PPOConfig()
        .environment(LeftTurnMultiAgentEnv, env_config=args.env_config(), clip_actions=True)
        .env_runners(
            num_env_runners=num_env_runners,
            num_envs_per_env_runner=args.num_envs_per_env_runner,
            num_cpus_per_env_runner=1,
        )
        .learners(num_learners=args.num_learners)
        .multi_agent(policies=set(args.module_ids), policy_mapping_fn=mapping_fn(args.policies))
        .rl_module(
            rl_module_spec=MultiRLModuleSpec(
                rl_module_specs={
                    mid: RLModuleSpec(model_config=DefaultModelConfig(**args.model))
                    for mid in args.module_ids
                }
            )
        )
        .training(**args.training)
        .debugging(seed=args.seed, log_level="ERROR")
        .reporting(metrics_num_episodes_for_smoothing=100)
    )


def build_algorithm(args: RLlibArgs, num_env_runners: int) -> Any:
    """The PPO Algorithm: new, with the initial log std per dimension, or restored."""
    algo = ppo_config(args, num_env_runners).build_algo()
    if args.resume:
        algo.restore_from_path(args.resume)
    else:
        if args.log_std_init_per_dim is not None:
            set_log_std(algo, args.module_ids, args.log_std_init_per_dim)
        if args.action_mean_init_per_dim is not None:
            set_action_mean(algo, args.module_ids, args.action_mean_init_per_dim)
    return algo


def _push_weights(algo: Any, weights: dict) -> None:
    """Set the learners' module weights and sync the env runners' to them."""
    algo.learner_group.set_weights(weights)
    algo.env_runner_group.sync_weights(
        from_worker_or_learner_group=algo.learner_group, inference_only=True
    )


def set_action_mean(algo: Any, module_ids: tuple[str, ...], values: list[float]) -> None:
    """Start each module's mean action at ``values`` in every state: the policy head's last
    bias set to them and its weights scaled by 0.01 (as SB3 initializes its action head),
    then the env runners' weights synced. With RLlib's own init the wait ``tau`` starts
    anywhere in its box; ``-1.5`` there starts the cars on the no-wait face ``tau = 0``."""
    weights = algo.learner_group.get_weights()
    for mid in module_ids:
        layers = sorted(  # by layer number: "pi.net.mlp.0", ..., "pi.net.mlp.10"
            (
                k[: -len(".bias")]
                for k in weights[mid]
                if k.startswith("pi.") and k.endswith(".bias")
            ),
            key=lambda name: [int(t) if t.isdigit() else -1 for t in name.split(".")],
        )
        if not layers:
            raise ValueError(f"module {mid!r} has no policy head ({sorted(weights[mid])})")
        last = layers[-1]
        bias = np.asarray(weights[mid][last + ".bias"])
        if bias.shape != (len(values),):
            raise ValueError(
                f"action_mean_init_per_dim has {len(values)} values, module {mid!r}'s "
                f"policy head outputs {bias.shape} (free_log_std: the means alone)"
            )
        weights[mid][last + ".bias"] = np.asarray(values, dtype=bias.dtype)
        weights[mid][last + ".weight"] = np.asarray(weights[mid][last + ".weight"]) * 0.01
    _push_weights(algo, weights)


def set_log_std(algo: Any, module_ids: tuple[str, ...], values: list[float]) -> None:
    """Set each module's free log standard deviation (one per action dimension) on the
    learners, and sync the env runners' weights.

    The waypoint dimensions of the left turn are feasible in a narrow band (a curvature or
    lane violation costs ``lambda C`` ~ 1e2-1e3), the speed-plan ones almost everywhere:
    they deserve different exploration noise (as the SB3 PPO config's).
    """
    weights = algo.learner_group.get_weights()
    for mid in module_ids:
        keys = [k for k in weights[mid] if k.endswith("log_std")]
        if len(keys) != 1:
            raise ValueError(
                f"module {mid!r} has no free log std parameter ({sorted(weights[mid])})"
            )
        old = np.asarray(weights[mid][keys[0]])
        if old.shape != (len(values),):
            raise ValueError(
                f"log_std_init_per_dim has {len(values)} values, module {mid!r} {old.shape}"
            )
        weights[mid][keys[0]] = np.asarray(values, dtype=old.dtype)
    _push_weights(algo, weights)


# --------------------------------------------------------------------------- #
# The steps of a run
# --------------------------------------------------------------------------- #


def _record(args: RLlibArgs, run_dir: Path) -> None:
    """``args.yml`` (arguments, a command to reproduce, the folder), ``config.yml`` and
    ``command.txt``."""
    record = args.record()
    record["reproduce"] = args.reproduce()
    record["cwd"] = os.getcwd()
    write_yaml(run_dir / "args.yml", record)
    write_yaml(run_dir / "config.yml", args.config_record())
    (run_dir / "command.txt").write_text(f"# cwd: {os.getcwd()}\n{args.command}\n")


def _steps(result: Mapping[str, Any]) -> int:
    """Environment steps sampled so far (lifetime), from an iteration's result."""
    from ray.rllib.utils.metrics import ENV_RUNNER_RESULTS, NUM_ENV_STEPS_SAMPLED_LIFETIME

    return int(result.get(ENV_RUNNER_RESULTS, {}).get(NUM_ENV_STEPS_SAMPLED_LIFETIME, 0))


def _returns(result: Mapping[str, Any]) -> dict[str, float]:
    """Each module's mean training episode return of an iteration (NaN before the first)."""
    by_module = result.get("env_runners", {}).get("module_episode_returns_mean", {}) or {}
    return {str(k): float(v) for k, v in by_module.items()}


def _learn(
    args: RLlibArgs, algo: Any, run_dir: Path, runners: int, session: dict, t_start: float
) -> Path:
    """Iterate until ``args.timesteps``, evaluating (and checkpointing) every ``eval_freq``
    steps; the final checkpoint, the curve and the summary."""
    from tqdm.auto import tqdm

    rows: list[dict[str, Any]] = []
    evals: dict[str, list] = {"timesteps": [], "ego": [], "opponent": [], "collision": []}
    start = _restored_steps(algo) if args.resume else 0
    bar = tqdm(total=args.timesteps, desc=args.run_name, unit="step", disable=not args.progress)
    t0 = time.perf_counter()
    steps, next_eval, interrupted = start, args.eval_freq, False
    try:
        while steps < args.timesteps:
            result = algo.train()
            new = _steps(result)
            bar.update(new - steps)
            steps = new
            returns = _returns(result)
            bar.set_postfix({m: f"{r:.2f}" for m, r in returns.items()}, refresh=False)
            rows.append(
                {
                    "iteration": int(result.get("training_iteration", len(rows) + 1)),
                    "timesteps": steps,
                    "time_s": round(time.perf_counter() - t0, 3),
                    **{f"return_mean_{m}": returns.get(m, float("nan")) for m in args.module_ids},
                }
            )
            if args.n_eval_episodes and (steps >= next_eval or steps >= args.timesteps):
                ckpt = run_dir / "checkpoints" / f"step_{steps}"
                algo.save_to_path(str(ckpt.resolve()))
                _evaluate_into(evals, ckpt, args, steps)
                _write_evaluations(run_dir, evals, args)
                next_eval = (steps // args.eval_freq + 1) * args.eval_freq
    except KeyboardInterrupt:  # keep what was learnt: a checkpoint and summary.json
        interrupted = True
    learn_time = time.perf_counter() - t0
    bar.close()
    algo.save_to_path(str((run_dir / "checkpoint").resolve()))
    _write_progress(run_dir, rows)
    env_time = _env_time(algo, runners)
    summary = {
        "run_dir": str(run_dir),
        "backend": "rllib",
        "num_timesteps": steps,
        "steps_this_run": steps - start,
        "iterations": len(rows),
        # the wall time of the iterations, evaluations included (as the SB3 runs' learn time)
        "learn_time_s": round(learn_time, 2),
        "total_time_s": round(time.perf_counter() - t_start, 2),
        "steps_per_s": round((steps - start) / learn_time, 1) if learn_time > 0 else None,
        # each sampling runner's time in the environment, over the wall time of learning
        "env_time_s": round(env_time, 2),
        "env_time_share": round(env_time / max(runners, 1) / learn_time, 4)
        if learn_time > 0
        else None,
        "return_mean": rows[-1] if rows else None,
        "modules": list(args.module_ids),
        "ray_address": session["address"],
        "ray_cpus": session["cpus"],
        "num_env_runners": runners,
        "num_envs_per_env_runner": args.num_envs_per_env_runner,
        "num_learners": args.num_learners,
        "torch_threads": args.torch_threads,
        "cpu_count": os.cpu_count(),
        "cpu": platform.processor() or platform.machine(),
        "versions": {**versions(), "ray": _version("ray")},
        "resumed_from": args.resume,
        "interrupted": interrupted,
    }
    write_json(run_dir / "summary.json", summary)
    if interrupted:
        raise KeyboardInterrupt
    return run_dir


def _restored_steps(algo: Any) -> int:
    """Environment steps a restored Algorithm had sampled (its lifetime count)."""
    from ray.rllib.utils.metrics import ENV_RUNNER_RESULTS, NUM_ENV_STEPS_SAMPLED_LIFETIME

    return int(algo.metrics.peek((ENV_RUNNER_RESULTS, NUM_ENV_STEPS_SAMPLED_LIFETIME), default=0))


def _version(dist: str) -> str:
    from importlib import metadata

    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def _env_time(algo: Any, runners: int) -> float:
    """Wall time spent inside the environments of the sampling env runners [s]."""

    def env_time(runner: Any) -> float:
        env = getattr(runner, "env", None)
        envs = getattr(env, "envs", None) or []
        return float(sum(getattr(e.unwrapped, "env_time", 0.0) for e in envs))

    times = algo.env_runner_group.foreach_env_runner(env_time, local_env_runner=runners == 0)
    return float(sum(times))


# --------------------------------------------------------------------------- #
# Evaluation
# --------------------------------------------------------------------------- #


def evaluate_checkpoint(
    checkpoint: str | os.PathLike,
    env_id: str,
    env_kwargs: Mapping[str, Any],
    seeds: list[int],
) -> dict[str, np.ndarray]:
    """The checkpoint's modules playing each other (deterministic) on fixed scenes.

    Returns:
        ``{"ego", "opponent"}``: each agent's episode reward ``-Q`` (raw), and
        ``"collision"`` (1.0 where the episode ended in a collision), each ``(len(seeds),)``.
    """
    import gtp_env
    from agents.rllib_agent import RLlibAgent
    from baselines.envs import env_action_type, env_mode

    agent = RLlibAgent(checkpoint)
    env = gtp_env.parallel_env(
        mode=env_mode(env_id), action_type=env_action_type(env_id), **dict(env_kwargs)
    )
    out = {"ego": [], "opponent": [], "collision": []}
    for s in seeds:
        obs, infos = env.reset(seed=int(s))
        agent.reset(seed=int(s))
        total = {"ego": 0.0, "opponent": 0.0}
        while env.agents:
            actions = {a: agent.act(obs[a], infos[a]) for a in env.agents}
            obs, rewards, _, _, infos = env.step(actions)
            for a, r in rewards.items():
                total[a] += float(r)
        out["ego"].append(total["ego"])
        out["opponent"].append(total["opponent"])
        out["collision"].append(float(infos["ego"].get("outcome") == "collision"))
    env.close()
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def _evaluate_into(evals: dict[str, list], ckpt: Path, args: RLlibArgs, steps: int) -> None:
    seeds = list(range(EVAL_SEED0, EVAL_SEED0 + args.n_eval_episodes))
    res = evaluate_checkpoint(ckpt, args.env_id, args.env_kwargs, seeds)
    evals["timesteps"].append(steps)
    for key in ("ego", "opponent", "collision"):
        evals[key].append(res[key])


def _write_evaluations(run_dir: Path, evals: Mapping[str, list], args: RLlibArgs) -> None:
    """``evaluations.npz`` (``timesteps``, ``results_ego``, ``results_opponent``,
    ``collision``: one row per evaluation) and ``evaluations.png``."""
    arrays = {
        "timesteps": np.asarray(evals["timesteps"], dtype=np.int64),
        "results_ego": np.asarray(evals["ego"]),
        "results_opponent": np.asarray(evals["opponent"]),
        "collision": np.asarray(evals["collision"]),
    }
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    with atomic_path(run_dir / "evaluations.npz") as tmp:
        Path(tmp).write_bytes(buf.getvalue())
    plot_evaluations(arrays, run_dir / "evaluations.png", args.run_name)


def plot_evaluations(arrays: Mapping[str, np.ndarray], png: Path, title: str) -> None:
    """Each agent's mean and median evaluation reward (-Q) against steps, symlog axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    steps = arrays["timesteps"]
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    low = 0.0
    for agent, color in (("ego", "C0"), ("opponent", "C1")):
        res = arrays[f"results_{agent}"]
        low = min(low, float(res.min()))
        ax.plot(steps, res.mean(axis=1), marker="o", color=color, label=f"{agent} mean")
        ax.plot(steps, np.median(res, axis=1), ls="--", color=color, label=f"{agent} median")
    if low < -1.0:  # penalties (lambda C ~ 1e2-1e3) need a log axis
        ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode reward -Q" + (" (symlog)" if low < -1.0 else ""))
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(png) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)


def _write_progress(run_dir: Path, rows: list[dict[str, Any]]) -> None:
    """``progress.csv``: one row per training iteration."""
    if not rows:
        return
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    with atomic_path(run_dir / "progress.csv") as tmp:
        Path(tmp).write_text(buf.getvalue())


# --------------------------------------------------------------------------- #
# Command line
# --------------------------------------------------------------------------- #


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``gtp-udrive train --backend rllib``; prints the run folder."""
    run_dir = train_rllib(**vars(build_parser().parse_args(argv)))
    summary = json.loads((run_dir / "summary.json").read_text())
    share = summary["env_time_share"]
    print(
        f"{run_dir}  ({summary['num_timesteps']} steps, {summary['learn_time_s']} s, "
        f"{summary['steps_per_s']} steps/s, env {100 * (share or 0):.0f}% of a runner's time)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
