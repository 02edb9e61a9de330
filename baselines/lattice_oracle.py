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
``--save`` writes the payoff table (:func:`payoff_table`'s arrays: ``obs``, ``Q``,
``collision``, the other car's ``opponent_Q`` and ``opponent_safety_zone`` per row,
``opponent_action``, ``reference_Q``, ``seeds``, ``lattice``) atomically, the input of
:mod:`baselines.table_bandit` and :mod:`baselines.table_play`.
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
from tqdm.auto import tqdm

DISCRETE_ONE_SHOT = "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0"


class _Unsolved:
    """The opponent of a table built from known answers alone: a scene without one is an error."""

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, observation: Any, info: dict[str, Any]) -> Any:
        raise KeyError(f"no known opponent answer for the scene of {info['scene']!r}")


def opponent_agent(text: str) -> Any:
    """The opponent of a table: a registered name, a shipped model's alias (``ppo``,
    ``sac``: their one-shot opponent-role models) or a model file, as the tournament
    resolves them (:func:`agents.resolve.resolve_agent`)."""
    from agents.resolve import build_agent, resolve_agent

    return build_agent(resolve_agent(text, "opponent", "one_shot"))


def _table_worker(
    job: tuple[list[int], Any, str | None, str | None, dict[str, Any] | None],
) -> tuple[np.ndarray, ...]:
    """``(seeds, lattice, opponent, reference, known)``: first observations, Q and collision
    per row, the opponent's answer and the reference's Q per scene, the opponent's Q and
    safety-zone penalty per row."""
    seeds, lattice, opponent, reference, known = job
    import torch

    torch.set_num_threads(1)
    import gymnasium

    import gtp_env
    from agents.cached import CachedAgent, scene_key
    from baselines.tournament_play import play_episode
    from gtp_env.registry import make_agent

    # one answer per scene, replayed for every row
    opp = CachedAgent(_Unsolved() if opponent is None else opponent_agent(opponent), known)
    env = gymnasium.make(DISCRETE_ONE_SHOT, opponent=opp, lattice=lattice).unwrapped
    par = gtp_env.parallel_env(mode="one_shot")  # the reference plays continuous strategies
    ref = None if reference is None else make_agent(reference)
    n_rows = env.action_space.n
    obs = np.empty((len(seeds), *env.observation_space.shape), np.float32)
    q = np.empty((len(seeds), n_rows))
    collision = np.zeros((len(seeds), n_rows), bool)
    q_other = np.empty((len(seeds), n_rows))
    zone_other = np.empty((len(seeds), n_rows))
    answer = np.empty((len(seeds), 6))
    q_ref = np.full(len(seeds), np.nan)
    for i, seed in enumerate(seeds):
        for k in range(n_rows):
            o, info = env.reset(seed=seed)
            if k == 0:
                obs[i] = o
                key = scene_key({**info, "agent": "opponent"})
            _, _, _, _, info = env.step(k)
            q[i, k] = info["payoff_terms"]["Q"]
            collision[i, k] = info["collision"]
            other = env.par.payoff_terms("opponent")
            q_other[i, k] = other["Q"]
            zone_other[i, k] = other["safety_zone"]  # the ego inside the other car's zone
        answer[i] = opp.table[key]
        if ref is not None:
            q_ref[i] = play_episode(par, ref, opp, seed)["metrics"]["Q_ego"]
    return obs, q, collision, answer, q_ref, q_other, zone_other


CHUNK = 50
"""Scenes per worker job (the progress bar's step)."""
TABLE_KEYS = (
    "obs",
    "Q",
    "collision",
    "opponent_action",
    "reference_Q",
    "opponent_Q",
    "opponent_safety_zone",
)
"""The per-scene arrays of a payoff table, in the workers' order (and ``seeds``)."""


