"""Held-out evaluation of a seeds series: every seed's final model on scenes no choice was made on.

::

    python -m baselines.heldout runs/h18/ppo_oneshot_vs_gtp_seeds.json --opponent gtp \\
        --reference gtp --episodes 100 --sets 2 --out runs/h18/heldout_ppo_oneshot_vs_gtp

The scenes are the tournament's (:func:`baselines.tournament.run_tournament`:
set ``k`` draws its scene seeds from ``SeedSequence([base_seed, k])``) with
``base_seed`` :data:`HELDOUT_BASE_SEED` (the README's tournament uses 0). Before
anything is played, :func:`check_disjoint` checks that none of these seeds is a
scene seed a run trained on (its ``scene_pool``, drawn from its training seed)
or was evaluated on during training (the checkpoint choice and the tuning used
those, :data:`baselines.train.EVAL_SEED0` on); a run without a scene pool draws
every training scene from its environment's random stream, not from a seed.

The tournament plays ``seed<k>`` (each run's final ``model.zip``) and the
``--reference`` agents as egos against ``--opponent``; ``heldout.json`` in
``--out`` gathers, per training seed, the mean payoff ``Q``, best-response
gap, collision rate, stop rate, clear time and ``cleared`` (the share of
episodes in which the ego left the conflict zone before the episode's end,
without a collision: the receding target), and their median over the
training seeds, next to the references'.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from baselines.run_folder import write_json

HELDOUT_BASE_SEED = 18
"""Base seed of the held-out scenes (the tournament's scene rule; the README's tournament
uses base seed 0)."""
REPORTED = ("Q_ego", "br_gap", "collision", "safety_violation", "stop", "clear_time", "Q_opponent")
"""The tournament metrics ``heldout.json`` gathers per training seed."""
METRICS = (*REPORTED, "cleared")
"""Those and the cleared share (:func:`cleared_rate`)."""


def heldout_seeds(episodes: int, sets: int, base_seed: int = HELDOUT_BASE_SEED) -> list[int]:
    """The scene seeds of the held-out tournament (all sets)."""
    return [
        int(s)
        for k in range(sets)
        for s in np.random.SeedSequence([base_seed, k]).generate_state(episodes).tolist()
    ]


def run_scene_seeds(run_dir: str | Path) -> set[int]:
    """The scene seeds a training run used: its scene pool, its evaluation episodes and, for
    a shielded run (:mod:`baselines.safety_critic`), its critic's scenes."""
    from baselines.train import EVAL_SEED0

    run_dir = Path(run_dir)
    args = yaml.safe_load((run_dir / "args.yml").read_text())
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    entry = next(iter(config.values()))
    seeds = set(range(EVAL_SEED0, EVAL_SEED0 + int(entry.get("n_eval_episodes", 20))))
    pool = entry.get("scene_pool")
    if pool:
        rng = np.random.default_rng(int(args["seed"]))
        seeds |= {int(s) for s in rng.integers(0, 2**31 - 1, int(pool))}
    critic = run_dir / "critic.json"  # a shielded run's critic scenes (baselines.safety_critic)
    if critic.is_file():
        seeds |= {int(s) for s in json.loads(critic.read_text())["scene_seeds"]}
    return seeds


def check_disjoint(run_dirs: Sequence[str | Path], scene_seeds: Sequence[int]) -> None:
    """Raise ValueError naming the run and the shared seeds if a held-out scene seed was
    used by a training run."""
    held = set(scene_seeds)
    for run in run_dirs:
        shared = held & run_scene_seeds(run)
        if shared:
            raise ValueError(
                f"held-out scene seeds {sorted(shared)[:5]} were used by the run {run}; "
                f"choose another --base-seed"
            )


