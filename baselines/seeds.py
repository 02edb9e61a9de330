"""Several training seeds of one configuration, and the documented choice among them.

::

    python -m baselines.seeds --algo ppo --env oneshot --opponent gtp --seeds 0,1,2 --out runs/h18
    python -m baselines.seeds --algo ppo --env oneshot --opponent gtp --seeds 0,1,2 --out runs/h18 \\
        --ship ppo_oneshot_vs_gtp        # then copy the median seed into models/

One :func:`baselines.train.train` run per seed, one after the other (a seed whose
run folder ``<out>/<algo>_<env>_vs_<opponent>_seed<k>`` already finished with
at least ``--timesteps`` steps is kept, not retrained: an interrupted series
resumes where it stopped). After each seed the manifest
``<out>/<algo>_<env>_vs_<opponent>_seeds.json`` is rewritten (atomically): per
seed its run folder, steps, wall time, steps/s and evaluations (final and best,
mean ``-Q`` over the run's fixed evaluation scenes), and the chosen seed.

**[choice: median-seed]** The shipped model of a configuration is the **final**
``model.zip`` of the seed whose final evaluation is the median of the seeds'
(with an even count, the worse of the two middle ones; ties by seed):
a documented choice, never the best of many. Its held-out figures are measured
on scenes none of the seeds trained or was evaluated on (``models/README.md``).

``--ship NAME`` copies the chosen run into ``models/NAME.zip`` and
``models/NAME/`` (its records and curve), every seed's final model into
``models/NAME/seeds/seed<k>.zip`` (for ``gtp-udrive evaluate --training-seeds``), and
draws the learning curves of all seeds (:mod:`baselines.curves`) into
``models/NAME/curves.png``.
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

from baselines.envs import env_short, resolve_env_id
from baselines.hyperparams import opponent_key
from baselines.run_folder import write_json

RUN_RECORDS = (
    "config.yml",
    "args.yml",
    "command.txt",
    "summary.json",
    "evaluations.npz",
    "evaluations.png",
    "eval_clock.npz",
)
"""The files of a run folder copied next to a shipped model (those that exist)."""


def series_name(algo: str, env_id: str, opponent: str) -> str:
    """``<algo>_<env>_vs_<opponent>``: a configuration's name (run names add ``_seed<k>``)."""
    return f"{algo}_{env_short(resolve_env_id(env_id))}_vs_{opponent_key(opponent)}"


def parse_seeds(text: str) -> list[int]:
    """``"0,1,2"`` -> ``[0, 1, 2]``; the message names the bad value."""
    try:
        seeds = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise ValueError(
            f"--seeds must be comma-separated integers such as 0,1,2, got {text!r}"
        ) from None
    if not seeds or len(set(seeds)) != len(seeds) or min(seeds) < 0:
        raise ValueError(f"--seeds must be distinct integers >= 0, at least one, got {text!r}")
    return seeds


def run_record(run_dir: str | Path) -> dict[str, Any]:
    """A finished run's figures: steps, wall times [s], steps/s, evaluations (mean ``-Q``).

    Raises:
        FileNotFoundError: the folder has no ``summary.json`` or ``evaluations.npz``
            (a run that did not finish, or not a run folder).
    """
    run_dir = Path(run_dir)
    for name in ("summary.json", "evaluations.npz"):
        if not (run_dir / name).exists():
            raise FileNotFoundError(f"{run_dir}: no {name}; not a finished training run")
    summary = json.loads((run_dir / "summary.json").read_text())
    ev = np.load(run_dir / "evaluations.npz")
    means = ev["results"].mean(axis=1)
    best = int(np.argmax(means))
    return {
        "run_dir": str(run_dir),
        "num_timesteps": summary["num_timesteps"],
        "learn_time_s": summary["learn_time_s"],
        "precompute_time_s": summary.get("precompute_time_s", 0.0),
        "total_time_s": summary["total_time_s"],
        "steps_per_s": summary["steps_per_s"],
        "interrupted": summary.get("interrupted", False),
        "eval_episodes": int(ev["results"].shape[1]),
        "final_eval": float(means[-1]),
        "final_eval_step": int(ev["timesteps"][-1]),
        "best_eval": float(means[best]),
        "best_eval_step": int(ev["timesteps"][best]),
        # the curve's change over its last 20%: mean of the last tenth minus that of the
        # tenth before (in -Q; ~0 when flat)
        "last20_change": _last20_change(means),
    }


