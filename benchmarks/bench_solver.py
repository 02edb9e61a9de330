"""Benchmark: the GTP-UDrive solver, fast against reference, on seeded random scenes.

For --scenes seeded scenes drawn from the default scenario's ranges, in one run:

- ``fast`` and ``reference`` (the paper's nested PSO, on the first --reference-scenes
  scenes: each of its solves takes tens of seconds): wall time per solve (median and
  95th percentile) and J of their answers as certified by :func:`agents.equilibrium_gap`
  (an independent best-response search); ``benchmarks/convergence.py`` draws certified J
  against time for both and gives the time each needs to the same certified J;
- warm-started receding re-solves: both players execute 0.5 s of the fast
  equilibrium, then the solver re-solves the new scene from it;
- ``--receding-episodes N``: the same re-solves in play, ``GTPAgent`` against
  ``GTPAgent`` in the receding environment (a decision every 0.5 s, no budget): wall
  time of each agent's first solve of an episode (cold) and of every later one (warm
  started from its last equilibrium; cold fallbacks included).

Pin to one core: ``taskset -c 0 python benchmarks/bench_solver.py``. ``--first-scene 100
--scenes 100 --reference-scenes 0`` checks the fast and warm solves on scenes no choice
of the solver was made on.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from agents import equilibrium_gap, solve
from gtp_env.config import load_scenario
from gtp_env.model.scene import Scene, VehicleState, initial_scene, rollout_agent

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_play import play  # noqa: E402 (a sibling script)
from convergence import cpu_model, payoff_yardstick  # noqa: E402 (a sibling script)


def advance(scene: Scene, se: np.ndarray, so: np.ndarray, seconds: float) -> Scene:
    """The scene after both play their strategies for ``seconds``."""
    k = int(round(seconds / scene.config.time.dt))
    states = {}
    for agent, s in (("ego", se), ("opponent", so)):
        tr = rollout_agent(scene, agent, s, n_steps=k)
        wp = tuple(float(v) for v in s[:4]) if tr.s[0, -1] >= 0 else scene.vehicle(agent).waypoints
        states[agent] = VehicleState(s=float(tr.s[0, -1]), v=float(tr.v[0, -1]), waypoints=wp)
    return Scene(config=scene.config, time=scene.time + k * scene.config.time.dt, **states)


def pct(x, q):
    return float(np.percentile(np.asarray(x), q))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=50)
    parser.add_argument("--first-scene", type=int, default=0,
                        help="seed of the first scene (others: held-out checks, e.g. 100)")  # fmt: skip
    parser.add_argument("--reference-scenes", type=int, default=10,
                        help="scenes also solved by the reference mode (default 10)")  # fmt: skip
    parser.add_argument("--budget", type=int, default=2048, help="certificate samples per player")
    parser.add_argument("--out", default=None, help="write the raw results as JSON here")
    parser.add_argument("--receding-episodes", type=int, default=10,
                        help="GTP vs GTP receding episodes timed in play (0: skip)")  # fmt: skip
    args = parser.parse_args()

    cfg = load_scenario("default")
    n_ref = min(args.scenes, args.reference_scenes)
    solve(initial_scene(cfg, 0))  # compile the kernels outside the timings
    rows = []
    for k, seed in enumerate(tqdm(range(args.first_scene, args.first_scene + args.scenes),
                                  desc="scenes")):  # fmt: skip
        scene = initial_scene(cfg, seed)
        row = {"seed": seed}
        fast = solve(scene)
        row["fast_s"] = fast.wall_time
        row["fast_J"] = equilibrium_gap(scene, fast.ego, fast.opponent, budget=args.budget).J
        row["fast_label"] = fast.label
        nxt = advance(scene, fast.ego, fast.opponent, cfg.time.decision_interval)
        warm = solve(nxt, warm_start=fast)
        row["warm_s"] = warm.wall_time
        row["warm_J"] = equilibrium_gap(nxt, warm.ego, warm.opponent, budget=args.budget).J
        if k < n_ref:
            ref = solve(scene, mode="reference", seed=seed)
            row["ref_s"] = ref.wall_time
            row["ref_J"] = equilibrium_gap(scene, ref.ego, ref.opponent, budget=args.budget).J
        rows.append(row)

    def col(k):
        return [r[k] for r in rows if k in r]

    yard = payoff_yardstick()
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, affinity "
          f"{len(os.sched_getaffinity(0))} core(s); {args.scenes} scenes of 'default' from seed "
          f"{args.first_scene}; "
          f"certificate budget {args.budget}")  # fmt: skip
    print(f"yardstick (same run): one batched 256 x 256 payoff {1e3 * yard:.1f} ms (median of "
          f"5); each median below is also given in yardsticks")  # fmt: skip
    print(f"{'':12s}{'median ms':>10s}{'p95 ms':>10s}{'J med':>10s}{'J p95':>10s}{'J<=1e-3':>9s}"
          f"{'yardsticks':>11s}")  # fmt: skip
    for name, t, J in (("fast", "fast_s", "fast_J"), ("warm", "warm_s", "warm_J"),
                       ("reference", "ref_s", "ref_J")):  # fmt: skip
        if not col(t):
            continue
        ok = np.mean(np.asarray(col(J)) <= 1e-3)
        print(f"{name:12s}{1e3 * np.median(col(t)):10.1f}{1e3 * pct(col(t), 95):10.1f}"
              f"{np.median(col(J)):10.2e}{pct(col(J), 95):10.2e}{ok:9.0%}"
              f"{np.median(col(t)) / yard:11.3f}")  # fmt: skip
    if col("ref_s"):
        both = [r for r in rows if "ref_s" in r]
        ratio = np.median([r["ref_s"] for r in both]) / np.median([r["fast_s"] for r in both])
        better = np.mean([r["fast_J"] <= r["ref_J"] + 1e-9 for r in both])
        print(f"reference / fast median time: {ratio:.0f}x; fast J <= reference J on {better:.0%} "
              f"of {len(both)} scenes")  # fmt: skip
    if args.receding_episodes:
        cold, warm = receding_play(args.receding_episodes, args.first_scene)
        print(f"in play, {args.receding_episodes} GTP vs GTP receding episodes from seed "
              f"{args.first_scene}: cold first solves median {1e3 * np.median(cold):.1f} ms "
              f"(n={len(cold)}); warm re-solves median {1e3 * np.median(warm):.1f} ms, p95 "
              f"{1e3 * pct(warm, 95):.1f} ms (n={len(warm)}; {np.median(warm) / yard:.3f} "
              f"yardsticks); benchmarks/bench_play.py certifies them and times one agent "
              f"alone")  # fmt: skip
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(rows, fh, indent=1)


def receding_play(episodes: int, first_seed: int) -> tuple[list[float], list[float]]:
    """Wall times [s] of the cold first solves and of the warm re-solves of GTPAgent
    against GTPAgent over receding episodes of the default scenario (bench_play's games)."""
    records = play(episodes, first_seed)
    cold = [r["eq"].wall_time for r in records if r["cold"]]
    warm = [r["eq"].wall_time for r in records if not r["cold"]]
    return cold, warm


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"total {time.perf_counter() - t0:.0f} s")
