"""Benchmark: PPO training throughput on the GTP-UDrive envs, and the share of time in the env.

For each environment (one-shot, receding; opponent ``nominal``) and each
vectorized-env class (``flat``: :class:`baselines.flat_vec_env.FlatVecEnv`, the
receding default; ``DummyVecEnv``; ``SubprocVecEnv``; ``pipelined``:
:class:`baselines.pipeline.PipelinedVecEnv` with ``PipelinedPPO``, the one-shot
default, one-shot only; 2 envs), trains PPO
with the shipped hyper-parameters (``configs/baselines/ppo.yml``, no evaluation
and no checkpoints) for ``--steps`` environment steps through
:func:`baselines.train.train`, and reports

- environment steps per second of ``model.learn`` (rollouts and updates),
- the share of that wall time the learner waits on the vectorized env
  (:class:`baselines.wrappers.VecEnvTimer`: ``reset`` + ``step_async`` + ``step_wait``),
  and the steady share without the first reset (it loads the compiled kernels, a
  one-time cost, left out of both the env time and the wall time),
- the bare env speed (one env, random actions, no learner) for reference.

``--vec selfplay`` adds SB3 PPO with one shared policy driving both agents
(:mod:`baselines.selfplay`; its steps are agent steps, two per crossing). ``--rllib`` adds
RLlib multi-agent PPO on the same parallel env (:mod:`baselines.rllib_train`, the shipped
``configs/baselines/rllib_ppo.yml``, no evaluation) for each number of remote env runners
given (``0``: the driver samples; ``1``: one runner on the second core, the default on two
cores), both agents learning: its env steps are joint steps (two agent steps each), and its
env share is the time inside the environment per sampling runner over the wall time of
learning (:class:`baselines.rllib_env.LeftTurnMultiAgentEnv` times itself). Ray starts once,
before the RLlib rows, and its start-up is not counted.

``--torch-threads`` sets torch's intra-op threads of the learner. Numbers are
from one run each (the machine may be shared: see ``os.getloadavg`` in the output).

    python benchmarks/bench_rl.py --steps 8192
    python benchmarks/bench_rl.py --steps 8192 --vec flat,selfplay --rllib 0,1
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import gymnasium
import numpy as np

import gtp_env  # noqa: F401  (registers the ids)
from baselines.envs import ENV_ALIASES
from baselines.hyperparams import load_hyperparams
from baselines.train import train

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_line  # noqa: E402 (a sibling script)


def bare_env_speed(env_id: str, seconds: float = 3.0) -> float:
    """Steps per second of one env with random actions, resets included."""
    env = gymnasium.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        n += 1
        if term or trunc:
            env.reset()
    return n / (time.perf_counter() - t0)


def ppo_speed(env_id: str, vec_env: str, steps: int, threads: int, out: Path) -> dict:
    """Train PPO for ``steps`` and return its summary.json (``vec_env="selfplay"``: one shared
    policy for both agents, ``--opponent self``)."""
    opponent = "self" if vec_env == "selfplay" else "nominal"
    hp = load_hyperparams("ppo", env_id, opponent)
    hp.update(eval_freq=10**9, save_freq=10**9, torch_threads=threads)
    if opponent == "nominal":
        hp["vec_env"] = vec_env
    run = train("ppo", env_id, opponent, steps, 0, out, config={"default": hp}, progress=False)
    return json.loads((run / "summary.json").read_text())


def rllib_speed(env_id: str, runners: int, steps: int, threads: int, out: Path) -> dict:
    """Train RLlib multi-agent PPO (two modules) for ``steps`` joint steps; its summary.json."""
    from baselines.rllib_train import train_rllib

    hp = load_hyperparams("rllib_ppo", env_id)
    hp.update(n_eval_episodes=0, torch_threads=threads)
    run = train_rllib(
        env_id,
        timesteps=steps,
        out_dir=out,
        config={"default": hp},
        num_env_runners=runners,
        progress=False,
    )
    return json.loads((run / "summary.json").read_text())


def rllib_rows(args: argparse.Namespace, out: Path) -> list[dict]:
    """The RLlib rows: each env, each number of remote env runners, in one Ray session."""
    import ray

    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no usage-stats reporting
    ray.init(address="local", num_cpus=os.cpu_count(), include_dashboard=False, log_to_driver=False)
    rows = []
    try:
        for short in args.envs.split(","):
            for runners in (int(n) for n in args.rllib.split(",")):
                s = rllib_speed(ENV_ALIASES[short], runners, args.steps, args.torch_threads, out)
                rows.append(
                    {
                        "env": short,
                        "vec_env": f"rllib_{runners}_runners",
                        "steps_per_s": s["steps_per_s"],
                        "agent_steps_per_s": round(2 * s["steps_per_s"], 1),
                        "env_time_share": s["env_time_share"],
                        "learn_time_s": s["learn_time_s"],
                        "num_timesteps": s["num_timesteps"],
                        "envs_per_runner": s["num_envs_per_env_runner"],
                        "torch_threads": s["torch_threads"],
                    }
                )
                print(
                    f"{short:10s} RLlib PPO, 2 modules, {runners} remote runner(s) x "
                    f"{s['num_envs_per_env_runner']} envs: {s['steps_per_s']:8.0f} env steps/s "
                    f"({2 * s['steps_per_s']:.0f} agent steps/s), env "
                    f"{100 * s['env_time_share']:.1f}% of a runner's wall time "
                    f"({s['num_timesteps']} steps in {s['learn_time_s']} s)"
                )
    finally:
        ray.shutdown()
    return rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=8192, help="PPO steps per configuration")
    p.add_argument("--torch-threads", type=int, default=1)
    p.add_argument("--envs", default="oneshot,receding", help="short env names")
    p.add_argument(
        "--vec",
        default="flat,dummy,subproc,pipelined",
        help="vectorized envs (pipelined: one-shot only, skipped for receding); selfplay: SB3 "
        "PPO with one policy for both agents",
    )
    p.add_argument(
        "--rllib",
        default="",
        help="RLlib rows: comma-separated numbers of remote env runners (e.g. 0,1; default none)",
    )
    p.add_argument("--json", default=None, help="write the results here")
    args = p.parse_args()
    print(machine_line("torch", "stable-baselines3", "ray"))
    print(f"load average: {os.getloadavg()}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for short in args.envs.split(","):
            env_id = ENV_ALIASES[short]
            bare = bare_env_speed(env_id)
            print(f"{short:10s} bare env (1 env, random actions): {bare:8.0f} steps/s")
            for vec in args.vec.split(","):
                if vec == "pipelined" and short != "oneshot":
                    continue  # episodes of one step only (baselines/pipeline.py)
                s = ppo_speed(env_id, vec, args.steps, args.torch_threads, Path(tmp))
                rows.append(
                    {
                        "env": short,
                        "vec_env": vec,
                        "bare_env_steps_per_s": round(bare, 1),
                        **{
                            k: s[k]
                            for k in (
                                "steps_per_s",
                                "env_time_share",
                                "env_time_share_steady",
                                "env_first_reset_s",
                                "learn_time_s",
                                "num_timesteps",
                                "torch_threads",
                            )
                        },
                    }
                )
                print(
                    f"{short:10s} PPO {vec:8s} 2 envs: {s['steps_per_s']:8.0f} steps/s, "
                    f"env {100 * s['env_time_share']:.1f}% of the wall time, "
                    f"{100 * s['env_time_share_steady']:.1f}% steady "
                    f"({s['num_timesteps']} steps in {s['learn_time_s']} s)"
                )
        if args.rllib:
            rows += rllib_rows(args, Path(tmp))
    print(f"load average after: {os.getloadavg()}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    best = {}
    for r in rows:
        if r["env"] not in best or r["steps_per_s"] > best[r["env"]]["steps_per_s"]:
            best[r["env"]] = r
    print(
        "fastest:",
        {k: v["vec_env"] for k, v in best.items()},
        np.round([v["steps_per_s"] for v in best.values()]),
    )


if __name__ == "__main__":
    main()
