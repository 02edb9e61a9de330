"""Benchmark: the 256 x 256 batched payoff against a per-pair loop, in one run.

Measures, on the default scenario's grid (12 s at 0.05 s, 241 instants):

- ``batched``: :func:`gtp_env.model.payoff.payoff_matrix` on 256 ego x 256 opponent
  rolled-out trajectories (median of --repeats runs); also the rollouts
  (path fits + speed plans) of both batches;
- ``loop (pairs only)``: the same payoff called pair by pair on the same
  trajectories (rollouts reused): the straightforward loop over pairs;
- ``loop (full)``: a straightforward user loop calling :func:`gtp_env.model.scene.evaluate`
  for each pair (path fit, rollout and payoff per pair), timed on --full-pairs
  pairs and scaled to all pairs.

Pin to one core for the headline figure: ``taskset -c 0 python benchmarks/bench_payoff.py``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from gtp_env.config import load_scenario
from gtp_env.model.payoff import payoff_matrix
from gtp_env.model.scene import evaluate, initial_scene, rollout_agent
from gtp_env.model.strategy import action_to_strategy, agent_bounds

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_line  # noqa: E402 (a sibling script)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=256, help="strategies per player")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--loop-pairs", type=int, default=0,
                        help="pairs for the pairs-only loop (0 = all N x N)")  # fmt: skip
    parser.add_argument("--full-pairs", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    cfg = load_scenario("default")
    rng = np.random.default_rng(args.seed)
    # an interacting scene: both near the box, so many pairs come close
    scene = initial_scene(load_scenario("default", ego={"distance": 30.0, "speed": 9.0},
                                        opponent={"distance": 45.0, "speed": 11.0}), rng)  # fmt: skip
    n = args.n
    se = action_to_strategy(rng.uniform(-1, 1, (n, 6)), *agent_bounds(cfg, "ego"))
    so = action_to_strategy(rng.uniform(-1, 1, (n, 6)), *agent_bounds(cfg, "opponent"))

    rollout_agent(scene, "ego", se[:2])  # load the compiled kernels (once per process)
    rollout_agent(scene, "opponent", so[:2])
    t0 = time.perf_counter()
    ego = rollout_agent(scene, "ego", se)
    opp = rollout_agent(scene, "opponent", so)
    t_roll = time.perf_counter() - t0

    times = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        pay = payoff_matrix(ego, opp, scene.config)
        times.append(time.perf_counter() - t0)
    t_batch = statistics.median(times)

    pairs = [(i, j) for i in range(n) for j in range(n)]
    if args.loop_pairs:
        pick = rng.choice(len(pairs), size=args.loop_pairs, replace=False)
        pairs_loop = [pairs[k] for k in pick]
    else:
        pairs_loop = pairs
    t0 = time.perf_counter()
    for i, j in pairs_loop:
        one = payoff_matrix(ego.take([i]), opp.take([j]), scene.config)
    t_loop = (time.perf_counter() - t0) * len(pairs) / len(pairs_loop)
    assert np.isclose(one.ego.Q[0, 0], pay.ego.Q[i, j])

    full = [pairs[k] for k in rng.choice(len(pairs), size=min(args.full_pairs, len(pairs)),
                                         replace=False)]  # fmt: skip
    t0 = time.perf_counter()
    for i, j in full:
        evaluate(scene, se[i], so[j])
    t_full = (time.perf_counter() - t0) * len(pairs) / len(full)

    print(machine_line("numpy", "numba"))
    print(f"grid: {ego.t.shape[0]} instants (dt = {cfg.time.dt} s), {n} x {n} pairs, "
          f"collisions in {pay.collision.mean():.1%} of pairs")  # fmt: skip
    print(f"rollouts of both batches (paths + speed plans): {t_roll * 1e3:8.1f} ms")
    print(f"batched payoff, median of {args.repeats}:          {t_batch * 1e3:8.1f} ms  "
          f"(runs: {', '.join(f'{t * 1e3:.0f}' for t in times)})")  # fmt: skip
    print(f"per-pair loop, pairs only ({len(pairs_loop)} pairs timed):  {t_loop:8.2f} s   "
          f"ratio {t_loop / t_batch:6.0f}x")  # fmt: skip
    print(f"per-pair loop, full evaluate ({len(full)} pairs timed, scaled): {t_full:8.2f} s   "
          f"ratio {t_full / (t_batch + t_roll):6.0f}x vs batched rollouts + payoff")  # fmt: skip


if __name__ == "__main__":
    main()