def cleared_rate(episodes_csv: str | Path, censor: float) -> dict[str, float]:
    """Per ego: the share of its episodes with ``clear_time < censor`` [s] and no collision."""
    counts: dict[str, list[int]] = {}
    with open(episodes_csv, newline="") as fh:
        for row in csv.DictReader(fh):
            ok = float(row["clear_time"]) < censor - 1e-9 and float(row["collision"]) == 0.0
            counts.setdefault(row["ego"], []).append(int(ok))
    return {ego: float(np.mean(v)) for ego, v in counts.items()}


def evaluate_series(
    manifest_path: str | Path,
    opponent: str,
    out_dir: str | Path,
    *,
    references: Sequence[str] = (),
    episodes: int = 100,
    sets: int = 2,
    base_seed: int = HELDOUT_BASE_SEED,
    workers: int = 1,
    progress: bool = True,
) -> dict[str, Any]:
    """Play each seed's final model and the references against ``opponent`` on the
    held-out scenes; write and return ``heldout.json`` (module docstring)."""
    from baselines.tournament import run_tournament

    manifest = json.loads(Path(manifest_path).read_text())
    runs = {f"seed{s}": Path(r["run_dir"]) for s, r in manifest["seeds"].items()}
    check_disjoint(list(runs.values()), heldout_seeds(episodes, sets, base_seed))
    mode = "receding" if "receding" in manifest["name"] else "one_shot"
    egos = [f"{label}={run / 'model.zip'}" for label, run in runs.items()] + list(references)
    result = run_tournament(
        egos,
        [opponent],
        episodes=episodes,
        seeds=sets,
        out_dir=out_dir,
        mode=mode,
        base_seed=base_seed,
        workers=workers,
        progress=progress,
    )
    from gtp_env.config import load_scenario

    t = load_scenario("default").time
    censor = t.episode_duration if mode == "receding" else t.horizon
    cleared = cleared_rate(Path(out_dir) / "episodes.csv", censor)
    rows = {r["ego"]: r | {"cleared": cleared[r["ego"]]} for r in result["rows"]}
    per_seed = {
        label: {m: rows[label][m] for m in METRICS} | {"run_dir": str(runs[label])}
        for label in runs
    }
    doc = {
        "series": manifest["name"],
        "opponent": opponent,
        "mode": mode,
        "episodes_per_set": episodes,
        "sets": sets,
        "base_seed": base_seed,
        "scenes": "tournament scene seeds SeedSequence([base_seed, k]), k < sets; "
        "disjoint from every run's scene pool and evaluation scenes (checked)",
        "per_seed": per_seed,
        "median_over_seeds": {m: _median([v[m] for v in per_seed.values()]) for m in METRICS},
        "chosen_seed": manifest.get("chosen_seed"),
        "references": {
            ref.split("=")[0]: {m: rows[ref.split("=")[0]][m] for m in METRICS}
            for ref in references
        },
        "wall_time_s": round(result["wall_time_s"], 1),
    }
    write_json(Path(out_dir) / "heldout.json", doc)
    return doc


def _median(values: Sequence[float]) -> float:
    """The median of the finite values (NaN if none: the gap in receding mode)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(np.median(v)) if v.size else float("nan")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m baselines.heldout", description=__doc__.split("\n")[0]
    )
    p.add_argument("manifest", help="a seeds manifest (<out>/<name>_seeds.json)")
    p.add_argument("--opponent", required=True)
    p.add_argument("--reference", default="", help="comma-separated reference egos (e.g. gtp)")
    p.add_argument("--episodes", type=int, default=100, help="scenes per set")
    p.add_argument("--sets", type=int, default=2, help="sets of scenes (the CIs are over them)")
    p.add_argument("--base-seed", type=int, default=HELDOUT_BASE_SEED)
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    refs = [r for r in a.reference.split(",") if r]
    try:
        doc = evaluate_series(
            a.manifest,
            a.opponent,
            a.out,
            references=refs,
            episodes=a.episodes,
            sets=a.sets,
            base_seed=a.base_seed,
            workers=a.workers,
        )
    except (ValueError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(
        json.dumps({"median_over_seeds": doc["median_over_seeds"], **doc["references"]}, indent=1)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
