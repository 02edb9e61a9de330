"""The tournament's results: per-pair rows and every output file, rendered in memory.

:func:`render` sorts the episode records into the pairs' order, aggregates them
(:func:`baselines.metrics.aggregate`) and renders ``results.csv``, ``episodes.csv``,
``results.md`` (:func:`markdown_table`), a heatmap per metric and the payoff scatter
(:func:`plots`); :func:`write_files` writes them, each atomically, once every
episode was played.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.metrics import METRICS, aggregate
from gtp_env.io import atomic_path


def write_files(out: Path, files: Mapping[str, bytes]) -> None:
    """Write each ``name -> content`` into ``out`` atomically."""
    for name, data in files.items():
        with atomic_path(out / name) as tmp:
            Path(tmp).write_bytes(data)


def csv_text(rows: Sequence[Mapping[str, Any]]) -> str:
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow(
                {k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
            )
    return buf.getvalue()


def _fmt(mean: float, ci: float, digits: int = 3) -> str:
    if mean is None or (isinstance(mean, float) and math.isnan(mean)):
        return "n/a"
    s = f"{mean:.{digits}g}" if abs(mean) >= 1000 else f"{mean:.{digits}f}"
    if ci is not None and not math.isnan(ci):
        s += f" ± {ci:.{digits}g}" if abs(ci) >= 1000 else f" ± {ci:.{digits}f}"
    return s


def markdown_table(
    rows: Sequence[Mapping[str, Any]], metrics: Sequence[str] = tuple(METRICS)
) -> str:
    """The results as a Markdown table (mean ± 95% CI over seeds)."""
    head = ["ego", "opponent", *[METRICS[m] for m in metrics]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [str(r["ego"]), str(r["opponent"])]
        cells += [
            _fmt(r[m], r[f"{m}_ci95"], 2 if m.startswith(("min_gtc", "clear", "stop_time")) else 3)
            for m in metrics
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _png(fig: Any) -> bytes:
    """``fig`` as PNG bytes (the figure is closed)."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def plots(rows: Sequence[Mapping[str, Any]], egos: list[str], opps: list[str]) -> dict[str, bytes]:
    """The heatmaps and the payoff scatter, rendered in memory: ``file name -> PNG``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    index = {(r["ego"], r["opponent"]): r for r in rows}
    pngs = {}
    for m, label in METRICS.items():
        grid = np.array([[index[(e, o)][m] for o in opps] for e in egos], dtype=float)
        if np.all(np.isnan(grid)):
            continue
        fig, ax = plt.subplots(figsize=(1.3 * len(opps) + 2.5, 0.6 * len(egos) + 1.8), dpi=100)
        shown = np.sign(grid) * np.log10(1.0 + np.abs(grid)) if m.startswith("Q_") else grid
        im = ax.imshow(np.ma.masked_invalid(shown), cmap="viridis", aspect="auto")
        ax.set_xticks(range(len(opps)), opps, rotation=30, ha="right")
        ax.set_yticks(range(len(egos)), egos)
        ax.set_xlabel("opponent")
        ax.set_ylabel("ego")
        ax.set_title(label + (" (colour: log10(1 + Q))" if m.startswith("Q_") else ""), fontsize=9)
        lo, hi = np.nanmin(shown), np.nanmax(shown)
        for (a, b), v in np.ndenumerate(grid):
            bright = hi > lo and (shown[a, b] - lo) / (hi - lo) > 0.6  # viridis turns yellow
            ax.text(
                b,
                a,
                "n/a" if np.isnan(v) else f"{v:.3g}",
                ha="center",
                va="center",
                color="k" if bright else "w",
                fontsize=8,
            )
        fig.colorbar(im, ax=ax)
        fig.tight_layout()
        pngs[f"heatmap_{m}.png"] = _png(fig)
    # payoff scatter: colour = ego, marker = opponent, log axes (Q > 0), 95% CI bars
    fig, ax = plt.subplots(figsize=(8, 5.5), dpi=100)
    colours = plt.get_cmap("tab10")
    markers = "osD^vP*Xh<>"
    for r in rows:
        c = colours(egos.index(r["ego"]) % 10)
        mk = markers[opps.index(r["opponent"]) % len(markers)]
        x, y = max(r["Q_ego"], 1e-3), max(r["Q_opponent"], 1e-3)
        xerr = [[min(_nz(r["Q_ego_ci95"]), 0.999 * x)], [_nz(r["Q_ego_ci95"])]]
        yerr = [[min(_nz(r["Q_opponent_ci95"]), 0.999 * y)], [_nz(r["Q_opponent_ci95"])]]
        ax.errorbar(x, y, xerr=xerr, yerr=yerr, fmt=mk, color=c, ms=6, capsize=2, alpha=0.85)
    ax.set_xscale("log")
    ax.set_yscale("log")
    handles = [
        plt.Line2D([], [], color=colours(i % 10), marker="o", ls="", label=e)
        for i, e in enumerate(egos)
    ]
    handles += [
        plt.Line2D([], [], color="k", marker=markers[i % len(markers)], ls="", label=f"vs {o}")
        for i, o in enumerate(opps)
    ]
    ax.legend(handles=handles, fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_xlabel("ego mean payoff Q (lower is better, log)")
    ax.set_ylabel("opponent mean payoff Q (log)")
    ax.set_title(
        "mean payoff per pair (colour: ego, marker: opponent; 95% CI over seeds)", fontsize=9
    )
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    pngs["payoff_scatter.png"] = _png(fig)
    return pngs


def _nz(x: float) -> float:
    return 0.0 if x is None or math.isnan(x) else x


def render(
    records: list[dict[str, Any]], expected: int, egos: list[str], opps: list[str], header: str
) -> tuple[list[dict[str, Any]], dict[str, bytes]]:
    """The per-pair rows and every output file but ``tournament.json``, rendered in memory.

    Raises:
        RuntimeError: not exactly ``expected`` episodes were played (nothing is rendered).
    """
    if len(records) != expected or not records:
        raise RuntimeError(f"played {len(records)} of {expected} episodes: no results written")
    order = {pair: n for n, pair in enumerate((e, o) for e in egos for o in opps)}
    records.sort(key=lambda r: (order[(r["ego"], r["opponent"])], r["seed"], r["episode"]))
    rows = aggregate(records)
    rows.sort(key=lambda r: order[(r["ego"], r["opponent"])])
    files = {
        "results.csv": csv_text(rows).encode(),
        "episodes.csv": csv_text(records).encode(),
        "results.md": (header + markdown_table(rows)).encode(),
    }
    files.update(plots(rows, egos, opps))
    return rows, files
