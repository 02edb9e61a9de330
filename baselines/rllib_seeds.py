"""Several training seeds of an RLlib pair, the documented choice among them, shipped.

::

    python -m baselines.rllib_seeds runs/a/rllib_ppo_receding_independent_seed0 \\
        runs/b/rllib_ppo_receding_independent_seed1 runs/c/rllib_ppo_receding_independent_seed2 \\
        --ship rllib_receding_independent

Each argument is a finished run folder of ``gtp-udrive train --backend rllib`` (or the
folder of a pair shipped before, which holds the same records beside its modules). They
must be one configuration (the same environment, policies and steps) and distinct seeds.

**[choice: median-seed]**, as :mod:`baselines.seeds`: the shipped pair is the seed whose
final evaluation is the median of the seeds' (never the best of many). Both cars learn, so
a pair's final evaluation is its last evaluation's mean ``-Q`` over the evaluation scenes
of the two cars together (the mean of ``results_ego`` and ``results_opponent``).

``--ship NAME`` writes ``models/NAME/``: the chosen seed's MultiRLModule and records
(:data:`RECORDS`), the manifest ``seeds.json`` and every seed's modules and records in
``seeds/seed<k>/`` (the modules are what ``gtp-udrive evaluate --training-seeds`` plays).
The folder is built beside the old one and swapped in at the end, so a failure leaves the
old one.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.resolve import SEEDS_SUBDIR
from agents.rllib_agent import modules_dir
from baselines.envs import env_short
from baselines.run_folder import write_json
from baselines.seeds import median_seed

RECORDS = (
    "args.yml",
    "config.yml",
    "command.txt",
    "summary.json",
    "progress.csv",
    "evaluations.npz",
    "evaluations.png",
)
"""A run's records shipped beside its modules (those that exist; ``stage1_*`` too)."""
SAME = ("env_id", "policies", "timesteps")
"""Arguments (``args.yml``) the seeds of one configuration share."""


def run_record(run: str | Path) -> dict[str, Any]:
    """One seed's figures: its folder, modules, seed, steps, wall time, steps/s and the
    final evaluation (module docstring), each car's, and the final collision share.

    Raises:
        FileNotFoundError: a record is missing (not a finished run).
        ValueError: the folder holds no RLlib modules.
    """
    run = Path(run).resolve()
    for name in ("args.yml", "summary.json", "evaluations.npz"):
        if not (run / name).is_file():
            raise FileNotFoundError(f"{run}: no {name}; not a finished RLlib training run")
    args = yaml.safe_load((run / "args.yml").read_text())
    summary = json.loads((run / "summary.json").read_text())
    ev = np.load(run / "evaluations.npz")
    ego, opp = ev["results_ego"][-1], ev["results_opponent"][-1]
    return {
        "run_dir": _relative(run),
        "modules_dir": _relative(modules_dir(run)),
        "seed": int(args["seed"]),
        "args": {k: args.get(k) for k in SAME},
        "num_timesteps": int(summary["num_timesteps"]),
        "learn_time_s": float(summary["learn_time_s"]),
        "steps_per_s": float(summary["steps_per_s"]),
        "eval_episodes": int(ego.size),
        "final_eval": float((ego.mean() + opp.mean()) / 2),
        "final_eval_ego": float(ego.mean()),
        "final_eval_opponent": float(opp.mean()),
        "final_eval_step": int(ev["timesteps"][-1]),
        "final_collision": float(ev["collision"][-1].mean()) if "collision" in ev.files else None,
    }


