"""Learning curves over training seeds: evaluation ``-Q`` against steps and wall time.

::

    python -m baselines.curves runs/h18/ppo_oneshot_vs_gtp_seed{0,1,2} --out curves.png
    python -m baselines.curves runs/h18/ppo_oneshot_vs_gtp_seeds.json --out curves.png

Each run folder gives its evaluation curve (``evaluations.npz``: the mean
episode reward ``-Q`` over its fixed evaluation scenes at each evaluation) and
the wall time of each evaluation (``eval_clock.npz``, written by
:class:`baselines.callbacks.PlotEvaluations`; the pre-solving time of
``summary.json`` is added, so the time axis is the run's whole wall time). The
figure has two panels, against environment steps and against wall time [s]:
the mean over seeds and its 95% confidence band (Student's t over the seeds,
:func:`baselines.metrics.t_quantile`), each seed as a thin line. Wall times
are interpolated onto a common grid up to the shortest run's end.

Runs whose evaluation env flags cleared episodes (:class:`baselines.wrappers.ClearedSuccess`,
saved by SB3's ``EvalCallback`` as ``successes``) also give the cleared share per
evaluation, and ``--time-to-cleared 0.9`` prints each run's steps and wall time until its
evaluation first cleared that share (the time to quality of issue 18).

``--reference-agent gtp`` adds a horizontal line: that agent's own mean ``-Q`` as
the ego against the runs' opponent on the same evaluation scenes
(:func:`scene_reference`), the level a learned ego is measured against.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from baselines.metrics import t_quantile
from gtp_env.io import atomic_path


def load_curve(run_dir: str | Path) -> dict[str, np.ndarray]:
    """One run's curve: ``steps``, ``wall_s`` (NaN without ``eval_clock.npz``), ``mean``
    (mean ``-Q`` per evaluation) and ``cleared`` (the share of evaluation episodes the ego
    cleared, :class:`baselines.wrappers.ClearedSuccess`; NaN for runs made before it).

    Raises:
        FileNotFoundError: no ``evaluations.npz`` in ``run_dir``.
    """
    run_dir = Path(run_dir)
    npz = run_dir / "evaluations.npz"
    if not npz.exists():
        raise FileNotFoundError(f"{run_dir}: no evaluations.npz (not a training run folder)")
    ev = np.load(npz)
    steps, mean = ev["timesteps"].astype(float), ev["results"].mean(axis=1)
    wall = np.full_like(steps, np.nan)
    clock = run_dir / "eval_clock.npz"
    if clock.exists():
        c = np.load(clock)
        offset = 0.0
        summary = run_dir / "summary.json"
        if summary.exists():
            offset = float(json.loads(summary.read_text()).get("precompute_time_s") or 0.0)
        # evaluations and clock entries are written by the same callback, one each
        n = min(len(c["wall_s"]), len(steps))
        wall[:n] = c["wall_s"][:n] + offset
    cleared = np.full_like(steps, np.nan)
    if "successes" in ev.files and ev["successes"].size:
        n = min(len(ev["successes"]), len(steps))
        cleared[:n] = ev["successes"][:n].mean(axis=1)
    return {"steps": steps, "wall_s": wall, "mean": mean, "cleared": cleared}


def time_to_quality(curve: dict[str, np.ndarray], cleared: float) -> dict[str, float] | None:
    """The first evaluation at which the cleared share reached ``cleared`` (in [0, 1]): its
    ``steps`` and ``wall_s`` [s] (the run's wall time, pre-solving included); None if it
    never did (or the run has no cleared shares).

    Raises:
        ValueError: ``cleared`` outside [0, 1].
    """
    if not 0.0 <= cleared <= 1.0:
        raise ValueError(f"cleared must be a share in [0, 1], got {cleared!r}")
    hits = np.flatnonzero(curve["cleared"] >= cleared)  # NaN compares False
    if not hits.size:
        return None
    i = int(hits[0])
    return {"steps": float(curve["steps"][i]), "wall_s": float(curve["wall_s"][i])}


def band(curves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean over seeds (rows) and the 95% CI half-width (Student's t; 0 for one seed)."""
    curves = np.asarray(curves, dtype=float)
    n = curves.shape[0]
    mean = curves.mean(axis=0)
    if n < 2:
        return mean, np.zeros_like(mean)
    return mean, t_quantile(n - 1) * curves.std(axis=0, ddof=1) / math.sqrt(n)


def on_common_steps(curves: Sequence[dict[str, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """The seeds' curves on the evaluation steps they share (the first ``min`` length)."""
    n = min(len(c["steps"]) for c in curves)
    return curves[0]["steps"][:n], np.stack([c["mean"][:n] for c in curves])


def on_common_wall(
    curves: Sequence[dict[str, np.ndarray]], points: int = 200
) -> tuple[np.ndarray, np.ndarray] | None:
    """The seeds' curves interpolated onto a wall-time grid [s] up to the shortest run's
    end; None when a run has no wall times."""
    if any(np.isnan(c["wall_s"]).all() for c in curves):
        return None
    ok = [~np.isnan(c["wall_s"]) for c in curves]
    start = max(c["wall_s"][m][0] for c, m in zip(curves, ok, strict=True))
    end = min(c["wall_s"][m][-1] for c, m in zip(curves, ok, strict=True))
    if end <= start:
        return None
    grid = np.linspace(start, end, points)
    ys = [np.interp(grid, c["wall_s"][m], c["mean"][m]) for c, m in zip(curves, ok, strict=True)]
    return grid, np.stack(ys)


def plot_learning_curves(
    run_dirs: Sequence[str | Path],
    png_path: str | Path,
    title: str = "",
    reference: float | None = None,
    reference_label: str = "reference",
    yscale: str = "linear",
) -> None:
    """Draw the seeds' learning curves (module docstring) into ``png_path`` (atomically).

    Args:
        run_dirs: the runs (one per seed) of one configuration.
        png_path: the PNG to write.
        title: the figure's title.
        reference: a horizontal line at this ``-Q`` (e.g. GTP-UDrive's own mean on the
            same evaluation scenes), or None.
        reference_label: its legend label.
        yscale: ``"linear"`` or ``"symlog"`` (a reference far from the curves, e.g. an
            agent that collides, stays readable beside them).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not run_dirs:
        raise ValueError("plot_learning_curves needs at least one run folder")
    if yscale not in ("linear", "symlog"):
        raise ValueError(f"yscale must be 'linear' or 'symlog', got {yscale!r}")
    curves = [load_curve(r) for r in run_dirs]
    n = len(curves)
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.0), dpi=100, sharey=True)
    steps, ys = on_common_steps(curves)
    panels = [(axes[0], steps, ys, "environment steps")]
    wall = on_common_wall(curves)
    if wall is not None:
        panels.append((axes[1], wall[0], wall[1], "wall time [s] (pre-solving included)"))
    else:
        axes[1].text(0.5, 0.5, "no eval_clock.npz", ha="center", transform=axes[1].transAxes)
    for ax, x, y, xlabel in panels:
        mean, half = band(y)
        for row in y:
            ax.plot(x, row, lw=0.6, alpha=0.4, color="gray")
        ax.fill_between(x, mean - half, mean + half, alpha=0.25, label="95% CI over seeds")
        ax.plot(x, mean, lw=1.8, label=f"mean of {n} seed{'s' if n > 1 else ''}")
        if reference is not None:
            ax.axhline(reference, color="k", ls="--", lw=1.0, label=reference_label)
        ax.set_xlabel(xlabel)
        if yscale == "symlog":
            ax.set_yscale("symlog", linthresh=0.1)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("evaluation mean reward -Q")
    axes[0].legend(fontsize=8)
    fig.suptitle(title or "learning curves")
    fig.tight_layout()
    with atomic_path(png_path) as tmp:
        fig.savefig(tmp)
    plt.close(fig)


def scene_reference(run_dir: str | Path, agent: str = "gtp") -> float:
    """Mean ``-Q`` of the registered ``agent`` as the ego against the run's opponent on
    the run's evaluation scenes (:func:`scene_payoffs`)."""
    return -float(np.mean(scene_payoffs(run_dir, agent)))


def scene_payoffs(run_dir: str | Path, agent: str = "gtp") -> np.ndarray:
    """Q of the registered ``agent`` as the ego against the run's opponent on each of the
    run's evaluation scenes (seeds from :data:`baselines.train.EVAL_SEED0`, as many as its
    ``n_eval_episodes``), in the run's mode, with the shipped env.

    Raises:
        ValueError: a self-play run (its evaluation opponent is the learner itself).
    """
    import yaml

    import gtp_env
    from baselines.envs import env_mode
    from baselines.train import EVAL_SEED0
    from gtp_env.registry import make_agent

    run_dir = Path(run_dir)
    args = yaml.safe_load((run_dir / "args.yml").read_text())
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    env_id, entry = next(iter(config.items()))
    if args["opponent"] == "self":
        raise ValueError(f"{run_dir}: a self-play run has no fixed opponent to play against")
    env = gtp_env.parallel_env(mode=env_mode(env_id), **(entry.get("env_kwargs") or {}))
    ego = make_agent(agent)
    opponent = make_agent(args["opponent"], **(entry.get("opponent_kwargs") or {}))
    qs = []
    for seed in range(EVAL_SEED0, EVAL_SEED0 + int(entry.get("n_eval_episodes", 20))):
        obs, infos = env.reset(seed=seed)
        ego.reset(seed=seed)
        opponent.reset(seed=seed)
        while env.agents:
            acts = {
                "ego": ego.act(obs["ego"], infos["ego"]),
                "opponent": opponent.act(obs["opponent"], infos["opponent"]),
            }
            obs, _, _, _, infos = env.step(acts)
        qs.append(infos["ego"]["payoff_terms"]["Q"])
    return np.array(qs, dtype=np.float64)


def _run_dirs(paths: Sequence[str]) -> list[Path]:
    """Run folders, or a seeds manifest (``*_seeds.json``) naming them."""
    out: list[Path] = []
    for p in paths:
        if p.endswith(".json"):
            manifest = json.loads(Path(p).read_text())
            out += [Path(r["run_dir"]) for r in manifest["seeds"].values()]
        else:
            out.append(Path(p))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m baselines.curves", description=__doc__.split("\n")[0]
    )
    p.add_argument("runs", nargs="+", help="run folders or a *_seeds.json manifest")
    p.add_argument("--out", required=True, help="PNG to write")
    p.add_argument("--title", default="")
    p.add_argument("--reference", type=float, default=None, help="a -Q line (e.g. GTP's)")
    p.add_argument("--reference-label", default="reference")
    p.add_argument(
        "--reference-agent", default=None, help="draw this agent's -Q on the same scenes"
    )
    p.add_argument("--yscale", choices=("linear", "symlog"), default="linear")
    p.add_argument(
        "--time-to-cleared",
        type=float,
        default=None,
        metavar="SHARE",
        help="print each run's steps and wall time until its evaluation first cleared SHARE",
    )
    a = p.parse_args(argv)
    try:
        runs = _run_dirs(a.runs)
        if a.time_to_cleared is not None:
            for run in runs:
                hit = time_to_quality(load_curve(run), a.time_to_cleared)
                print(
                    f"{run}: cleared >= {a.time_to_cleared:g} "
                    + (
                        "never"
                        if hit is None
                        else f"at {hit['steps']:.0f} steps, {hit['wall_s']:.0f} s"
                    )
                )
        reference, label = a.reference, a.reference_label
        if a.reference_agent:
            reference = scene_reference(runs[0], a.reference_agent)
            label = f"{a.reference_agent} as the ego, same scenes ({reference:.3f})"
            print(f"reference {a.reference_agent}: {reference:.4f}")
        plot_learning_curves(runs, a.out, a.title, reference, label, a.yscale)
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