def payoff_table(
    seeds: Sequence[int],
    lattice: Any = None,
    opponent: str | None = "gtp",
    reference: str | None = "gtp",
    processes: int = 2,
    known: dict[str, Any] | None = None,
    progress: bool = False,
) -> dict[str, np.ndarray]:
    """Q of every lattice row of the ego against ``opponent``'s answer, scene by scene.

    Args:
        seeds: scene seeds.
        lattice: the env's ``lattice=`` specification (:mod:`gtp_env.envs.lattice`).
        opponent: a deterministic agent (its one-shot answer is cached per scene): a
            registered name, a shipped model's alias or a model file
            (:func:`opponent_agent`), or None to play ``known`` answers only.
        reference: a registered agent played as the ego on the same scenes, or None
            (``reference_Q`` is then NaN).
        processes: worker processes (``spawn``), one torch thread each.
        known: the opponent's answers already solved, ``{scene_key: action}`` (a run's
            ``opponent_cache.json``, :class:`agents.cached.CachedAgent`'s table).
        progress: a progress bar (tqdm) over the scenes.

    Returns:
        ``{"seeds", "obs" (N, 16) float32, "Q" (N, K), "collision" (N, K) bool,
        "opponent_action" (N, 6), "reference_Q" (N,), "opponent_Q" and
        "opponent_safety_zone" (N, K): the other car's Q and its safety-zone penalty (eq. 15)
        against each row, "lattice"}`` (the lattice spec as a JSON string, 0-d).

    Raises:
        ValueError: no seed, ``processes`` < 1, or neither an opponent nor known answers.
        KeyError: with ``opponent=None``, a scene without a known answer.
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("payoff_table needs at least one scene seed")
    if processes < 1:
        raise ValueError(f"processes must be >= 1, got {processes!r}")
    if opponent is None and not known:
        raise ValueError("payoff_table needs an opponent or its known answers")
    chunks = [seeds[i : i + CHUNK] for i in range(0, len(seeds), CHUNK)]
    jobs = [(c, lattice, opponent, reference, known) for c in chunks]
    bar = tqdm(total=len(seeds), unit="scene", disable=not progress, desc="payoff table")
    parts = []
    if processes == 1 or len(jobs) == 1:
        for job in jobs:
            parts.append(_table_worker(job))
            bar.update(len(job[0]))
    else:
        with multiprocessing.get_context("spawn").Pool(min(processes, len(jobs))) as pool:
            for job, part in zip(jobs, pool.imap(_table_worker, jobs), strict=True):
                parts.append(part)
                bar.update(len(job[0]))
    bar.close()
    table: dict[str, np.ndarray] = {
        "seeds": np.asarray(seeds),
        "lattice": np.asarray(json.dumps(lattice)),
    }
    for j, key in enumerate(TABLE_KEYS):
        table[key] = np.concatenate([part[j] for part in parts])
    return table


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
        "rows_with_a_collision": float(np.mean(table["collision"])),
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
    p.add_argument(
        "--lattice-of", default=None, help="the lattice a discrete model (.zip) was trained on"
    )
    p.add_argument("--episodes", type=int, default=100, help="scenes (default 100)")
    p.add_argument(
        "--base-seed", type=int, default=777, help="base seed of the scenes (default 777)"
    )
    p.add_argument("--opponent", default="gtp")
    p.add_argument("--reference", default="gtp")
    p.add_argument("--processes", type=int, default=2)
    p.add_argument("--save", default=None, help="write the table here (.npz)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    try:
        lattice = None if a.lattice is None else json.loads(a.lattice)
    except json.JSONDecodeError as e:
        p.error(f"--lattice {a.lattice!r} is not JSON: {e}")
    if a.episodes < 1:
        p.error(f"--episodes must be >= 1, got {a.episodes}")
    if a.lattice_of is not None:
        if a.lattice is not None:
            p.error("give --lattice or --lattice-of, not both")
        from agents.sb3_agent import SB3Agent

        model = SB3Agent(a.lattice_of)
        if not model.discrete:
            p.error(f"--lattice-of {a.lattice_of}: a continuous model has no lattice")
        lattice = None if model.lattice_spec is None else {"ego": model.lattice_spec}
    try:
        table = payoff_table(
            heldout_seeds(a.episodes, 1, a.base_seed),
            lattice,
            a.opponent,
            a.reference,
            a.processes,
            progress=not a.no_progress,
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