def _last20_change(means: np.ndarray) -> float:
    k = max(len(means) // 10, 1)
    if len(means) < 2 * k:
        return float("nan")
    return float(means[-k:].mean() - means[-2 * k : -k].mean())


def median_seed(records: Mapping[int, Mapping[str, Any]]) -> int:
    """The seed whose final evaluation is the median (module docstring: [choice: median-seed]).

    Raises:
        ValueError: no records.
    """
    if not records:
        raise ValueError("no finished seeds to choose from")
    ranked = sorted(records, key=lambda s: (-records[s]["final_eval"], s))
    return ranked[len(ranked) // 2]


def finished_run(out_dir: Path, name: str, seed: int, timesteps: int | None) -> Path | None:
    """The run folder of ``seed`` that finished (not interrupted) with at least
    ``timesteps`` steps (None: any), or None."""
    candidates = [out_dir / f"{name}_seed{seed}"] + sorted(out_dir.glob(f"{name}_seed{seed}_*"))
    for run in candidates:
        try:
            rec = run_record(run)
        except FileNotFoundError:
            continue
        if not rec["interrupted"] and (timesteps is None or rec["num_timesteps"] >= timesteps):
            return run
    return None


def run_seeds(
    algo: str,
    env_id: str,
    opponent: str,
    seeds: Sequence[int],
    out_dir: str | Path = "runs",
    timesteps: int | None = None,
    config: str | Path | None = None,
    progress: bool = True,
) -> dict[str, Any]:
    """Train (or keep) one run per seed and write the manifest; return it.

    Args:
        algo, env_id, opponent, config, progress: as :func:`baselines.train.train`.
        seeds: the training seeds, run in this order.
        out_dir: parent folder of the run folders and of the manifest.
        timesteps: steps per run (None: the config's ``n_timesteps``); a finished run
            with fewer steps is not reused.

    Returns:
        The manifest (also in ``<out>/<name>_seeds.json``).
    """
    from baselines.train import train

    out = Path(out_dir)
    name = series_name(algo, env_id, opponent)
    manifest_path = out / f"{name}_seeds.json"
    records: dict[int, dict[str, Any]] = {}
    for seed in seeds:
        run = finished_run(out, name, seed, timesteps)
        if run is None:
            run = train(
                algo,
                env_id,
                opponent,
                timesteps=timesteps,
                seed=seed,
                out_dir=out,
                config=config,
                progress=progress,
            )
        records[seed] = run_record(run)
        manifest = _manifest(algo, env_id, opponent, records)
        write_json(manifest_path, manifest)
        print(f"seed {seed}: {run} (final eval {records[seed]['final_eval']:.4f})", flush=True)
    return manifest


def _manifest(
    algo: str, env_id: str, opponent: str, records: Mapping[int, Mapping[str, Any]]
) -> dict[str, Any]:
    chosen = median_seed(records)
    finals = [r["final_eval"] for r in records.values()]
    return {
        "name": series_name(algo, env_id, opponent),
        "algo": algo,
        "env_id": resolve_env_id(env_id),
        "opponent": opponent,
        "seeds": {str(s): dict(r) for s, r in records.items()},
        "final_eval_median": float(np.median(finals)),
        "chosen_seed": chosen,
        "chosen_rule": "median seed by final evaluation (final model.zip)",
    }


def ship(
    manifest: Mapping[str, Any],
    ship_name: str,
    models_dir: str | Path = "models",
    reference_agent: str | None = None,
) -> Path:
    """Copy the chosen seed's final ``model.zip`` to ``models_dir/<ship_name>.zip``, its
    records and the seeds' manifest to ``models_dir/<ship_name>/``, every seed's model to
    ``models_dir/<ship_name>/seeds/`` (:func:`ship_training_seeds`), and draw every
    seed's learning curves into ``models_dir/<ship_name>/curves.png`` (with
    ``reference_agent``'s ``-Q`` on the same scenes, :func:`baselines.curves.scene_reference`);
    returns the zip."""
    from baselines.curves import plot_learning_curves, scene_reference

    models = Path(models_dir)
    chosen = manifest["seeds"][str(manifest["chosen_seed"])]
    run = Path(chosen["run_dir"])
    folder = models / ship_name
    folder.mkdir(parents=True, exist_ok=True)
    target = models / f"{ship_name}.zip"
    shutil.copyfile(run / "model.zip", target)
    for rec in RUN_RECORDS:
        if (run / rec).exists():
            shutil.copyfile(run / rec, folder / rec)
    write_json(folder / "seeds.json", manifest)
    ship_training_seeds(manifest, folder)
    runs = [Path(r["run_dir"]) for r in manifest["seeds"].values()]
    reference, label = None, "reference"
    if reference_agent:
        reference = scene_reference(runs[0], reference_agent)
        label = f"{reference_agent} as the ego, same scenes ({reference:.3f})"
    plot_learning_curves(runs, folder / "curves.png", manifest["name"], reference, label)
    return target


def ship_training_seeds(manifest: Mapping[str, Any], folder: str | Path) -> list[Path]:
    """Copy every seed's final ``model.zip`` of ``manifest`` to ``folder/seeds/seed<k>.zip``
    (:data:`agents.resolve.SEEDS_SUBDIR`: what ``gtp-udrive evaluate --training-seeds``
    plays), each atomically, and remove seed files of seeds the manifest does not list;
    returns the files."""
    from agents.resolve import SEEDS_SUBDIR

    seeds_dir = Path(folder) / SEEDS_SUBDIR
    seeds_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for seed, record in sorted(manifest["seeds"].items(), key=lambda kv: int(kv[0])):
        target = seeds_dir / f"seed{int(seed)}.zip"
        partial = target.with_suffix(".zip.partial")
        shutil.copyfile(Path(record["run_dir"]) / "model.zip", partial)
        partial.replace(target)
        written.append(target)
    for stale in set(seeds_dir.glob("seed*.zip")) - set(written):
        stale.unlink()
    return written


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m baselines.seeds",
        description="train one configuration with several seeds; choose the median seed",
    )
    p.add_argument("--algo", required=True, help="ppo, sac or dqn")
    p.add_argument("--env", dest="env_id", required=True, help="Gymnasium id or short name")
    p.add_argument("--opponent", default="nominal", help="opponent (as gtp-udrive train)")
    p.add_argument("--seeds", default="0,1,2", help="comma-separated training seeds")
    p.add_argument("--out", dest="out_dir", default="runs", help="parent folder of the runs")
    p.add_argument("--timesteps", type=int, default=None, help="steps per run (config's)")
    p.add_argument("--config", default=None, help="hyper-parameter file (default: shipped)")
    p.add_argument("--ship", default=None, help="copy the chosen seed to models/<SHIP>.zip")
    p.add_argument("--models", default="models", help="folder of the shipped models")
    p.add_argument("--reference-agent", default=None, help="a -Q line on the curves (e.g. gtp)")
    p.add_argument("--no-progress", dest="progress", action="store_false")
    return p


def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    try:
        seeds = parse_seeds(a.seeds)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    manifest = run_seeds(
        a.algo, a.env_id, a.opponent, seeds, a.out_dir, a.timesteps, a.config, a.progress
    )
    print(
        f"chosen seed {manifest['chosen_seed']} (median final eval "
        f"{manifest['final_eval_median']:.4f})"
    )
    if a.ship:
        print(ship(manifest, a.ship, a.models, a.reference_agent))
    return 0


if __name__ == "__main__":
    sys.exit(main())
