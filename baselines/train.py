"""Train a stable-baselines3 baseline (PPO, SAC, DQN) on a GTP-UDrive environment.

::

    gtp-udrive train --algo ppo --env oneshot --opponent nominal --seed 0 --out runs
    python -m baselines.train --algo sac --env receding --opponent gtp --timesteps 6000
    python -m baselines.train --algo dqn --env discrete --opponent gap_acceptance
    python -m baselines.train --algo ppo --env oneshot --opponent self     # self-play
    python -m baselines.train --algo ppo --env oneshot --resume runs/ppo_oneshot_vs_nominal_seed0/checkpoints/rl_model_10000_steps.zip

The ego learns against a fixed opponent (``nominal``, ``gap_acceptance``,
``cautious``, ``aggressive``, ``gtp``, ``random``, or an opponent-role model
``.zip``); ``--opponent self`` trains both agents with one shared policy
(:mod:`baselines.selfplay`). Hyper-parameters come from
``configs/baselines/<algo>.yml`` (rl-baselines3-zoo layout: keyed by env id,
with a ``default:``; see :func:`baselines.common.load_hyperparams`).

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
learner, and give the model ``flat`` gives, bit for bit, about a third faster.

``--resume CHECKPOINT.zip`` loads the model (and its replay buffer, for SAC and
DQN, when saved next to it) and continues the step count
(``reset_num_timesteps=False``) up to ``--timesteps`` in total, in a new run folder.

Opponent ``gtp`` (an equilibrium solve per decision, about 45 ms): in one-shot mode
with ``scene_pool: N`` in the config, training starts from N fixed scenes whose
GTP decisions are solved once, on both cores, before training
(:func:`baselines.common.precompute_actions`); exact, since the one-shot
decision depends on the scene alone. In receding mode the config gives the
solver a small per-decision budget (``opponent_kwargs: {budget_ms: ...}``).
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import inspect
import json
import os
import platform
import shlex
import shutil
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ALGOS = ("ppo", "sac", "dqn")
"""The algorithms with a config in ``configs/baselines/`` (and smoke-tested)."""
ACTION_TYPES = {"ppo": ("continuous", "discrete"), "sac": ("continuous",), "dqn": ("discrete",)}
"""The action types each algorithm supports (stable-baselines3)."""
EVAL_SEED0 = 1_000_000_007
"""First scene seed of the evaluation episodes (disjoint from training seeds in practice)."""


# --------------------------------------------------------------------------- #
# Environments
# --------------------------------------------------------------------------- #


VEC_ENVS = ("flat", "dummy", "subproc", "pipelined")
"""The vectorized-env classes of ``train(vec_env=...)`` (``pipelined``: PPO on one-shot envs)."""


def _make_base_env(
    env_id: str, opponent: Any, env_kwargs: Mapping[str, Any], cache: Mapping[str, Any] | None
):
    """The unwrapped single-agent environment against ``opponent`` (a spec dict or an agent)."""
    import gtp_env
    from baselines.common import CachedAgent, make_opponent
    from gtp_env.envs.single import UnprotectedLeftTurnEnv

    opp = (
        make_opponent(opponent["name"], opponent.get("kwargs"))
        if isinstance(opponent, dict)
        else opponent
    )
    kwargs = dict(env_kwargs)
    # a discrete policy (a DQN model) answers with a lattice index
    kwargs.setdefault("opponent_action_type", getattr(opp, "action_type", "continuous"))
    if cache is not None and not isinstance(opp, str):
        opp = CachedAgent(opp, cache)
    # the class itself rather than gymnasium.make: make deep-copies its kwargs into the spec,
    # which a live policy object (self-play evaluation) cannot be
    return UnprotectedLeftTurnEnv(**gtp_env.ENV_IDS[env_id], opponent=opp, **kwargs)


def _make_single_env(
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
    """One single-agent environment: make -> ScenePool -> Monitor (raw -Q) -> LogPayoff."""
    import gymnasium

    from baselines.common import (
        LogPayoff,
        PeriodicFlushMonitor,
        RoleIndicator,
        ScenePool,
        uses_log1p,
    )

    env = _make_base_env(env_id, opponent, env_kwargs, cache)
    env = gymnasium.wrappers.OrderEnforcing(env)
    if seeds is not None:
        env = ScenePool(env, seeds, cycle=cycle)
    env = PeriodicFlushMonitor(env, monitor_file)
    if uses_log1p(reward_transform):
        env = LogPayoff(env)
    if role_indicator:
        env = RoleIndicator(env, "ego")
    return env


class _FlatVecEnvFactory:
    """A picklable factory of the training :class:`~baselines.flat_vec_env.FlatVecEnv`; with
    ``prepared``, one-shot envs with twins that prepare episodes ahead (the worker of
    :class:`baselines.pipeline.PipelinedVecEnv`). One env per Monitor file."""

    def __init__(self, *, env_id: str, opponent: Any, env_kwargs: Mapping[str, Any],
                 cache: Mapping[str, Any] | None, scene_seeds: list[int] | None,
                 reward_transform: str | None, monitor_files: list[str],
                 prepared: bool = False) -> None:  # fmt: skip
        self.kwargs = dict(locals())
        del self.kwargs["self"]

    def __call__(self):
        from baselines.flat_vec_env import FlatVecEnv

        k = self.kwargs

        def envs() -> list:
            return [_make_base_env(k["env_id"], k["opponent"], k["env_kwargs"], k["cache"])
                    for _ in k["monitor_files"]]  # fmt: skip

        return FlatVecEnv(envs(), scene_seeds=k["scene_seeds"],
                          reward_transform=k["reward_transform"], monitor_files=k["monitor_files"],
                          preparers=envs() if k["prepared"] else None)  # fmt: skip


class _EnvFactory:
    """A picklable env factory for (Dummy|Subproc)VecEnv."""

    def __init__(self, **kwargs: Any) -> None:
        self.kwargs = kwargs

    def __call__(self):
        return _make_single_env(**self.kwargs)


# --------------------------------------------------------------------------- #
# Callbacks
# --------------------------------------------------------------------------- #


def plot_evaluations(
    npz_path: str | os.PathLike, png_path: str | os.PathLike, title: str = ""
) -> None:
    """The evaluation curve: mean and median episode reward (-Q) against steps, symlog axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gtp_env.io import atomic_path

    data = np.load(npz_path)
    steps, results = data["timesteps"], data["results"]
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    mean, lo, hi = results.mean(axis=1), results.min(axis=1), results.max(axis=1)
    ax.fill_between(steps, lo, hi, alpha=0.2, label="min-max over eval episodes")
    ax.plot(steps, mean, marker="o", label="mean")
    ax.plot(steps, np.median(results, axis=1), marker=".", ls="--", label="median")
    symlog = bool(results.min() < -1.0)  # penalties (lambda C ~ 1e2-1e3) need a log axis
    if symlog:
        ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode reward -Q" + (" (symlog)" if symlog else ""))
    ax.set_title(title or "evaluation")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(png_path) as tmp:
        fig.savefig(tmp)
    plt.close(fig)


