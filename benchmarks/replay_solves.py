"""Benchmark: the GTP agent's solves of recorded games replayed, to time two versions of the code.

``ab_play.py`` compares two solver *settings* in one process; two versions of the *code*
cannot share a process. This script records the ego agent's solves of GTP-vs-GTP receding
episodes once (each solve's scene and warm start, pickled), then replays them in a
process of whichever checkout runs it: every solve ``--reps`` times, the process's path
store emptied at each episode's first solve, and the least CPU time (``time.thread_time``)
of each solve kept, beside a CPU-time yardstick (one batched 256 x 256 payoff)::

    python benchmarks/replay_solves.py record --first-seed 31000 --episodes 10 --out games.pkl
    for i in 1 2 3 4 5 6; do  # alternate the checkouts (PYTHONPATH picks the package's)
      PYTHONPATH=../before taskset -c 1 python benchmarks/replay_solves.py time games.pkl --label A
      taskset -c 1 python benchmarks/replay_solves.py time games.pkl --label B
    done

Each ``time`` run prints one JSON line (label, CPU model, yardstick, warm median, p95 and
sum, cold median and sum [ms]); the median of the pairwise B/A ratios is the figure to
quote. A recording holds the solver's own objects (scenes, equilibria): replay it with
versions whose ``Scene`` and ``Equilibrium`` are the same. The solver's defaults were
tuned on in-play seeds 0-99 and 31000-31019: record a fresh range for a held-out figure.
"""

from __future__ import annotations

import argparse
import json
import pickle
import sys
import time
from pathlib import Path

import numpy as np

import agents.gtp.game as game_module
from agents import solve
from gtp_env.io import atomic_path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_play import play  # noqa: E402 (sibling scripts)
from machine import cpu_model  # noqa: E402


def record(first_seed: int, episodes: int) -> list[tuple]:
    """``(seed, scene, warm start or None)`` of each of the ego agent's solves in GTP-vs-GTP
    receding episodes from ``first_seed`` (``bench_play.play``'s episodes: the warm start of
    a solve is the agent's previous equilibrium of the episode)."""
    games, last = [], {}
    for r in play(episodes, first_seed, progress=False):
        if r["agent"] == "ego":
            games.append((r["seed"], r["scene"], None if r["cold"] else last[r["seed"]]))
            last[r["seed"]] = r["eq"]
    return games


def replay(games: list[tuple], reps: int) -> np.ndarray:
    """The least CPU time [ms] of each solve over ``reps`` replays of ``games``."""
    best = np.full(len(games), np.inf)
    for _ in range(reps):
        last = None
        for i, (seed, scene, warm) in enumerate(games):
            if seed != last:  # each episode starts from an empty path store, as it was played
                game_module._STORES.clear()
                last = seed
            t0 = time.thread_time()
            solve(scene, warm_start=warm)
            best[i] = min(best[i], 1e3 * (time.thread_time() - t0))
    return best


def summary(games: list[tuple], ms: np.ndarray, label: str, yard_ms: float) -> dict:
    cold = np.array([w is None for _, _, w in games])
    warm = ms[~cold]
    return {
        "label": label,
        "cpu": cpu_model(),
        "yardstick_cpu_ms": round(yard_ms, 2),
        "solves": int(len(ms)),
        "warm_median_ms": round(float(np.median(warm)), 3) if warm.size else None,
        "warm_p95_ms": round(float(np.percentile(warm, 95)), 3) if warm.size else None,
        "warm_sum_ms": round(float(warm.sum()), 1),
        "cold_median_ms": round(float(np.median(ms[cold])), 3) if cold.any() else None,
        "cold_sum_ms": round(float(ms[cold].sum()), 1),
    }


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("record", help="play the episodes and save the ego agent's solves")
    r.add_argument("--first-seed", type=int, default=31000)
    r.add_argument("--episodes", type=int, default=10)
    r.add_argument("--out", required=True, help="the recording (a pickle)")
    t = sub.add_parser("time", help="replay a recording and print its timings as JSON")
    t.add_argument("recording")
    t.add_argument("--reps", type=int, default=2, help="replays; each solve's least time is kept")
    t.add_argument("--label", default="", help="a name for this checkout in the output")
    args = p.parse_args(argv)
    if args.command == "record":
        if args.episodes < 1:
            p.error(f"--episodes must be >= 1, got {args.episodes}")
        games = record(args.first_seed, args.episodes)
        with atomic_path(args.out) as tmp, open(tmp, "wb") as fh:
            pickle.dump(games, fh)
        print(f"recorded {len(games)} solves of {args.episodes} episodes to {args.out}")
        return
    if args.reps < 1:
        p.error(f"--reps must be >= 1, got {args.reps}")
    try:
        with open(args.recording, "rb") as fh:
            games = pickle.load(fh)
    except (OSError, pickle.UnpicklingError, AttributeError, EOFError) as err:
        p.error(f"cannot read the recording {args.recording!r}: {err}")
    from convergence import payoff_yardstick  # noqa: PLC0415 (a sibling script, heavy)

    solve(games[0][1])  # the compiled kernels load outside the timing
    yard = payoff_yardstick(clock=time.thread_time) * 1e3
    ms = replay(games, args.reps)
    print(json.dumps(summary(games, ms, args.label, yard)))


if __name__ == "__main__":
    main()
