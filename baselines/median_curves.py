"""The median evaluation scene and the collisions, per training seed: what a mean curve hides.

A one-shot evaluation's mean ``-Q`` (:mod:`baselines.curves`) swings by tens whenever one of
its scenes ends in a collision (``lambda C`` is of order 1e2-1e3), which hides how the
other scenes go. This figure draws, per seed, the median ``-Q`` over the evaluation scenes
beside a reference agent's median on the same scenes against the same opponent
(:func:`baselines.curves.scene_payoffs`; GTP-UDrive by default), and the number of
evaluation scenes with ``-Q < -5`` (a collision or a penalty term)::

    python -m baselines.median_curves runs/h18h/dqn_oneshot_discrete_vs_gtp_seeds.json \\
        --out models/dqn_oneshot_vs_gtp/curves_median.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

PENALIZED = -5.0
"""An evaluation episode with ``-Q`` below this carries a collision or a penalty term."""


def plot(runs: list[Path], out: Path, title: str, reference_agent: str = "gtp") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from baselines.curves import scene_payoffs
    from gtp_env.io import atomic_path

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 3.8))
    n_scenes = 0
    for run in runs:
        data = np.load(run / "evaluations.npz")
        steps, results = data["timesteps"], data["results"]
        n_scenes = results.shape[1]
        label = run.name.rsplit("_", 1)[-1]
        left.plot(steps, np.median(results, axis=1), label=label)
        right.plot(steps, (results < PENALIZED).sum(axis=1), label=label)
    ref = -float(np.median(scene_payoffs(runs[0], reference_agent)))
    left.axhline(ref, ls="--", c="k", lw=1,
                 label=f"{reference_agent} as the ego, same scenes: {ref:.3f}")  # fmt: skip
    left.set_ylabel(f"median -Q over the {n_scenes} evaluation scenes")
    right.set_ylabel(f"evaluation scenes with -Q < {PENALIZED:g}")
    for ax in (left, right):
        ax.set_xlabel("environment steps")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m baselines.median_curves",
                                description=__doc__.split("\n")[0])  # fmt: skip
    p.add_argument("manifest", help="a seeds manifest (<out>/<name>_seeds.json)")
    p.add_argument("--out", required=True, help="PNG to write")
    p.add_argument("--reference-agent", default="gtp", help="its median -Q on the same scenes")
    args = p.parse_args(argv)
    manifest = json.loads(Path(args.manifest).read_text())
    runs = [Path(r["run_dir"]) for r in manifest["seeds"].values()]
    missing = [str(r) for r in runs if not (r / "evaluations.npz").is_file()]
    if missing:
        p.error(f"no evaluations.npz in {missing}")
    title = f"{manifest['name']}: the median evaluation scene, and the penalized ones"
    print(plot(runs, Path(args.out), title, args.reference_agent))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