def _plot_callback(run_dir: Path, title: str):
    from stable_baselines3.common.callbacks import BaseCallback

    class PlotEvaluations(BaseCallback):
        """After each evaluation: redraw ``evaluations.png`` from ``evaluations.npz``."""

        def _on_step(self) -> bool:
            npz = run_dir / "evaluations.npz"
            if npz.exists():
                plot_evaluations(npz, run_dir / "evaluations.png", title)
            return True

    return PlotEvaluations()


# --------------------------------------------------------------------------- #
# Run folder
# --------------------------------------------------------------------------- #


def _run_dir(out_dir: Path, name: str) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path, k = out_dir / name, 1
    while path.exists():
        path, k = out_dir / f"{name}_{k}", k + 1
    path.mkdir(parents=True)
    return path


def _write_yaml(path: Path, data: Mapping[str, Any]) -> None:
    from gtp_env.io import atomic_path

    with atomic_path(path) as tmp:
        Path(tmp).write_text(yaml.safe_dump(_plain(data), sort_keys=False))


def _plain(x: Any) -> Any:
    """YAML/JSON-safe copy (paths as strings, tuples as lists, numpy scalars as Python)."""
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, Path):
        return str(x)
    if isinstance(x, np.generic):
        return x.item()
    return x


def reproduce_command(args: Mapping[str, Any]) -> str:
    """A ``gtp-udrive train`` command that reruns a run with these arguments."""
    cmd = ["gtp-udrive", "train", "--algo", args["algo"], "--env", args["env_id"],
           "--opponent", args["opponent"], "--timesteps", str(args["timesteps"]),
           "--seed", str(args["seed"]), "--out", str(args["out_dir"]),
           "--n-envs", str(args["n_envs"])]  # fmt: skip
    if args.get("config"):
        cmd += ["--config", str(args["config"])]
    if args.get("resume"):
        cmd += ["--resume", str(args["resume"])]
    if args.get("vec_env"):
        cmd += ["--vec-env", str(args["vec_env"])]
    return shlex.join(cmd)


