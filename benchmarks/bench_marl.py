"""Benchmark: what the multi-agent RL clients of docs/marl.md cost per environment step.

With random actions (no learning), in one process, interleaved so that every figure of a
run shares its machine state:

- ``env full`` / ``env numeric``: :func:`gtp_env.parallel_env` stepped directly, with the
  default infos and with ``infos="numeric"`` (the reference);
- ``torchrl``: TorchRL's ``PettingZooWrapper`` of the numeric env, ``rollout`` with a
  random policy (``return_state=True``), and the share of its wall time spent inside the
  environment's ``reset`` and ``step``;
- ``supersuit``: SuperSuit's SB3 vector env of the env (both agents as rows,
  ``concat_vec_envs_v1(..., 2, num_cpus=0)``), ``step`` with random actions, and its share.

A step is one joint decision of both agents (a vector step of the SuperSuit env counts
two, one per env copy). Each client is built and warmed up once; each figure is the median
of ``--runs`` rounds (default 5, the order of the clients reversed every other round), with
the min-max spread; quote ratios to the same run's reference, pinned to one core:
``taskset -c 1 python benchmarks/bench_marl.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

import gtp_env

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import cpu_model, package_version  # noqa: E402 (a sibling script)


class _Timed:
    """Wraps a parallel env's ``reset`` and ``step`` and sums their wall time [s]."""

    def __init__(self, env) -> None:
        self.env, self.time = env, 0.0
        for name in ("reset", "step"):
            setattr(self, f"_{name}", getattr(env, name))
            setattr(env, name, self._timer(getattr(env, name)))

    def _timer(self, fn: Callable) -> Callable:
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.time += time.perf_counter() - t0

        return timed


class Bare:
    """The parallel env stepped with random actions (share in the env: 1)."""

    def __init__(self, mode: str, infos: str, seed: int) -> None:
        self.env = gtp_env.parallel_env(mode=mode, infos=infos, reward_transform="log1p")
        self.rng = np.random.default_rng(seed)
        self.env.reset(seed=seed)

    def run(self, steps: int) -> tuple[float, float]:
        env, rng = self.env, self.rng
        t0 = time.perf_counter()
        for _ in range(steps):
            if not env.agents:
                env.reset()
            env.step({a: rng.uniform(-1, 1, 6).astype(np.float32) for a in env.agents})
        return steps / (time.perf_counter() - t0), 1.0


class TorchRLRollout:
    """TorchRL's ``PettingZooWrapper(..., return_state=True).rollout`` (random policy)."""

    def __init__(self, mode: str, seed: int) -> None:
        import torch
        from torchrl.envs.libs.pettingzoo import PettingZooWrapper

        par = gtp_env.parallel_env(mode=mode, infos="numeric", reward_transform="log1p")
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="PettingZoo in TorchRL is tested")
            self.env = PettingZooWrapper(par, return_state=True, seed=seed)
        self.timed = _Timed(par)
        torch.manual_seed(seed)

    def run(self, steps: int) -> tuple[float, float]:
        self.timed.time = 0.0
        t0 = time.perf_counter()
        self.env.rollout(steps, break_when_any_done=False)
        wall = time.perf_counter() - t0
        return steps / wall, self.timed.time / wall


class SuperSuitSteps:
    """SuperSuit's SB3 vector env of the env (2 copies, both agents as rows), stepped with
    random actions; a vector step counts 2 joint steps."""

    def __init__(self, mode: str, seed: int) -> None:
        import supersuit as ss

        par = gtp_env.parallel_env(mode=mode, reward_transform="log1p")
        self.venv = ss.concat_vec_envs_v1(
            ss.pettingzoo_env_to_vec_env_v1(par), 2, num_cpus=0, base_class="stable_baselines3"
        )
        self.venv.venv.reset(seed=seed)
        self.timers = [_Timed(v.par_env) for v in self.venv.venv.vec_envs]
        self.rng = np.random.default_rng(seed)

    def run(self, steps: int) -> tuple[float, float]:
        n = max(1, steps // 2)
        for t in self.timers:
            t.time = 0.0
        t0 = time.perf_counter()
        for _ in range(n):
            self.venv.step(self.rng.uniform(-1, 1, (self.venv.num_envs, 6)).astype(np.float32))
        wall = time.perf_counter() - t0
        return 2 * n / wall, sum(t.time for t in self.timers) / wall


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=2000, help="joint steps per figure and round")
    p.add_argument("--runs", type=int, default=5, help="rounds (medians over them)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    if args.steps < 10 or args.runs < 1:
        p.error(f"--steps must be >= 10 and --runs >= 1, got {args.steps} and {args.runs}")
    print(f"  machine : {cpu_model()}, {os.cpu_count()} logical CPUs, {platform.machine()}")
    print(
        f"  versions: torch {package_version('torch')}, torchrl {package_version('torchrl')}, "
        f"supersuit {package_version('SuperSuit')}, pettingzoo {package_version('pettingzoo')}"
    )
    for mode in ("one_shot", "receding"):
        cases = {
            "env full": Bare(mode, "full", args.seed),
            "env numeric": Bare(mode, "numeric", args.seed),
            "torchrl": TorchRLRollout(mode, args.seed),
            "supersuit": SuperSuitSteps(mode, args.seed),
        }
        for case in cases.values():  # warm up: compiled kernels, first episodes
            case.run(max(10, args.steps // 5))
        results: dict[str, list[tuple[float, float]]] = {k: [] for k in cases}
        for r in range(args.runs):
            order = list(cases) if r % 2 == 0 else list(reversed(cases))  # no order bias
            for name in order:
                results[name].append(cases[name].run(args.steps))
        ref = statistics.median(v for v, _ in results["env numeric"])
        print(f"\n{mode} ({args.steps} joint steps x {args.runs} rounds, medians [min-max]):")
        for name, rows in results.items():
            rates, shares = [v for v, _ in rows], [s for _, s in rows]
            med = statistics.median(rates)
            print(
                f"  {name:12s} {med:9.0f} steps/s [{min(rates):.0f}-{max(rates):.0f}]  "
                f"{med / ref:5.2f} x env numeric  env share {statistics.median(shares):6.1%}"
            )


if __name__ == "__main__":
    main()
