"""Benchmark: two solver settings side by side in play, episode by episode, CPU time.

GTP-UDrive against GTP-UDrive in the receding environment (as ``bench_play.py``), each
episode played once with settings A and once with settings B, in turn, in one process:
the pairing keeps the ratio B/A meaningful on a shared core whose speed drifts. The
process's store of fitted paths (:class:`agents.gtp.game.PathStore`) is emptied before
every episode, so that B does not reuse the fits of A's run of the same episode (without
that, two equal settings measure 0.74x). Each setting is a JSON object of
:class:`agents.SolverConfig` fields. Reported for the ego agent's solves, in CPU time
(``time.thread_time``) beside a CPU-time yardstick (one batched 256 x 256 payoff): warm
re-solves (median, p95, sum) and cold solves, and the share of games certified with
J <= 1e-3 (:func:`agents.equilibrium_gap`, ``--budget`` samples a player)::

    taskset -c 1 .venv/bin/python benchmarks/ab_play.py --b '{"warm_min_step": 0.04}' \\
        --first-seed 31000 --episodes 10

The solver's defaults were tuned on in-play seeds 0-99 and 31000-31019; 47000-, 53000-,
64000-, 72000- and 91000-91019 have been held-out ranges: give a fresh ``--first-seed``
for a held-out figure.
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

import agents.gtp.game as game_module
from agents import SolverConfig, equilibrium_gap, solve
from gtp_env.config import load_scenario
from gtp_env.model.scene import initial_scene

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_play import play  # noqa: E402 (sibling scripts)
from convergence import cpu_model, payoff_yardstick  # noqa: E402


def episode(seed: int, settings: dict) -> list[dict]:
    """The ego agent's solves of one GTP-vs-GTP receding episode under ``settings``
    (``bench_play.play``'s records), from an empty path store."""
    game_module._STORES.clear()  # every setting starts from the same empty store
    records = play(1, seed, solver=settings, progress=False)
    return [r for r in records if r["agent"] == "ego"]


def summary(records: list[dict], yard_ms: float) -> dict:
    warm = np.array([r["cpu_ms"] for r in records if not r["cold"]])
    cold = np.array([r["cpu_ms"] for r in records if r["cold"]])
    out = {
        "warm_n": int(warm.size),
        "warm_median_ms": float(np.median(warm)),
        "warm_p95_ms": float(np.percentile(warm, 95)),
        "warm_sum_s": float(warm.sum() / 1e3),
        "cold_median_ms": float(np.median(cold)),
        "warm_median_yardsticks": float(np.median(warm) / yard_ms),
    }
    if "J" in records[0]:
        for kind, sel in (("warm", False), ("cold", True)):
            js = [r["J"] for r in records if r["cold"] == sel]
            out[f"certified_{kind}"] = float(np.mean([j <= 1e-3 for j in js]))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--a", default="{}", help="settings A, JSON (default: the defaults)")
    p.add_argument("--b", required=True, help="settings B, JSON")
    p.add_argument("--first-seed", type=int, default=31000)
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--budget", type=int, default=2048, help="certificate samples (0: none)")
    args = p.parse_args()
    settings = {}
    for label, text in (("A", args.a), ("B", args.b)):
        try:
            settings[label] = json.loads(text)
            SolverConfig(**settings[label])
        except (json.JSONDecodeError, TypeError, ValueError) as err:
            p.error(f"--{label.lower()} {text!r}: not a JSON object of SolverConfig fields ({err})")
    if args.episodes < 1 or args.budget < 0:
        p.error("--episodes must be >= 1 and --budget >= 0")

    solve(initial_scene(load_scenario("default"), 0))  # compile outside the timings
    yard_ms = 1e3 * payoff_yardstick(clock=time.thread_time)
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, affinity "
          f"{len(os.sched_getaffinity(0))} core(s)")  # fmt: skip
    print(f"CPU yardstick: one batched 256 x 256 payoff {yard_ms:.1f} ms CPU")
    records = {"A": [], "B": []}
    seeds = range(args.first_seed, args.first_seed + args.episodes)
    for seed in tqdm(seeds, desc="episodes (A, then B)"):
        for label in "AB":
            records[label] += episode(seed, settings[label])
    if args.budget:
        for label in "AB":
            for r in tqdm(records[label], desc=f"certificates {label}"):
                r["J"] = equilibrium_gap(r["scene"], r["eq"].ego, r["eq"].opponent,
                                         budget=args.budget).J  # fmt: skip
    stats = {label: summary(records[label], yard_ms) for label in "AB"}
    for label in "AB":
        s = stats[label]
        cert = (f"; certified warm {100 * s['certified_warm']:.1f}%, cold "
                f"{100 * s['certified_cold']:.1f}%" if args.budget else "")  # fmt: skip
        print(f"{label} {json.dumps(settings[label])}: warm re-solves (n={s['warm_n']}) median "
              f"{s['warm_median_ms']:.2f} ms CPU ({s['warm_median_yardsticks']:.3f} yardsticks), "
              f"p95 {s['warm_p95_ms']:.2f}, sum {s['warm_sum_s']:.2f} s; cold median "
              f"{s['cold_median_ms']:.2f} ms{cert}")  # fmt: skip
    a, b = stats["A"], stats["B"]
    print(f"B / A: warm median {b['warm_median_ms'] / a['warm_median_ms']:.3f}, warm sum "
          f"{b['warm_sum_s'] / a['warm_sum_s']:.3f}, cold median "
          f"{b['cold_median_ms'] / a['cold_median_ms']:.3f}")  # fmt: skip


if __name__ == "__main__":
    main()