def _versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for dist in ("stable_baselines3", "torch", "gymnasium", "pettingzoo", "numpy", "gtp-udrive"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


# --------------------------------------------------------------------------- #
# Training
# --------------------------------------------------------------------------- #


def train(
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
    import stable_baselines3
    import torch
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from baselines.common import (
        CachedAgent,
        TqdmCallback,
        VecEnvTimer,
        env_mode,
        env_short,
        load_hyperparams,
        make_opponent,
        opponent_key,
        precompute_actions,
        resolve_env_id,
        split_hyperparams,
        uses_log1p,
    )

    t_start = time.perf_counter()
    # ---------------------------------------------------------------- arguments, config
    algo = str(algo).lower()
    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}; expected one of {list(ALGOS)}")
    env_id = resolve_env_id(env_id)
    opp_name = str(opponent)
    selfplay = opp_name == "self"
    if config is not None and not isinstance(config, Mapping) and not Path(config).is_file():
        raise FileNotFoundError(
            f"--config {config}: no such file (a YAML file of hyper-parameters)"
        )
    hp = load_hyperparams(algo, env_id, opp_name, config)
    train_hp, algo_kwargs = split_hyperparams(hp)
    timesteps = _count(
        "--timesteps (n_timesteps)",
        timesteps if timesteps is not None else train_hp.get("n_timesteps", 10_000),
    )
    seed = _count("--seed", seed, low=0, high=2**32 - 1)
    n_envs = _count(
        "--n-envs (n_envs)", n_envs if n_envs is not None else train_hp.get("n_envs", 2)
    )
    vec_env = vec_env or train_hp.get("vec_env", "flat")
    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec_env must be one of {list(VEC_ENVS)}, got {vec_env!r}")
    reward_transform = train_hp.get("reward_transform")
    uses_log1p(reward_transform)  # ValueError for an unknown transform
    env_kwargs = _mapping("env_kwargs", train_hp.get("env_kwargs"))
    opp_kwargs = _mapping("opponent_kwargs", train_hp.get("opponent_kwargs"))
    pool_size = train_hp.get("scene_pool")
    if pool_size is not None:
        pool_size = _count("scene_pool", pool_size)
    n_eval = _count("n_eval_episodes", train_hp.get("n_eval_episodes", 20))
    eval_freq = _count("eval_freq", train_hp.get("eval_freq", max(timesteps // 10, 1)))
    save_freq = _count("save_freq", train_hp.get("save_freq", max(timesteps // 5, 1)))
    torch_threads = _count("torch_threads", train_hp.get("torch_threads", 1))
    pipeline_workers = _count("pipeline_workers", train_hp.get("pipeline_workers", 1))
    mode = env_mode(env_id)
    cls = getattr(stable_baselines3, algo.upper())
    _check_algo(algo, cls, env_id, algo_kwargs, train_hp.get("policy", "MlpPolicy"))
    if vec_env == "pipelined" and not selfplay:
        if algo != "ppo" or mode != "one_shot":
            raise ValueError(
                f"vec_env 'pipelined' is for PPO on one-shot envs (every step ends its episode), "
                f"not {algo} on {env_id}; use 'flat'"
            )
        if (os.cpu_count() or 1) < 2:
            vec_env = "flat"  # no second core to run the worker on: the same model in-process
        else:
            from baselines.pipeline import PipelinedPPO

            cls = PipelinedPPO
    if resume:
        _check_resume(resume, algo)
    if not selfplay:
        make_opponent(opp_name, opp_kwargs)  # a bad name, model path or kwargs fail here
    from gtp_env.checks import check_out_dir

    check_out_dir(out_dir)
    torch.set_num_threads(torch_threads)

    name = f"{algo}_{env_short(env_id)}_vs_{opponent_key(opp_name)}_seed{seed}"
    run_dir = _run_dir(Path(out_dir), name)
    try:
        args = {"algo": algo, "env_id": env_id, "opponent": opp_name, "timesteps": timesteps,
                "seed": int(seed), "out_dir": str(out_dir), "config": None if isinstance(config, Mapping)
                else (str(config) if config else None), "resume": str(resume) if resume else None,
                "n_envs": n_envs, "vec_env": vec_env, "progress": bool(progress)}  # fmt: skip
        args["reproduce"] = reproduce_command(args)
        args["cwd"] = os.getcwd()
        _write_yaml(run_dir / "args.yml", args)
        _write_yaml(run_dir / "config.yml", {env_id: {**hp, "n_timesteps": timesteps, "n_envs": n_envs,
                                                      "vec_env": vec_env}})  # fmt: skip
        command = command or shlex.join([sys.executable, *sys.argv])
        (run_dir / "command.txt").write_text(f"# cwd: {os.getcwd()}\n{command}\n")
        (run_dir / "monitor").mkdir()
        set_random_seed(seed)

        # ---------------------------------------------------------------- opponent and scenes
        rng = np.random.default_rng(seed)
        train_seeds = (
            None
            if pool_size is None
            else [int(s) for s in rng.integers(0, 2**31 - 1, int(pool_size))]
        )
        eval_seeds = list(range(EVAL_SEED0, EVAL_SEED0 + n_eval))
        cache = None
        opponent_spec: dict[str, Any] = {"name": opp_name, "kwargs": opp_kwargs}
        cacheable = (not selfplay and mode == "one_shot" and opp_name == "gtp"
                     and opp_kwargs.get("budget_ms") is None and train_seeds is not None)  # fmt: skip
        if cacheable:
            # a table shared by the runs of one output folder: keys are exact (role, scene), so a
            # hit is always the same decision (delete the folder's .cache/ when the solver changes)
            digest = hashlib.sha1(json.dumps([env_id, env_kwargs, opp_kwargs], sort_keys=True)
                                  .encode()).hexdigest()[:12]  # fmt: skip
            shared = Path(out_dir) / ".cache" / f"{opp_name}_{mode}_{digest}.json"
            cache = CachedAgent.load_table(shared) if shared.exists() else {}
            t0 = time.perf_counter()
            new = precompute_actions(opp_name, env_id, train_seeds + eval_seeds, agent_kwargs=opp_kwargs,
                                     env_kwargs=env_kwargs, processes=max(n_envs, 1),
                                     progress=progress, known=cache, save_to=shared)  # fmt: skip
            precompute_time = time.perf_counter() - t0
            cache.update(new)
            CachedAgent(None, cache).save(run_dir / "opponent_cache.json")
        else:
            precompute_time = 0.0

        # ---------------------------------------------------------------- vectorized envs
        if selfplay:
            from baselines.selfplay import make_selfplay_venv

            venv = make_selfplay_venv(env_id, n_envs, env_kwargs, reward_transform)
        elif vec_env in ("flat", "pipelined"):
            monitor_files = [str(run_dir / "monitor" / str(i)) for i in range(n_envs)]

            def flat_factory(envs: list[int]) -> _FlatVecEnvFactory:
                return _FlatVecEnvFactory(
                    env_id=env_id, opponent=opponent_spec, env_kwargs=env_kwargs,
                    cache=cache, scene_seeds=train_seeds,
                    reward_transform=reward_transform,
                    monitor_files=[monitor_files[i] for i in envs],
                    prepared=vec_env == "pipelined",
                )  # fmt: skip

            if vec_env == "flat":
                venv = flat_factory(list(range(n_envs)))()
            else:
                from baselines.pipeline import PipelinedVecEnv

                slices = np.array_split(np.arange(n_envs), min(pipeline_workers, n_envs))
                venv = PipelinedVecEnv([flat_factory(s.tolist()) for s in slices])
        else:
            fns = [
                _EnvFactory(
                    env_id=env_id,
                    opponent=opponent_spec,
                    env_kwargs=env_kwargs,
                    seeds=train_seeds,
                    reward_transform=reward_transform,
                    monitor_file=str(run_dir / "monitor" / str(i)),
                    cache=cache,
                )  # fmt: skip
                for i in range(n_envs)
            ]
            venv = SubprocVecEnv(fns) if vec_env == "subproc" and n_envs > 1 else DummyVecEnv(fns)
        venv = VecEnvTimer(venv)
        venv.seed(seed)

        # ---------------------------------------------------------------- model
        tb_dir = str(run_dir / "tb")
        if resume:
            model = cls.load(resume, env=venv, device="cpu", tensorboard_log=tb_dir)
            buf = (
                Path(resume)
                .with_name(Path(resume).name.replace("rl_model_", "rl_model_replay_buffer_"))
                .with_suffix(".pkl")
            )
            if hasattr(model, "load_replay_buffer") and buf.exists():
                model.load_replay_buffer(buf)
            if timesteps <= model.num_timesteps:
                raise ValueError(
                    f"--timesteps {timesteps} is the total step count and the checkpoint is already "
                    f"at {model.num_timesteps}: nothing left to train"
                )
        else:
            policy = train_hp.get("policy", "MlpPolicy")
            model = cls(policy, venv, seed=seed, device="cpu", tensorboard_log=tb_dir, verbose=0,
                        **algo_kwargs)  # fmt: skip
            if train_hp.get("log_std_init_per_dim") is not None:
                _init_log_std(model, train_hp["log_std_init_per_dim"])
        start_steps = int(model.num_timesteps)

        # ---------------------------------------------------------------- evaluation env
        eval_opponent: Any = opponent_spec
        if selfplay:
            from baselines.selfplay import LivePolicy

            eval_opponent = LivePolicy(model)
        eval_fn = _EnvFactory(env_id=env_id, opponent=eval_opponent, env_kwargs=env_kwargs,
                              seeds=eval_seeds, cycle=True, cache=cache,
                              monitor_file=str(run_dir / "monitor" / "eval"),
                              role_indicator=selfplay)  # fmt: skip
        # the same wrapper type as training: no SB3 warning
        eval_env = VecEnvTimer(DummyVecEnv([eval_fn]))
        title = f"{algo.upper()} {env_short(env_id)} vs {opponent_key(opp_name)}, seed {seed}"
        callbacks = [
            EvalCallback(eval_env, n_eval_episodes=n_eval, eval_freq=max(eval_freq // venv.num_envs, 1),
                         log_path=str(run_dir), best_model_save_path=str(run_dir), deterministic=True,
                         verbose=0, callback_after_eval=_plot_callback(run_dir, title)),
            CheckpointCallback(max(save_freq // venv.num_envs, 1), str(run_dir / "checkpoints"),
                               name_prefix="rl_model",
                               save_replay_buffer=hasattr(model, "replay_buffer")),
        ]  # fmt: skip
        if progress:
            callbacks.append(TqdmCallback(desc=name))

        # ---------------------------------------------------------------- learn
        t0 = time.perf_counter()
        interrupted = False
        try:
            model.learn(total_timesteps=timesteps - start_steps, callback=callbacks,
                        reset_num_timesteps=not resume, tb_log_name=algo.upper())  # fmt: skip
        except KeyboardInterrupt:  # keep what was learnt: model.zip and summary.json
            interrupted = True
        learn_time = time.perf_counter() - t0
        model.save(run_dir / "model.zip")
        if (run_dir / "evaluations.npz").exists():
            plot_evaluations(run_dir / "evaluations.npz", run_dir / "evaluations.png", title)

        # ---------------------------------------------------------------- summary
        steps = int(model.num_timesteps) - start_steps
        first_reset = venv.first_reset_time or 0.0
        summary = {
            "run_dir": str(run_dir), "num_timesteps": int(model.num_timesteps), "steps_this_run": steps,
            "learn_time_s": round(learn_time, 2), "precompute_time_s": round(precompute_time, 2),
            "total_time_s": round(time.perf_counter() - t_start, 2),
            "steps_per_s": round(steps / learn_time, 1) if learn_time > 0 else None,
            "env_time_s": round(venv.env_time, 2),
            "env_time_share": round(venv.env_time / learn_time, 4) if learn_time > 0 else None,
            # the first reset loads the compiled kernels (a one-time cost); the steady share
            # leaves it out of both the env time and the wall time
            "env_first_reset_s": round(first_reset, 3),
            "env_time_share_steady": (round((venv.env_time - first_reset) / (learn_time - first_reset), 4)
                                      if learn_time > first_reset else None),
            "n_envs": n_envs, "vec_env": "selfplay" if selfplay else vec_env,
            "torch_threads": torch.get_num_threads(), "cpu_count": os.cpu_count(),
            "cpu": platform.processor() or platform.machine(), "versions": _versions(),
            "resumed_from": str(resume) if resume else None, "start_timesteps": start_steps,
            "interrupted": interrupted,
        }  # fmt: skip
        _write_json(run_dir / "summary.json", summary)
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


def _count(name: str, value: Any, low: int = 1, high: int | None = None) -> int:
    """:func:`gtp_env.checks.check_int`, also taking an integral float (YAML reads
    ``3.0e4`` as a float)."""
    from gtp_env.checks import check_int

    if isinstance(value, float) and value.is_integer():
        value = int(value)
    return check_int(name, value, low, high)


def _mapping(name: str, value: Any) -> dict[str, Any]:
    """A config entry that must be a mapping (None: empty)."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} must be a mapping of keyword arguments, got {value!r}")
    return dict(value)


def _check_algo(algo: str, cls: type, env_id: str, algo_kwargs: Mapping[str, Any],
                policy: Any) -> None:  # fmt: skip
    """The algorithm fits the env's actions, and every other config key is one of its
    keyword arguments (a typo would otherwise reach stable-baselines3 as a TypeError)."""
    from baselines.common import TRAIN_KEYS, env_action_type

    kind = env_action_type(env_id)
    if kind not in ACTION_TYPES[algo]:
        fits = [a for a, kinds in ACTION_TYPES.items() if kind in kinds]
        raise ValueError(
            f"{algo} does not support the {kind} actions of {env_id}; use one of {fits}"
        )
    params = inspect.signature(cls.__init__).parameters
    unknown = sorted(set(algo_kwargs) - set(params) - {"self"})
    if unknown:
        raise ValueError(
            f"unknown config key(s) {unknown} for {algo}: neither training keys "
            f"{list(TRAIN_KEYS)} nor arguments of stable_baselines3.{cls.__name__}"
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


def _init_log_std(model: Any, values: Any) -> None:
    """Set a Gaussian policy's initial log standard deviation per action dimension.

    The waypoint dimensions of the left turn are feasible in a narrow band (a
    curvature or lane violation costs ``lambda C`` ~ 1e2-1e3), the speed-plan ones
    almost everywhere: they deserve different exploration noise.
    """
    import torch

    log_std = getattr(model.policy, "log_std", None)
    if log_std is None:
        raise ValueError(f"log_std_init_per_dim needs a state-independent Gaussian policy "
                         f"(PPO, A2C without gSDE); {type(model).__name__} has none")  # fmt: skip
    v = torch.as_tensor(np.asarray(values, dtype=np.float32))
    if v.shape != log_std.shape:
        raise ValueError(
            f"log_std_init_per_dim must have {tuple(log_std.shape)} values, got {tuple(v.shape)}"
        )
    with torch.no_grad():
        log_std.copy_(v)


def _write_json(path: Path, data: Mapping[str, Any]) -> None:
    from gtp_env.io import atomic_path

    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(_plain(data), indent=2) + "\n")


# --------------------------------------------------------------------------- #
# Command line
# --------------------------------------------------------------------------- #


def build_parser(prog: str = "gtp-udrive train") -> argparse.ArgumentParser:
    """The arguments of ``gtp-udrive train`` (= ``python -m baselines.train``)."""
    p = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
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
        help="nominal, gap_acceptance, cautious, aggressive, gtp, random, "
        "an opponent-role model .zip, or 'self' (self-play)",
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
    return p  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``gtp-udrive train`` and ``python -m baselines.train``; prints the run folder."""
    args = build_parser().parse_args(argv)
    run_dir = train(args.algo, args.env_id, args.opponent, args.timesteps, args.seed, args.out_dir,
                    config=args.config, resume=args.resume, n_envs=args.n_envs,
                    progress=args.progress, vec_env=args.vec_env)  # fmt: skip
    summary = json.loads((run_dir / "summary.json").read_text())
    print(f"{run_dir}  ({summary['num_timesteps']} steps, {summary['learn_time_s']} s, "
          f"{summary['steps_per_s']} steps/s, env {100 * summary['env_time_share']:.0f}% of the time)")  # fmt: skip
    return 0


if __name__ == "__main__":
    from gtp_udrive.cli import run_cli  # one-line errors, as gtp-udrive

    sys.exit(run_cli("python -m baselines.train", main, sys.argv[1:]))
