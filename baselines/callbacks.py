"""Training callbacks: the evaluation curve redrawn after each evaluation, a progress bar.

- :func:`plot_evaluations`: ``evaluations.png`` from SB3's ``evaluations.npz``;
- :class:`PlotEvaluations`: an ``EvalCallback``'s ``callback_after_eval`` that
  redraws it and records the wall time of each evaluation (``eval_clock.npz``, the
  learning curves' time axis, :mod:`baselines.curves`);
- :class:`TqdmCallback`: a plain-tqdm progress bar (SB3's own needs ``rich``).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from gtp_env.io import atomic_path


def plot_evaluations(
    npz_path: str | os.PathLike, png_path: str | os.PathLike, title: str = ""
) -> None:
    """The evaluation curve: mean and median episode reward (-Q) against steps, symlog axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = np.load(npz_path)
    steps, results = data["timesteps"], data["results"]
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    mean, lo, hi = results.mean(axis=1), results.min(axis=1), results.max(axis=1)
    ax.fill_between(steps, lo, hi, alpha=0.2, label="min-max over eval episodes")
    ax.plot(steps, mean, marker="o", label="mean")
    ax.plot(steps, np.median(results, axis=1), marker=".", ls="--", label="median")
    symlog = bool(results.min() < -1.0)  # penalties (lambda C ~ 1e2-1e3) need a log axis
    if symlog:
        ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("episode reward -Q" + (" (symlog)" if symlog else ""))
    ax.set_title(title or "evaluation")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(png_path) as tmp:
        fig.savefig(tmp)
    plt.close(fig)


class PlotEvaluations(BaseCallback):
    """After each evaluation: redraw ``evaluations.png`` from ``evaluations.npz`` and
    append the evaluation's step count and wall time to ``eval_clock.npz``.

    ``eval_clock.npz`` holds ``timesteps`` (the model's step count at each evaluation)
    and ``wall_s`` (wall time since the callback was initialised, i.e. since
    ``learn`` started, including the evaluations themselves) [s].

    Args:
        run_dir: the run folder (the ``log_path`` of the ``EvalCallback``).
        title: the figure's title.
    """

    def __init__(self, run_dir: Path, title: str) -> None:
        super().__init__()
        self.run_dir, self.title = Path(run_dir), title
        self.t0 = time.perf_counter()
        self.clock: list[tuple[int, float]] = []

    def _init_callback(self) -> None:
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        self.clock.append((int(self.model.num_timesteps), time.perf_counter() - self.t0))
        steps, wall = (np.array(v) for v in zip(*self.clock, strict=True))
        with atomic_path(self.run_dir / "eval_clock.npz") as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, timesteps=steps, wall_s=wall)
        npz = self.run_dir / "evaluations.npz"
        if npz.exists():
            plot_evaluations(npz, self.run_dir / "evaluations.png", self.title)
        return True


class TqdmCallback(BaseCallback):
    """Progress bar over the environment steps of this ``learn`` call (plain tqdm)."""

    def __init__(self, desc: str = "training") -> None:
        super().__init__()
        self.desc = desc
        self.pbar = None

    def _on_training_start(self) -> None:
        from tqdm.auto import tqdm

        total = self.locals["total_timesteps"] - self.model.num_timesteps
        self.pbar = tqdm(total=total, desc=self.desc, unit="step", dynamic_ncols=True)

    def _on_step(self) -> bool:
        self.pbar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        if self.pbar is not None:
            self.pbar.refresh()
            self.pbar.close()
