"""Benchmark: the GTP-UDrive agent as an opponent in play, beside a same-run yardstick.

In one run, pinned to one core (``taskset -c 1``):

- **the yardstick**: one batched 256 x 256 payoff (``benchmarks/bench_payoff.py``'s,
  median of 5), so that figures from different machines compare: each time below is
  also given in yardsticks;
- **in play**: ``GTPAgent`` against ``GTPAgent`` in the receding environment
  (``--episodes`` episodes from seed ``--first-seed``, a decision every 0.5 s, no
  budget): wall time of each agent's first solve of an episode (cold) and of every
  later one (warm, cold fallbacks included), median and 95th percentile, and the same in
  CPU time (``time.thread_time``) beside a CPU-time yardstick: on a core other jobs share,
  the wall time counts the waits for it, the CPU time does not. Both agents
  solve the same game, the opponent's agent right after the ego's, with the paths the
  ego's solve fitted already in the process's store (:class:`agents.gtp.game.PathStore`);
  the ego agent's solves alone are what a single GTP opponent costs, and are reported
  too. Every game's answer is certified (:func:`agents.equilibrium_gap`, budget
  ``--budget``): the share with J <= 1e-3, cold and warm; ``--profile N`` runs the ego
  agent's warm solves under cProfile and prints where their time went (path fits, the
  payoff and pair kernels, rollouts, and the top N functions by own time). cProfile
  inflates the Python parts and the ego agent's warm timings: profile in a run of its own;
- **the environment's rate**: ``gymnasium.make("gtp_env/UnprotectedLeftTurn-v0")``
  with a random ego against the ``gtp`` opponent and against ``nominal``, steps per
  second of wall time, each for ``--env-seconds``, and their ratio.

The solver's choices were tuned on in-play seeds 0-99 and 31000-31019 and scenes 0-199
(the default ``--first-seed 31000`` is a tuning range); seeds 47000-, 53000-, 64000-,
72000- and 91000-91019 have been held-out ranges: give a fresh ``--first-seed`` for a
held-out figure. ``--out`` writes the raw
records as JSON (atomically).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import platform
import pstats
import sys
import time
from pathlib import Path

import gymnasium
import numpy as np
from tqdm import tqdm

import gtp_env
from agents import GTPAgent, equilibrium_gap, solve
from gtp_env.config import load_scenario
from gtp_env.io import atomic_path
from gtp_env.model.scene import initial_scene

sys.path.insert(0, str(Path(__file__).resolve().parent))
from convergence import cpu_model, payoff_yardstick  # noqa: E402 (a sibling script)

PROFILED = {
    "path fits (build_paths)": "build_paths",
    "payoff kernel (respond._plan_own)": "_plan_own",
    "pair kernel (pair._pair_kernel)": "_pair_kernel",
    "rollouts (scene.rollout_agent)": "rollout_agent",
}
"""Functions whose cumulative share of the profiled warm solves ``--profile`` prints."""


def play(
    episodes: int,
    first_seed: int,
    profiler: cProfile.Profile | None = None,
    solver: dict | None = None,
    progress: bool = True,
) -> list[dict]:
    """Every solve of GTP against GTP over receding episodes of the default scenario; with
    ``profiler``, the ego agent's warm solves run under it; ``solver``: settings of both
    agents (:class:`agents.SolverConfig` fields; None: the defaults)."""
    env = gtp_env.parallel_env(mode="receding")
    players = {a: GTPAgent(**(solver or {})) for a in env.possible_agents}
    records = []
    seeds = range(first_seed, first_seed + episodes)
    for seed in tqdm(seeds, desc="episodes in play", disable=not progress):
        obs, infos = env.reset(seed=seed)
        for p in players.values():
            p.reset(seed=seed)
        while env.agents:
            actions = {}
            for name in env.agents:
                cold = players[name].last_equilibrium is None
                profiled = profiler is not None and not cold and name == "ego"
                if profiled:
                    profiler.enable()
                cpu0 = time.thread_time()
                actions[name] = players[name].act(obs[name], infos[name])
                cpu = time.thread_time() - cpu0
                if profiled:
                    profiler.disable()
                eq = players[name].last_equilibrium
                scene = infos[name]["scene"]
                records.append(
                    {
                        "seed": seed,
                        "agent": name,
                        "time": scene.time,
                        "scene": scene,
                        "cold": cold,
                        "ms": 1e3 * eq.wall_time,
                        "cpu_ms": 1e3 * cpu,
                        "held": bool(eq.info.get("held")),
                        "fallback": bool(eq.info.get("warm_fallback")),
                        "J": eq.J,
                        "eq": eq,
                    }
                )
            obs, _, _, _, infos = env.step(actions)
    return records


def solved(eq) -> tuple[str, ...]:
    """The players a solve answered: both, or the one a solve of a game come apart answered
    alone (``info["alone"]``, :mod:`agents.gtp.decoupling`)."""
    alone = eq.info.get("alone")
    return ("ego", "opponent") if alone is None else (alone,)


def certify(records: list[dict], budget: int) -> None:
    """Certified J of each game's answer, in ``record["certified_J"]``: the certificate's
    gaps of the players the ego agent's solve answered. Where both agents answered a
    player, their strategies must be the same (checked)."""
    games = [r for r in records if r["agent"] == "ego"]
    twins = {(r["seed"], r["time"]): r for r in records if r["agent"] == "opponent"}
    for r in tqdm(games, desc="certificates"):
        eq = r["eq"]
        twin = twins.get((r["seed"], r["time"]))
        shared = () if twin is None else set(solved(eq)) & set(solved(twin["eq"]))
        for agent in shared:
            if not np.array_equal(twin["eq"].strategy(agent), eq.strategy(agent)):
                raise AssertionError(
                    f"the two agents disagree on the {agent}'s answer of the game of "
                    f"{r['seed'], r['time']}"
                )
        cert = equilibrium_gap(r["scene"], eq.ego, eq.opponent, budget=budget)
        r["certified_J"] = float(sum(cert.gaps[a] for a in solved(eq)))


def random_ego_loop(env, seconds: float, seed: int, after_step=None) -> dict:
    """Step ``env`` (a Gymnasium env of the ego) with uniform random actions for ``seconds``
    of wall time, its episodes from ``seed`` (+1 each): ``{"steps", "episodes", "wall_s",
    "cpu_s"}``. One reset and one step come first, outside the timing (numba's compiled
    kernels load on first use, about 1 s). ``after_step()``, if given, runs after each step
    that did not end an episode, inside the timing (its caller subtracts its time)."""
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    env.step(rng.uniform(-1, 1, 6).astype(np.float32))
    steps, episodes = 0, 0
    env.reset(seed=seed)
    t0, cpu0 = time.perf_counter(), time.thread_time()
    while time.perf_counter() - t0 < seconds:
        _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 6).astype(np.float32))
        steps += 1
        if term or trunc:
            episodes += 1
            env.reset(seed=seed + episodes)
        elif after_step is not None:
            after_step()
    return {
        "steps": steps,
        "episodes": episodes,
        "wall_s": time.perf_counter() - t0,
        "cpu_s": time.thread_time() - cpu0,
    }


def env_rate(opponent: str, seconds: float, seed: int = 0) -> dict:
    """Random-ego steps per second of wall time (and of CPU time) against ``opponent``,
    for ``seconds``."""
    env = gymnasium.make("gtp_env/UnprotectedLeftTurn-v0", opponent=opponent)
    run = random_ego_loop(env, seconds, seed)
    steps, episodes, wall, cpu = run["steps"], run["episodes"], run["wall_s"], run["cpu_s"]
    return {
        "steps": steps,
        "episodes": episodes,
        "wall_s": wall,
        "cpu_s": cpu,
        "rate": steps / wall,
        "cpu_rate": steps / cpu,
    }


def print_profile(profiler: cProfile.Profile, top: int) -> None:
    """Where the profiled warm solves' time went: the shares of :data:`PROFILED` and the
    ``top`` functions by their own time (cProfile's overhead inflates the Python parts)."""
    stats = pstats.Stats(profiler)
    total = sum(row[2] for row in stats.stats.values())  # own times add up to the whole
    cum = {}
    for (_, _, name), row in stats.stats.items():
        cum[name] = cum.get(name, 0.0) + row[3]
    print(f"profile of the ego agent's warm solves ({total:.2f} s under cProfile):")
    for label, name in PROFILED.items():
        print(f"  {label:36s} {cum.get(name, 0.0) / total:6.1%} (cumulative)")
    print(f"  top {top} by own time:")
    rows = sorted(stats.stats.items(), key=lambda kv: -kv[1][2])[:top]
    for (path, line, name), row in rows:
        where = f"{Path(path).name}:{line}" if line else path
        print(f"    {row[2] / total:6.1%} {name} ({where}), {row[1]} calls")


def _stats(ms: list[float]) -> str:
    if not ms:
        return "n=0"
    return f"median {np.median(ms):.2f} ms, p95 {np.percentile(ms, 95):.2f} ms (n={len(ms)})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20, help="GTP vs GTP episodes in play")
    parser.add_argument(
        "--first-seed",
        type=int,
        default=31000,
        help="seed of the first episode (default: held out)",
    )
    parser.add_argument(
        "--budget",
        type=int,
        default=2048,
        help="certificate samples per player (0: no certificates)",
    )
    parser.add_argument(
        "--env-seconds",
        type=float,
        default=20.0,
        help="wall time of each environment-rate run (0: skip)",
    )
    parser.add_argument(
        "--profile",
        type=int,
        default=0,
        help="profile the ego agent's warm solves and print this many top functions (0: no)",
    )
    parser.add_argument("--out", default=None, help="write the raw records as JSON here")
    args = parser.parse_args()
    if args.episodes < 1 or args.budget < 0 or args.env_seconds < 0 or args.profile < 0:
        parser.error("--episodes must be >= 1, --budget, --env-seconds and --profile >= 0")

    solve(initial_scene(load_scenario("default"), 0))  # compile the kernels outside timings
    yard = payoff_yardstick()
    yard_cpu = payoff_yardstick(clock=time.thread_time)
    print(
        f"machine: {cpu_model()}, {os.cpu_count()} cores, affinity "
        f"{len(os.sched_getaffinity(0))} core(s); numpy {np.__version__}, python "
        f"{platform.python_version()}"
    )
    print(
        f"yardstick: one batched 256 x 256 payoff {1e3 * yard:.1f} ms wall, "
        f"{1e3 * yard_cpu:.1f} ms CPU (medians of 5)"
    )

    def in_yards(ms: list[float], of: float) -> str:
        return f"{np.median(ms) / (1e3 * of):.3f} yardsticks" if ms else ""

    profiler = cProfile.Profile() if args.profile else None
    records = play(args.episodes, args.first_seed, profiler)
    if args.budget:
        certify(records, args.budget)
    print(f"in play: {args.episodes} GTP vs GTP receding episodes from seed {args.first_seed}")
    for who, rs in (
        ("both agents", records),
        ("ego agent", [r for r in records if r["agent"] == "ego"]),
    ):
        for clock, key, of in (("wall", "ms", yard), ("CPU ", "cpu_ms", yard_cpu)):
            cold = [r[key] for r in rs if r["cold"]]
            warm = [r[key] for r in rs if not r["cold"]]
            print(f"  {who:12s} {clock} cold: {_stats(cold)} = {in_yards(cold, of)}")
            print(f"  {who:12s} {clock} warm: {_stats(warm)} = {in_yards(warm, of)}")
    warm = [r for r in records if not r["cold"] and r["agent"] == "ego"]
    held = np.mean([r["held"] for r in warm]) if warm else float("nan")
    fallbacks = sum(r["fallback"] for r in warm)
    print(
        f"  warm games: the shifted last equilibrium held in {held:.0%}; cold fallbacks {fallbacks}"
    )
    if args.budget:
        for kind in ("cold", "warm"):
            js = [
                r["certified_J"]
                for r in records
                if "certified_J" in r and r["cold"] == (kind == "cold")
            ]
            ok = np.mean(np.asarray(js) <= 1e-3)
            print(
                f"  certified J <= 1e-3 on {ok:.1%} of {len(js)} {kind} games "
                f"(median J {np.median(js):.1e}, worst {max(js):.1e})"
            )
    if profiler is not None:
        print_profile(profiler, args.profile)
    rates = {}
    if args.env_seconds:
        for opponent in ("nominal", "gtp"):
            rates[opponent] = env_rate(opponent, args.env_seconds)
        for clock, key in (("wall", "rate"), ("CPU", "cpu_rate")):
            ratio = rates["gtp"][key] / rates["nominal"][key]
            print(
                f"environment, random ego, receding, per {clock} second: "
                f"{rates['gtp'][key]:,.0f} steps against gtp, {rates['nominal'][key]:,.0f} "
                f"against nominal: {ratio:.2%} of its rate"
            )
    if args.out:
        keep = [{k: v for k, v in r.items() if k not in ("eq", "scene")} for r in records]
        with atomic_path(args.out) as tmp, open(tmp, "w") as fh:
            json.dump(
                {
                    "yardstick_s": yard,
                    "yardstick_cpu_s": yard_cpu,
                    "cpu": cpu_model(),
                    "records": keep,
                    "env": rates,
                },
                fh,
                indent=1,
            )


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"total {time.perf_counter() - t0:.0f} s")
