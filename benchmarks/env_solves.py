"""Benchmark: where the receding env's time goes with a ``gtp`` opponent and a random ego.

The env of issue 19's rate target (``gymnasium.make("gtp_env/UnprotectedLeftTurn-v0",
opponent="gtp")``, a uniform random action every 0.5 s) is stepped for ``--seconds`` of
wall time, pinned to whatever core ``taskset`` gives it. Printed, beside a same-run CPU
yardstick (one batched 256 x 256 payoff, ``benchmarks/convergence.py``):

- the env's steps per CPU second and the share of its CPU time in the opponent's solves;
- the solves (one a step): cold (an episode's first) and warm, and of these the ones in
  which the shifted last equilibrium held and the ones in which a player moved, each
  with its count, median and total CPU time;
- the warm solves by the state of the crossing: neither car through the conflict zone
  yet, the opponent through, the ego through (from the executed trajectories,
  :func:`gtp_env.model.payoff.in_conflict_zone`), and those the opponent solved alone,
  its game come apart (``warm_alone``, :mod:`agents.gtp.decoupling`);
- with ``--coupling N``: in each state after a car is through, whether either player's
  payoff still depends on the other's strategy, on N x N random strategies of both (one
  in three with no wait), exactly (the same float for every strategy of the other).

A solve's time is the opponent agent's ``act`` (its solve and the action's mapping), by
``time.thread_time``: waits for a shared core do not count. ``--out`` writes the
figures as JSON (atomically).

::

    taskset -c 1 python benchmarks/env_solves.py --seconds 20 --seed 0 --coupling 48
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import gymnasium
import numpy as np

import gtp_env  # noqa: F401 (registers the envs)
from gtp_env.io import atomic_path
from gtp_env.model.payoff import in_conflict_zone, payoff_matrix
from gtp_env.model.scene import rollout_agent
from gtp_env.model.strategy import TAU, agent_bounds

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_play import random_ego_loop  # noqa: E402 (a sibling script)
from convergence import payoff_yardstick  # noqa: E402
from machine import cpu_model, usable_cpus  # noqa: E402

STATES = ("neither through", "opponent through", "ego through", "both through")
"""The crossing's state when a solve starts (a car is through once it has entered and left
the conflict zone)."""


def crossing_state(par, cfg) -> str:
    """The :data:`STATES` entry of the parallel env ``par`` now."""
    through = {}
    for agent, traj in par.trajectories().items():
        inside = in_conflict_zone(traj, cfg)[0]
        through[agent] = bool(inside.any() and not inside[-1])
    return STATES[through["opponent"] + 2 * through["ego"]]


def coupled(scene, n: int, rng: np.random.Generator) -> dict[str, bool]:
    """Whether each player's payoff depends on the other's strategy, on n x n random
    strategies of both (exactly: any two different floats count)."""
    cfg = scene.config
    strategies = {}
    for agent in ("ego", "opponent"):
        low, high = agent_bounds(cfg, agent)
        s = rng.uniform(low, high, (n, 6))
        s[::3, TAU] = 0.0  # a third go without a wait
        strategies[agent] = s
    pay = payoff_matrix(
        rollout_agent(scene, "ego", strategies["ego"]),
        rollout_agent(scene, "opponent", strategies["opponent"]),
        cfg,
    )
    return {
        "ego": bool(np.any(pay.ego.Q != pay.ego.Q[:, :1])),
        "opponent": bool(np.any(pay.opponent.Q != pay.opponent.Q[:1, :])),
    }


def run(seconds: float, seed: int, coupling: int) -> dict:
    """Step the env for ``seconds`` (module docstring); the raw figures."""
    env = gymnasium.make("gtp_env/UnprotectedLeftTurn-v0", opponent="gtp")
    par, opponent = env.unwrapped.par, env.unwrapped.opponent
    check_rng = np.random.default_rng(seed + 1)
    solves: list[dict] = []
    act = opponent.act
    excluded = [0.0]  # the states' and the coupling checks' CPU time, not the env's

    def timed_act(observation, info):
        c = time.thread_time()
        state = crossing_state(par, par.cfg)
        if solves:  # (the first solve is the warm-up step's, outside the timing)
            excluded[0] += time.thread_time() - c
        warm = opponent.last_equilibrium is not None
        t0 = time.thread_time()
        out = act(observation, info)
        ms = (time.thread_time() - t0) * 1e3
        eq_info = opponent.last_equilibrium.info
        solves.append(
            {
                "ms": ms,
                "warm": warm,
                "held": bool(eq_info.get("held")),
                "alone": bool(eq_info.get("alone")),
                "state": state,
            }
        )
        return out

    checks = {s: {"states": 0, "ego": 0, "opponent": 0} for s in STATES[1:]}

    def check_coupling():
        c = time.thread_time()
        state = crossing_state(par, par.cfg)
        if state != STATES[0]:
            dep = coupled(par.scene, coupling, check_rng)
            checks[state]["states"] += 1
            checks[state]["ego"] += dep["ego"]
            checks[state]["opponent"] += dep["opponent"]
        excluded[0] += time.thread_time() - c

    opponent.act = timed_act
    loop = random_ego_loop(env, seconds, seed, check_coupling if coupling else None)
    solves[:] = solves[1:]  # the warm-up step's solve, outside the timing
    cpu = loop["cpu_s"] - excluded[0]
    return {
        "steps": loop["steps"],
        "episodes": loop["episodes"],
        "cpu_s": cpu,
        "solves": solves,
        "coupling": checks,
    }


def summary(res: dict) -> dict:
    """Counts, medians and sums [ms] of the solves by kind and by crossing state."""
    solves = res["solves"]

    def group(rows: list[dict]) -> dict:
        ms = np.array([r["ms"] for r in rows])
        if not len(ms):
            return {"n": 0}
        return {"n": len(ms), "median_ms": float(np.median(ms)), "sum_s": float(ms.sum() / 1e3)}

    warm = [r for r in solves if r["warm"]]
    return {
        "cold": group([r for r in solves if not r["warm"]]),
        "warm": group(warm),
        "warm_held": group([r for r in warm if r["held"]]),
        "warm_moved": group([r for r in warm if not r["held"]]),
        "warm_by_state": {s: group([r for r in warm if r["state"] == s]) for s in STATES},
        "warm_alone": group([r for r in warm if r.get("alone")]),
        "solve_share": float(sum(r["ms"] for r in solves) / 1e3 / res["cpu_s"]),
        "steps_per_cpu_s": res["steps"] / res["cpu_s"],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="benchmarks/env_solves.py", description=__doc__.split("\n\n")[0]
    )
    p.add_argument("--seconds", type=float, default=20.0, help="wall time stepping the env [s]")
    p.add_argument("--seed", type=int, default=0, help="first episode's seed (then +1 each)")
    p.add_argument("--coupling", type=int, default=0, help="N: check N x N strategies a state")
    p.add_argument("--out", default=None, help="write the figures as JSON here")
    a = p.parse_args(argv)
    if not a.seconds > 0 or a.seed < 0 or a.coupling < 0:
        p.error(
            f"--seconds > 0, --seed >= 0, --coupling >= 0; got {a.seconds}, {a.seed}, {a.coupling}"
        )
    print(f"machine: {cpu_model()}, {usable_cpus()} usable CPU(s)")
    yard = payoff_yardstick(clock=time.thread_time) * 1e3
    print(f"CPU yardstick: {yard:.1f} ms (one batched 256 x 256 payoff)")
    res = run(a.seconds, a.seed, a.coupling)
    s = summary(res)
    print(
        f"env: {res['steps']} steps, {res['episodes']} episodes, {s['steps_per_cpu_s']:.1f} "
        f"steps per CPU s ({s['steps_per_cpu_s'] * yard / 1e3:.1f} per yardstick); the "
        f"opponent's solves {s['solve_share']:.1%} of the CPU time"
    )
    for kind in ("cold", "warm", "warm_held", "warm_moved", "warm_alone"):
        g = s[kind]
        if g["n"]:
            print(
                f"  {kind:10s} n {g['n']:5d}  median {g['median_ms']:6.2f} ms  sum {g['sum_s']:6.2f} s"
            )
    print("warm solves by the crossing's state:")
    for state, g in s["warm_by_state"].items():
        if g["n"]:
            print(
                f"  {state:16s} n {g['n']:5d}  median {g['median_ms']:6.2f} ms  sum {g['sum_s']:6.2f} s"
            )
    if a.coupling:
        print(f"coupling ({a.coupling} x {a.coupling} random strategies a state):")
        for state, c in res["coupling"].items():
            if c["states"]:
                print(
                    f"  {state:16s} {c['states']} states: the ego's payoff depends on the "
                    f"opponent's strategy in {c['ego']}, the opponent's on the ego's in {c['opponent']}"
                )
    if a.out:
        doc = {"cpu": cpu_model(), "yardstick_ms": yard, "args": vars(a), **res, "summary": s}
        with atomic_path(a.out) as tmp:
            Path(tmp).write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
