"""Benchmark: environment speed against highway-env's multi-agent intersection, in one run.

Measures, with random actions and no rendering:

- ``gtp_env receding``: :func:`gtp_env.parallel_env` in receding mode (terminal
  reward), simulated seconds per wall-clock second and steps per second;
- ``gtp_env receding dense``: the same with the dense reward (a payoff per step);
- ``gtp_env single-agent``: ``gymnasium.make("gtp_env/UnprotectedLeftTurn-v0")``
  (ego vs the nominal opponent, through Gymnasium's wrappers);
- ``highway-env``: ``intersection-multi-agent-v0`` configured with two
  controlled vehicles and no other traffic (``initial_vehicle_count=0``,
  ``spawn_probability=0``); the number of uncontrolled vehicles actually on the
  road after reset is reported (its ``_make_vehicles`` always spawns a
  "challenger" car, removed only when it starts within 20 m of a controlled one);
- the ratio of simulated seconds per wall second, ours / highway-env;
- ``gtp_env one-shot``: episodes (reset + the one step) per second;
- ``rgb_array`` frame time of :meth:`render` (when :mod:`gtp_env.render.frame` exists).

Each figure is the median of ``--runs`` runs (default 5); the spread is the
min-max range over the runs. Pin to one core for comparable numbers:
``taskset -c 0 python benchmarks/bench_env.py``.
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

import gymnasium
import numpy as np

import gtp_env

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import cpu_model, package_version  # noqa: E402 (a sibling script)


def _median_range(values: list[float]) -> tuple[float, float, float]:
    return statistics.median(values), min(values), max(values)


# --------------------------------------------------------------------------- our envs


def run_parallel(sim_seconds: float, seed: int, **kwargs) -> tuple[float, float, int]:
    """Random play until ``sim_seconds`` are simulated: (simulated s, wall s, steps)."""
    env = gtp_env.parallel_env(**kwargs)
    rng = np.random.default_rng(seed)
    simulated, steps, episode = 0.0, 0, 0
    t0 = time.perf_counter()
    while simulated < sim_seconds:
        env.reset(seed=seed + episode)
        episode += 1
        while env.agents:
            env.step({a: rng.uniform(-1, 1, 6).astype(np.float32) for a in env.agents})
            steps += 1
        simulated += env.scene.time
    return simulated, time.perf_counter() - t0, steps


def run_single(sim_seconds: float, seed: int) -> tuple[float, float, int]:
    env = gymnasium.make("gtp_env/UnprotectedLeftTurn-v0")
    env.action_space.seed(seed)
    simulated, steps, episode = 0.0, 0, 0
    t0 = time.perf_counter()
    while simulated < sim_seconds:
        env.reset(seed=seed + episode)
        episode += 1
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            steps += 1
            done = term or trunc
        simulated += env.unwrapped.scene.time
    return simulated, time.perf_counter() - t0, steps


def run_one_shot(episodes: int, seed: int) -> float:
    """One-shot episodes per second."""
    env = gtp_env.parallel_env(mode="one_shot")
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    for ep in range(episodes):
        env.reset(seed=seed + ep)
        env.step({a: rng.uniform(-1, 1, 6).astype(np.float32) for a in env.agents})
    return episodes / (time.perf_counter() - t0)


def frame_time(frames: int, seed: int) -> float | None:
    """Median time of one rgb_array frame [ms], mid-episode; None without gtp_env.render.frame."""
    try:
        import gtp_env.render.frame  # noqa: F401
    except ImportError:
        return None
    env = gtp_env.parallel_env(render_mode="rgb_array")
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(6):
        env.step({a: rng.uniform(-1, 1, 6) for a in env.agents})
    env.render()  # warm-up (fonts, background cache)
    times = []
    for _ in range(frames):
        t0 = time.perf_counter()
        env.render()
        times.append(time.perf_counter() - t0)
    env.close()
    return 1e3 * statistics.median(times)


# --------------------------------------------------------------------------- highway-env


HIGHWAY_CONFIG = {
    "controlled_vehicles": 2,
    "initial_vehicle_count": 0,
    "spawn_probability": 0.0,
}


def make_highway() -> gymnasium.Env:
    import highway_env  # noqa: F401  (registers the ids)

    return gymnasium.make("intersection-multi-agent-v0", config=dict(HIGHWAY_CONFIG))


def run_highway(sim_seconds: float, seed: int) -> tuple[float, float, int, list[int]]:
    """(simulated s, wall s, steps, uncontrolled vehicles on the road after each reset)."""
    env = make_highway()
    env.action_space.seed(seed)
    dt = 1.0 / env.unwrapped.config["policy_frequency"]
    simulated, steps, episode, others = 0.0, 0, 0, []
    t0 = time.perf_counter()
    while simulated < sim_seconds:
        env.reset(seed=seed + episode)
        episode += 1
        u = env.unwrapped
        others.append(sum(v not in u.controlled_vehicles for v in u.road.vehicles))
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            steps += 1
            simulated += dt
            done = term or trunc
    return simulated, time.perf_counter() - t0, steps, others


# --------------------------------------------------------------------------- report


def _measure(fn: Callable[[int], tuple], runs: int) -> list[tuple]:
    fn(0)  # warm-up: numba compilation, caches, imports
    return [fn(1000 * (r + 1)) for r in range(runs)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="runs per figure (median reported)")
    parser.add_argument("--sim-seconds", type=float, default=240.0,
                        help="simulated seconds per run of our receding env")  # fmt: skip
    parser.add_argument("--highway-seconds", type=float, default=40.0,
                        help="simulated seconds per run of highway-env")  # fmt: skip
    parser.add_argument("--one-shot-episodes", type=int, default=200)
    parser.add_argument("--frames", type=int, default=50)
    parser.add_argument("--no-highway", action="store_true")
    args = parser.parse_args()
    warnings.filterwarnings("ignore")

    rows: list[tuple[str, str, str]] = []

    def rate(results, label, unit="sim s / wall s"):
        sps = [s / w for s, w, *_ in results]
        steps = [n / w for _, w, n, *_ in results]
        med, lo, hi = _median_range(sps)
        smed, _, _ = _median_range(steps)
        rows.append((label, f"{med:,.1f} {unit}", f"[{lo:,.1f}, {hi:,.1f}]; {smed:,.0f} steps/s"))
        return med

    ours = rate(
        _measure(lambda s: run_parallel(args.sim_seconds, s, mode="receding"), args.runs),
        "gtp_env receding (terminal reward)",
    )
    rate(
        _measure(
            lambda s: run_parallel(args.sim_seconds, s, mode="receding", reward="dense"), args.runs
        ),
        "gtp_env receding (dense reward)",
    )
    rate(
        _measure(lambda s: run_single(args.sim_seconds, s), args.runs),
        "gtp_env single-agent (gymnasium.make)",
    )
    others_seen: list[int] = []
    if not args.no_highway:
        res = _measure(lambda s: run_highway(args.highway_seconds, s), args.runs)
        for r in res:
            others_seen += r[3]
        theirs = rate(res, "highway-env intersection-multi-agent-v0")
        rows.append(
            ("ratio gtp_env / highway-env", f"{ours / theirs:,.0f}x", "simulated s per wall s")
        )
    eps = [run_one_shot(args.one_shot_episodes, 1000 * (r + 1)) for r in range(args.runs)]
    med, lo, hi = _median_range(eps)
    rows.append(("gtp_env one-shot", f"{med:,.0f} episodes/s", f"[{lo:,.0f}, {hi:,.0f}]"))
    ft = frame_time(args.frames, 0)
    rows.append(
        (
            "rgb_array frame (600 x 600)",
            "n/a (no gtp_env.render.frame)" if ft is None else f"{ft:.2f} ms",
            "median over frames",
        )  # fmt: skip
    )

    # ---- print
    print("GTP-UDrive environment benchmark (random actions, no rendering)")
    print(f"  machine : {cpu_model()}, {os.cpu_count()} logical CPUs, {platform.machine()}")
    affinity = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else "?"
    print(f"  process : {affinity} usable CPUs; {platform.system()} {platform.release()}")
    print(f"  python  : {platform.python_version()}; numpy {np.__version__}; gymnasium "
          f"{package_version('gymnasium')}; pettingzoo {package_version('pettingzoo')}; highway-env "
          f"{package_version('highway-env')}; numba {package_version('numba')}")  # fmt: skip
    print(f"  runs    : median of {args.runs}; our runs {args.sim_seconds:g} simulated s, "
          f"highway-env {args.highway_seconds:g} simulated s")  # fmt: skip
    cfg = gtp_env.load_scenario("default")
    print(f"  gtp_env : dt {cfg.time.dt} s, decision every {cfg.time.decision_interval} s, "
          f"horizon {cfg.time.horizon} s")  # fmt: skip
    if not args.no_highway:
        hw = make_highway().unwrapped.config
        print(f"  highway : config {HIGHWAY_CONFIG}, policy {hw['policy_frequency']} Hz, "
              f"simulation {hw['simulation_frequency']} Hz, duration {hw['duration']} s")  # fmt: skip
        counts = {n: others_seen.count(n) for n in sorted(set(others_seen))}
        print(f"            uncontrolled vehicles on the road after reset: {counts} "
              "(count: resets)")  # fmt: skip
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    print()
    print(f"| {'measure':<{w0}} | {'median':>{w1}} | spread / detail")
    print(f"|{'-' * (w0 + 2)}|{'-' * (w1 + 2)}|{'-' * 30}")
    for a, b, c in rows:
        print(f"| {a:<{w0}} | {b:>{w1}} | {c}")


if __name__ == "__main__":
    main()
