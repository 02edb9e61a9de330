"""The best a one-shot lattice can do against a fixed opponent, scene by scene.

In one-shot mode the answer of a deterministic opponent (``gtp``: its first decision
depends on the scene alone) is fixed per scene, so each row of the ego's lattice can be
played against it and the scene's best row found. The mean Q of those best rows (the
lattice's *oracle*) next to a reference ego's on the same scenes (GTP-UDrive's own, by
default) is the best any learner choosing rows of that lattice can reach; issue 18's
one-shot target asks for within 10% of GTP-UDrive's mean Q and a best-response gap of at
most 0.02.

::

    python -m baselines.lattice_oracle --episodes 300 --base-seed 777 \\
        --lattice '{"ego": {"waypoints": [[0.4, 3.9, -4.5, 5.8]], "v_c": [4, 8, 13], "tau": [0]}}' \\
        --save runs/oracle/tables.npz

Scenes follow the tournament's rule (:func:`baselines.heldout.heldout_seeds`, one set).
``--save`` writes the payoff table (``obs`` (N, 16), ``Q`` (N, K), ``seeds``,
``reference_Q``) atomically, the input of :mod:`baselines.table_bandit`.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

DISCRETE_ONE_SHOT = "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0"


def _table_worker(
    job: tuple[list[int], Any, str, str],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(seeds, lattice, opponent, reference)``: first observations, Q per row, reference Q."""
    seeds, lattice, opponent, reference = job
    import torch

    torch.set_num_threads(1)
    import gymnasium

    import gtp_env
    from agents.cached import CachedAgent
    from baselines.tournament_play import play_episode
    from gtp_env.registry import make_agent

    opp = CachedAgent(make_agent(opponent))  # one answer per scene, replayed for every row
    env = gymnasium.make(DISCRETE_ONE_SHOT, opponent=opp, lattice=lattice).unwrapped
    par = gtp_env.parallel_env(mode="one_shot")  # the reference plays continuous strategies
    ref = make_agent(reference)
    n_rows = env.action_space.n
    obs = np.empty((len(seeds), *env.observation_space.shape), np.float32)
    q = np.empty((len(seeds), n_rows))
    q_ref = np.empty(len(seeds))
    for i, seed in enumerate(seeds):
        for k in range(n_rows):
            o, _ = env.reset(seed=seed)
            if k == 0:
                obs[i] = o
            _, _, _, _, info = env.step(k)
            q[i, k] = info["payoff_terms"]["Q"]
        q_ref[i] = play_episode(par, ref, opp, seed)["metrics"]["Q_ego"]
    return obs, q, q_ref


def payoff_table(
    seeds: Sequence[int],
    lattice: Any = None,
    opponent: str = "gtp",
    reference: str = "gtp",
    processes: int = 2,
) -> dict[str, np.ndarray]:
    """Q of every lattice row of the ego against ``opponent``'s answer, scene by scene.

    Args:
        seeds: scene seeds.
        lattice: the env's ``lattice=`` specification (:mod:`gtp_env.envs.lattice`).
        opponent: a registered deterministic agent (its one-shot answer is cached per scene).
        reference: a registered agent played as the ego on the same scenes.
        processes: worker processes (``spawn``), one torch thread each.

    Returns:
        ``{"seeds", "obs" (N, 16) float32, "Q" (N, K), "reference_Q" (N,)}``.
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("payoff_table needs at least one scene seed")
    if processes < 1:
        raise ValueError(f"processes must be >= 1, got {processes!r}")
    chunks = [seeds[i::processes] for i in range(processes) if seeds[i::processes]]
    jobs = [(c, lattice, opponent, reference) for c in chunks]
    if len(jobs) == 1:
        parts = [_table_worker(jobs[0])]
    else:
        with multiprocessing.get_context("spawn").Pool(len(jobs)) as pool:
            parts = pool.map(_table_worker, jobs)
    n = len(seeds)
    obs = np.empty((n, *parts[0][0].shape[1:]), np.float32)
    q = np.empty((n, parts[0][1].shape[1]))
    q_ref = np.empty(n)
    for i, (o, qq, r) in enumerate(parts):  # chunk i holds seeds i, i + p, i + 2p, ...
        obs[i :: len(jobs)], q[i :: len(jobs)], q_ref[i :: len(jobs)] = o, qq, r
    return {"seeds": np.asarray(seeds), "obs": obs, "Q": q, "reference_Q": q_ref}


def oracle_summary(table: dict[str, np.ndarray]) -> dict[str, float]:
    """The lattice's best rows against the reference: mean Q, ratio and gap."""
    best = table["Q"].min(axis=1)
    ref = table["reference_Q"]
    return {
        "scenes": int(len(best)),
        "rows": int(table["Q"].shape[1]),
        "oracle_Q": float(best.mean()),
        "reference_Q": float(ref.mean()),
        "ratio": float(best.mean() / ref.mean()),
        "gap": float((best - ref).mean()),
        "rows_with_a_collision_sized_Q": float(np.mean(table["Q"] > 50.0)),
    }


def save_table(table: dict[str, np.ndarray], path: str | Path) -> None:
    """Write the table as ``.npz``, atomically."""
    from gtp_env.io import atomic_path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **table)


def main(argv: Sequence[str] | None = None) -> int:
    from baselines.heldout import heldout_seeds

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--lattice", default=None, help="the env's lattice= spec, as JSON (default lattice)"
    )
    p.add_argument("--episodes", type=int, default=100, help="scenes (default 100)")
    p.add_argument(
        "--base-seed", type=int, default=777, help="base seed of the scenes (default 777)"
    )
    p.add_argument("--opponent", default="gtp")
    p.add_argument("--reference", default="gtp")
    p.add_argument("--processes", type=int, default=2)
    p.add_argument("--save", default=None, help="write the table here (.npz)")
    a = p.parse_args(argv)
    try:
        lattice = None if a.lattice is None else json.loads(a.lattice)
    except json.JSONDecodeError as e:
        p.error(f"--lattice {a.lattice!r} is not JSON: {e}")
    if a.episodes < 1:
        p.error(f"--episodes must be >= 1, got {a.episodes}")
    try:
        table = payoff_table(
            heldout_seeds(a.episodes, 1, a.base_seed), lattice, a.opponent, a.reference, a.processes
        )
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(json.dumps(oracle_summary(table), indent=1))
    if a.save:
        save_table(table, a.save)
        print(f"wrote {a.save}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
