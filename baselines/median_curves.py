"""The median evaluation scene and the collisions, per training seed: what a mean curve hides.

A one-shot evaluation's mean ``-Q`` (:mod:`baselines.curves`) swings by tens whenever one of
its scenes ends in a collision (``lambda C`` is of order 1e2-1e3), which hides how the
other scenes go. This figure draws, per seed, the median ``-Q`` over the evaluation scenes
beside a reference agent's median on the same scenes against the same opponent
(:func:`baselines.curves.scene_payoffs`; GTP-UDrive by default), and the number of
evaluation scenes with ``-Q < -5`` (a collision or a penalty term), and, when the evaluations
recorded it, the share of scenes cleared (``successes``: the ego out of the conflict zone
without a collision; a self-play run's waits show there)::

    python -m baselines.median_curves runs/h18h/dqn_oneshot_discrete_vs_gtp_seeds.json \\
        --out models/dqn_oneshot_vs_gtp/curves_median.png
    python -m baselines.median_curves runs/h18r/ppo_receding_vs_self_seeds.json \\
        --reference-agent none --out models/ppo_receding_selfplay/curves_median.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

PENALIZED = -5.0
"""An evaluation episode with ``-Q`` below this carries a collision or a penalty term."""


def plot(runs: list[Path], out: Path, title: str, reference_agent: str | None = "gtp") -> Path:
    """The median evaluation scene and the penalized scenes per seed, and the cleared share
    when the evaluations recorded it (``successes``); ``reference_agent``'s median on the
    same scenes as a line (None: no line, e.g. for self-play, which has no fixed opponent)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from baselines.curves import scene_payoffs
    from gtp_env.io import atomic_path

    data = [np.load(run / "evaluations.npz") for run in runs]
    cleared = all("successes" in d.files for d in data)
    fig, axes = plt.subplots(1, 3 if cleared else 2, figsize=(16 if cleared else 11, 3.8))
    left, right = axes[0], axes[1]
    n_scenes = 0
    for run, d in zip(runs, data, strict=True):
        steps, results = d["timesteps"], d["results"]
        n_scenes = results.shape[1]
        label = run.name.rsplit("_", 1)[-1]
        left.plot(steps, np.median(results, axis=1), label=label)
        right.plot(steps, (results < PENALIZED).sum(axis=1), label=label)
        if cleared:
            axes[2].plot(steps, d["successes"].mean(axis=1), label=label)
    if reference_agent is not None:
        ref = -float(np.median(scene_payoffs(runs[0], reference_agent)))
        left.axhline(ref, ls="--", c="k", lw=1,
                     label=f"{reference_agent} as the ego, same scenes: {ref:.3f}")  # fmt: skip
    left.set_ylabel(f"median -Q over the {n_scenes} evaluation scenes")
    right.set_ylabel(f"evaluation scenes with -Q < {PENALIZED:g}")
    if cleared:
        axes[2].set_ylabel("share of evaluation scenes cleared")
        axes[2].set_ylim(-0.05, 1.05)
    for ax in axes:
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
    p.add_argument("--reference-agent", default="gtp",
                   help="its median -Q on the same scenes as a line ('none': no line)")  # fmt: skip
    args = p.parse_args(argv)
    manifest = json.loads(Path(args.manifest).read_text())
    runs = [Path(r["run_dir"]) for r in manifest["seeds"].values()]
    missing = [str(r) for r in runs if not (r / "evaluations.npz").is_file()]
    if missing:
        p.error(f"no evaluations.npz in {missing}")
    title = (
        f"{manifest['name']}: the median evaluation scene, the penalized ones, the cleared share"
    )
    reference = None if args.reference_agent.lower() == "none" else args.reference_agent
    print(plot(runs, Path(args.out), title, reference))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