def _relative(path: Path) -> str:
    """``path`` relative to the working directory when inside it (as the SB3 manifests')."""
    try:
        return str(path.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def build_manifest(runs: Sequence[str | Path]) -> dict[str, Any]:
    """Every run's record by seed and the chosen seed (module docstring).

    Raises:
        ValueError: no runs, a seed twice, or runs of different configurations.
    """
    if not runs:
        raise ValueError("no RLlib run folders given")
    records = [run_record(r) for r in runs]
    seeds = [r["seed"] for r in records]
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"each seed once: got seeds {seeds} from {[str(r) for r in runs]}")
    first = records[0]["args"]
    for r in records[1:]:
        if r["args"] != first:
            raise ValueError(
                f"{r['run_dir']}: arguments {r['args']} differ from {records[0]['run_dir']}'s "
                f"{first}; the seeds must be one configuration"
            )
    by_seed = {r["seed"]: r for r in sorted(records, key=lambda r: r["seed"])}
    chosen = median_seed(by_seed)
    return {
        "name": f"rllib_ppo_{env_short(first['env_id'])}_{first['policies']}",
        "backend": "rllib",
        **first,
        "seeds": {str(s): r for s, r in by_seed.items()},
        "final_eval_median": float(np.median([r["final_eval"] for r in records])),
        "chosen_seed": chosen,
        "chosen_rule": "median seed by final evaluation (both cars' mean -Q; final modules)",
    }


def _copy_modules(src: Path, dst: Path) -> None:
    """The MultiRLModule files of ``src`` (its pickles, metadata and module subfolders)."""
    dst.mkdir(parents=True, exist_ok=True)
    for entry in src.iterdir():
        if entry.is_dir() and (entry / "metadata.json").is_file():
            shutil.copytree(entry, dst / entry.name)
        elif entry.suffix == ".pkl" or entry.name == "metadata.json":
            shutil.copyfile(entry, dst / entry.name)


def _copy_records(run: Path, dst: Path) -> None:
    """The records of ``run`` (:data:`RECORDS`, ``stage1_*``) that exist, into ``dst``."""
    for rec in [*RECORDS, *sorted(p.name for p in run.glob("stage1_*"))]:
        if (run / rec).is_file():
            shutil.copyfile(run / rec, dst / rec)


def ship(manifest: Mapping[str, Any], name: str, models_dir: str | Path = "models") -> Path:
    """Write ``models_dir/name/`` (module docstring); returns the folder."""
    target = Path(models_dir) / name
    fresh = target.with_name(f".{name}.partial")
    shutil.rmtree(fresh, ignore_errors=True)
    chosen = manifest["seeds"][str(manifest["chosen_seed"])]
    run = Path(chosen["run_dir"])
    _copy_modules(Path(chosen["modules_dir"]), fresh)
    _copy_records(run, fresh)
    for seed, record in manifest["seeds"].items():
        folder = fresh / SEEDS_SUBDIR / f"seed{seed}"
        _copy_modules(Path(record["modules_dir"]), folder)
        _copy_records(Path(record["run_dir"]), folder)
    write_json(fresh / "seeds.json", manifest)
    old = target.with_name(f".{name}.old")
    shutil.rmtree(old, ignore_errors=True)
    if target.exists():
        target.rename(old)
    fresh.rename(target)
    shutil.rmtree(old, ignore_errors=True)
    return target


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m baselines.rllib_seeds",
        description="several training seeds of an RLlib pair; choose the median seed",
    )
    p.add_argument("runs", nargs="+", help="finished run folders of train --backend rllib")
    p.add_argument("--ship", default=None, help="write models/<SHIP>/ (the chosen seed)")
    p.add_argument("--models", default="models", help="folder of the shipped models")
    a = p.parse_args(argv)
    try:
        manifest = build_manifest(a.runs)
        for seed, r in manifest["seeds"].items():
            print(
                f"seed {seed}: {r['num_timesteps']} steps, final -Q {r['final_eval']:.4f} "
                f"(ego {r['final_eval_ego']:.4f}, opponent {r['final_eval_opponent']:.4f})"
            )
        print(f"chosen seed {manifest['chosen_seed']} (median {manifest['final_eval_median']:.4f})")
        if a.ship:
            print(ship(manifest, a.ship, a.models))
    except (ValueError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
