"""Benchmark: how fast the env with a ``gtp`` opponent could step if the ego's part of its
warm re-solves cost nothing (issue 19's rate target).

The ``gtp`` opponent predicts the random ego as a rational player: at every step its warm
re-solve checks the ego's shifted answer (:func:`agents.gtp.search.best_deviation`) and,
since that ego never plays the prediction, searches it again. About two thirds of the
solving time is that part (docs/solver.md). This probe removes it: with ``--skip-ego`` the
ego's warm checks report no gain, so the ego keeps its shifted strategy and is never
searched in a warm re-solve (cold solves and full refinements are untouched). **That is
not a solver** (the ego's prediction is then stale); it measures the most that any exact
way of answering the ego's part could gain.

Printed: the CPU model, a same-run CPU yardstick (one batched 256 x 256 payoff), and the
random-ego env's steps per CPU second against ``gtp`` and against ``nominal``, with their
ratio (the target: >= 5%). Run it with and without ``--skip-ego``, alternating, on one
pinned core::

    taskset -c 1 python benchmarks/env_ego_bound.py --seconds 20 --seed 96000
    taskset -c 1 python benchmarks/env_ego_bound.py --seconds 20 --seed 96000 --skip-ego
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium

import gtp_env  # noqa: F401 (registers the envs)
from agents.gtp import fast

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_play import random_ego_loop  # noqa: E402 (a sibling script)
from convergence import payoff_yardstick  # noqa: E402
from machine import cpu_model, usable_cpus  # noqa: E402


def skip_ego_checks() -> None:
    """Make every warm check of the ego report no gain (this process only)."""
    check = fast.best_deviation

    def no_ego_gain(game, agent, x, other, **kwargs):
        if agent == "ego":
            return x, 0.0, 0.0, None  # (best row, its Q, Q of x, step): no gain
        return check(game, agent, x, other, **kwargs)

    fast.best_deviation = no_ego_gain


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=float, default=20.0, help="wall time per env [s]")
    p.add_argument("--seed", type=int, default=96000, help="first episode's seed")
    p.add_argument("--skip-ego", action="store_true", help="the ego's warm part costs nothing")
    a = p.parse_args(argv)
    if a.seconds <= 0:
        p.error(f"--seconds must be > 0, got {a.seconds}")
    if a.skip_ego:
        skip_ego_checks()
    print(f"machine: {cpu_model()}, {usable_cpus()} usable CPU(s)")
    yard = payoff_yardstick(clock=time.thread_time) * 1e3
    print(f"CPU yardstick: {yard:.1f} ms (one batched 256 x 256 payoff)")
    rates = {}
    for opponent in ("gtp", "nominal"):
        env = gymnasium.make("gtp_env/UnprotectedLeftTurn-v0", opponent=opponent)
        run = random_ego_loop(env, a.seconds, a.seed)
        rates[opponent] = run["steps"] / run["cpu_s"]
        print(f"{opponent}: {run['steps']} steps, {rates[opponent]:.1f} steps per CPU s")
    label = "the ego's warm part skipped" if a.skip_ego else "the solver as it is"
    print(f"{label}: gtp / nominal = {100 * rates['gtp'] / rates['nominal']:.2f}% (target 5%)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
