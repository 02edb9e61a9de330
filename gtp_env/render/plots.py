"""Publication figures as in the paper's figures 4 and 5 (matplotlib).

- :func:`plot_trajectories`: the road, both paths, both vehicles' boxes and
  safety zones (eqs. 10-12, the zone the payoff tests: ``TTC * v`` ahead of the
  centre only) at one instant (the impact time
  ``t_impact`` of the nominal case, or the critical instant ``t_crit`` when
  the vehicles are closest), with faded boxes along the way (figs. 4a, 4b, 5a);
- :func:`plot_gtc`: the gap to collision over time against ``G_crit``, its
  minimum marked, stop intervals shaded (figs. 4c, 5b);
- :func:`plot_speeds`: both speed profiles, stop intervals shaded;
- helpers :func:`gtc_over_time`, :func:`critical_instant`,
  :func:`stop_intervals`, and :func:`save_figure` (atomic write).

Figures are built with :class:`matplotlib.figure.Figure` directly, never
through ``pyplot``, so no global state (backend, current figure) changes and
nothing needs a display. Every plotting function also takes ``ax=`` to draw
into an existing axes (multi-panel figures); it then returns that axes' figure.

Trajectories are :class:`gtp_env.model.rollout.Trajectory` batches; ``index`` picks
the row (a single-row batch needs no index).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon, Rectangle
from matplotlib.ticker import FuncFormatter

from gtp_env.config import ScenarioConfig
from gtp_env.geometry import (
    box_corners,
    gap_to_collision,
    rear_semi_axis,
    safety_zone_axes,
    safety_zone_outline,
)
from gtp_env.geometry.frames import intersection_centre
from gtp_env.io import atomic_path
from gtp_env.model.metrics import stop_intervals  # noqa: F401 (re-exported)
from gtp_env.model.rollout import Trajectory

EGO_COLOUR = "#d62728"
"""Ego (autonomous vehicle) colour, red as in the paper."""
OPPONENT_COLOUR = "#2ca02c"
"""Opponent (human driver) colour, green as in the paper."""
GTC_COLOUR = "#1f4e9c"
"""Colour of the GTC curve."""

_ASPHALT = "#c8c8c8"
_BOX = "#efe2b8"
_CURB = "#4d4d4d"
_MARK = "#ffffff"
_FIGURE_FORMATS = {".png": "png", ".pdf": "pdf", ".svg": "svg"}

Stops = Sequence[tuple[float, float]] | Mapping[str, Sequence[tuple[float, float]]]
"""Stop intervals [(t_start, t_end), ...] [s], or such lists per agent name."""


# --------------------------------------------------------------------------- #
# Helpers
# --------------------------------------------------------------------------- #


def _row(traj: Trajectory, i: int, name: str) -> int:
    n = len(traj)
    if not -n <= i < n:
        raise IndexError(f"{name} index {i} out of range for a batch of {n} trajectories")
    return i % n


def _same_grid(ego: Trajectory, opp: Trajectory) -> None:
    if ego.t.shape != opp.t.shape or not np.allclose(ego.t, opp.t):
        raise ValueError(
            f"ego and opponent trajectories must share one time grid, got {ego.t.shape[0]} and "
            f"{opp.t.shape[0]} points"
        )


def gtc_over_time(ego: Trajectory, opp: Trajectory, index: tuple[int, int] = (0, 0)) -> np.ndarray:
    """Gap to collision (eqs. 7-8) at each instant of the time grid.

    Args:
        ego: ego trajectories.
        opp: opponent trajectories, on the same time grid.
        index: (ego row, opponent row).

    Returns:
        GTC [m], shape (T,): 0 where the boxes touch or overlap.
    """
    _same_grid(ego, opp)
    i, j = _row(ego, index[0], "ego"), _row(opp, index[1], "opponent")
    ve, vo = ego.vehicle, opp.vehicle
    ca = box_corners(ego.x[i], ego.y[i], ego.theta[i], ve.length, ve.width)
    cb = box_corners(opp.x[j], opp.y[j], opp.theta[j], vo.length, vo.width)
    return gap_to_collision(ca, cb)


def critical_instant(
    ego: Trajectory, opp: Trajectory, index: tuple[int, int] = (0, 0)
) -> tuple[float, float]:
    """The first instant of the smallest GTC: ``t_impact`` if they collide, else ``t_crit``.

    Returns:
        ``(t [s], GTC [m])`` at that instant.
    """
    g = gtc_over_time(ego, opp, index)
    k = int(np.argmin(g))
    return float(ego.t[k]), float(g[k])


def _new_axes(ax: Axes | None, figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.add_subplot()


def _shade_stops(ax: Axes, stops: Stops | None) -> None:
    if not stops:
        return
    if isinstance(stops, Mapping):
        items = [(agent, iv) for agent, ivs in stops.items() for iv in ivs]
    else:
        items = [(None, iv) for iv in stops]
    labelled: set[str | None] = set()
    for agent, (t0, t1) in items:
        colour = {"ego": EGO_COLOUR, "opponent": OPPONENT_COLOUR}.get(agent or "", "0.5")
        label = None
        if agent not in labelled:
            label = f"{agent} stopped" if agent else "stopped"
            labelled.add(agent)
        ax.axvspan(t0, t1, color=colour, alpha=0.13, lw=0, label=label, gid="stop")
        for t in (t0, t1):
            ax.axvline(t, color=colour, lw=0.8, ls=":", alpha=0.8)


# --------------------------------------------------------------------------- #
# Road
# --------------------------------------------------------------------------- #


def draw_road(ax: Axes, cfg: ScenarioConfig, extent: float = 200.0) -> None:
    """Draw the two crossing roads, the conflict zone, lane lines and stop lines.

    Args:
        ax: target axes (world frame, metres).
        cfg: the scenario (lane width l, distance R).
        extent: length of each road drawn on either side of the centre [m].
    """
    lane, R = cfg.road.lane_width, cfg.road.R
    cx, cy = intersection_centre(lane, R)
    y0, y1 = R, R + 2 * lane
    lo, hi = cy - extent, cy + extent
    kw: dict[str, Any] = {"lw": 0, "zorder": 0}
    ax.add_patch(Rectangle((-lane, lo), 2 * lane, hi - lo, fc=_ASPHALT, **kw))
    ax.add_patch(Rectangle((cx - extent, y0), 2 * extent, 2 * lane, fc=_ASPHALT, **kw))
    ax.add_patch(
        Rectangle(
            (-lane, y0),
            2 * lane,
            2 * lane,
            fc=_BOX,
            ec="#c9a227",
            lw=0.8,
            ls="--",
            zorder=0.1,
            label="conflict zone",
        )
    )
    curb = {"color": _CURB, "lw": 1.0, "zorder": 0.2, "solid_capstyle": "butt"}
    for x in (-lane, lane):
        ax.plot([x, x], [lo, y0], **curb)
        ax.plot([x, x], [y1, hi], **curb)
    for y in (y0, y1):
        ax.plot([cx - extent, -lane], [y, y], **curb)
        ax.plot([lane, cx + extent], [y, y], **curb)
    centre = {"color": _MARK, "lw": 1.0, "ls": (0, (6, 6)), "zorder": 0.2}
    ax.plot([0, 0], [lo, y0], **centre)
    ax.plot([0, 0], [y1, hi], **centre)
    ax.plot([cx - extent, -lane], [y0 + lane] * 2, **centre)
    ax.plot([lane, cx + extent], [y0 + lane] * 2, **centre)
    stop = {"color": _MARK, "lw": 2.5, "zorder": 0.2, "solid_capstyle": "butt"}
    ax.plot([0, lane], [y0, y0], **stop)  # from the south
    ax.plot([-lane, 0], [y1, y1], **stop)  # from the north
    ax.plot([lane, lane], [y0 + lane, y1], **stop)  # from the east
    ax.plot([-lane, -lane], [y0, y0 + lane], **stop)  # from the west


def _draw_vehicle(
    ax: Axes, traj: Trajectory, i: int, k: int, colour: str, alpha: float, zorder: float
) -> None:
    v = traj.vehicle
    c = box_corners(traj.x[i, k], traj.y[i, k], traj.theta[i, k], v.length, v.width)
    ax.add_patch(
        Polygon(
            c,
            closed=True,
            fc=colour,
            ec="black" if alpha >= 1 else colour,
            lw=0.8,
            alpha=alpha,
            zorder=zorder,
        )
    )
    if alpha >= 1:  # windscreen band at 60-78 % of the length from the rear: the heading
        fr, fl, rl, rr = c
        a, b = 0.6, 0.78
        ws = np.array(
            [rr + (fr - rr) * a, rl + (fl - rl) * a, rl + (fl - rl) * b, rr + (fr - rr) * b]
        )
        ws = ws + 0.18 * (ws[[1, 0, 3, 2]] - ws)
        ax.add_patch(Polygon(ws, closed=True, fc="white", alpha=0.7, lw=0, zorder=zorder + 0.01))


def _draw_zone(
    ax: Axes, cfg: ScenarioConfig, traj: Trajectory, i: int, k: int, colour: str, name: str
) -> None:
    """The safety zone the payoff tests (eqs. 10-12: ``TTC * v`` ahead of the centre only,
    ``L/2 + d_safe`` behind), from :func:`gtp_env.geometry.safety_zone_outline` as the frame
    renderer draws it; the patches' gids are ``zone_<name>`` and ``zone_edge_<name>``."""
    v = traj.vehicle
    D, d = safety_zone_axes(v.length, v.width, traj.v[i, k], cfg.safety.ttc, cfg.safety.d_safe)
    rear = rear_semi_axis(v.length, cfg.safety.d_safe)
    xy = safety_zone_outline(
        traj.x[i, k], traj.y[i, k], traj.theta[i, k], float(D), float(d), rear, n=144
    )
    kw = {"closed": True, "zorder": 3}
    ax.add_patch(Polygon(xy, fc=colour, alpha=0.12, lw=0, gid=f"zone_{name}", **kw))
    ax.add_patch(Polygon(xy, fc="none", ec=colour, lw=1.0, ls="--", gid=f"zone_edge_{name}", **kw))


# --------------------------------------------------------------------------- #
# Figures
# --------------------------------------------------------------------------- #


def plot_trajectories(
    cfg: ScenarioConfig,
    ego: Trajectory,
    opp: Trajectory,
    t_mark: float,
    title: str | None = None,
    *,
    index: tuple[int, int] = (0, 0),
    view: float = 44.0,
    ghost_every: float = 1.0,
    ghost_span: float = 4.0,
    ax: Axes | None = None,
) -> Figure:
    """Paths and vehicles at one instant (the paper's figs. 4a, 4b, 5a).

    Draws the road, both executed paths over the whole horizon, both boxes and
    safety zones (eqs. 10-12, stretched by ``TTC * v`` ahead only) at ``t_mark``, faded
    boxes every ``ghost_every`` seconds during the ``ghost_span`` seconds before it, and
    the GTC at that instant.

    Args:
        cfg: the scenario.
        ego: ego trajectories; opp: opponent trajectories (same time grid).
        t_mark: instant to draw the vehicles at [s] (nearest grid instant),
            e.g. from :func:`critical_instant`.
        title: axes title; default ``"<scenario>: t = ... s"``.
        index: (ego row, opponent row).
        view: width and height of the window around the intersection centre [m].
        ghost_every: time between faded boxes [s]; 0 for none.
        ghost_span: how far back in time faded boxes go [s].
        ax: draw into this axes instead of a new figure.

    Returns:
        The figure.
    """
    _same_grid(ego, opp)
    i, j = _row(ego, index[0], "ego"), _row(opp, index[1], "opponent")
    t = ego.t
    k = int(np.argmin(np.abs(t - t_mark)))
    fig, ax = _new_axes(ax, (5.2, 5.2))
    draw_road(ax, cfg)
    cx, cy = intersection_centre(cfg.road.lane_width, cfg.road.R)
    half = 0.5 * view

    for traj, row, colour, name in (
        (ego, i, EGO_COLOUR, "ego (AV)"),
        (opp, j, OPPONENT_COLOUR, "opponent"),
    ):
        ax.plot(
            traj.x[row],
            traj.y[row],
            color=colour,
            lw=1.2,
            ls="-",
            alpha=0.9,
            zorder=2,
            label=f"{name} path",
            gid=f"path_{name.split()[0]}",
        )
        if ghost_every > 0:
            dt = float(t[1] - t[0]) if t.shape[0] > 1 else 1.0
            step = max(1, int(round(ghost_every / dt)))
            ghosts = range(k - step, max(-1, k - int(round(ghost_span / dt)) - 1), -step)
            for n, kg in enumerate(ghosts):
                if kg >= 0:
                    _draw_vehicle(
                        ax, traj, row, kg, colour, alpha=max(0.12, 0.4 - 0.07 * n), zorder=2.5
                    )
        _draw_zone(ax, cfg, traj, row, k, colour, name.split()[0])
        _draw_vehicle(ax, traj, row, k, colour, alpha=1.0, zorder=4)

    gtc = float(gtc_over_time(ego, opp, index)[k])
    note = f"t = {t[k]:.2f} s\nGTC = {gtc:.2f} m" + ("  (collision)" if gtc <= 0 else "")
    ax.text(
        0.03,
        0.03,
        note,
        transform=ax.transAxes,
        fontsize=9,
        va="bottom",
        ha="left",
        zorder=6,
        bbox={"boxstyle": "round", "fc": "white", "ec": "0.6", "alpha": 0.9},
    )
    handles = [
        Line2D([], [], color=EGO_COLOUR, lw=1.2, label="ego (AV) path"),
        Line2D([], [], color=OPPONENT_COLOUR, lw=1.2, label="opponent path"),
        Patch(fc="none", ec="0.3", ls="--", label="safety zone (eqs. 10-12)"),
        Patch(fc=_BOX, ec="#c9a227", ls="--", label="conflict zone"),
    ]
    ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.9)
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title if title is not None else f"{cfg.name}: t = {t[k]:.2f} s")
    return fig


def plot_gtc(
    t: np.ndarray,
    gtc: np.ndarray,
    g_crit: float,
    t_mark: float | None = None,
    stops: Stops | None = None,
    *,
    title: str | None = "Gap to collision",
    mark_label: str = "t_crit",
    yscale: str = "symlog",
    ymax: float | None = None,
    label: str = "GTC",
    ax: Axes | None = None,
) -> Figure:
    """GTC over time with the G_crit threshold and the minimum marked (figs. 4c, 5b).

    Args:
        t: time grid [s], (T,).
        gtc: gap to collision [m], (T,) (e.g. :func:`gtc_over_time`).
        g_crit: critical gap G_crit of eq. 9 [m] (horizontal line).
        t_mark: instant to mark with a vertical line [s] (``t_crit``/``t_impact``).
        stops: stop intervals to shade (see :data:`Stops`).
        title: axes title (None: none).
        mark_label: name of ``t_mark`` in the legend (e.g. ``"t_impact"``).
        yscale: ``"symlog"`` (default: linear from 0 to G_crit, logarithmic
            above, so the threshold and the approach to it stay readable next to
            gaps of 100 m and more) or ``"linear"``.
        ymax: upper y limit [m]; default automatic.
        label: legend label of the curve (draw several curves by calling
            again with ``ax=``).
        ax: draw into this axes instead of a new figure.

    Returns:
        The figure. Lines carry gids ``"gtc"``, ``"g_crit"``, ``"gtc_min"`` and
        ``"t_mark"``.
    """
    if yscale not in ("symlog", "linear"):
        raise ValueError(f"yscale must be 'symlog' or 'linear', got {yscale!r}")
    t = np.asarray(t, dtype=np.float64)
    gtc = np.asarray(gtc, dtype=np.float64)
    if t.ndim != 1 or t.shape != gtc.shape or t.size == 0:
        raise ValueError(f"t and gtc must be 1-D of the same length, got {t.shape} and {gtc.shape}")
    fig, ax = _new_axes(ax, (6.0, 3.2))
    ax.plot(t, gtc, color=GTC_COLOUR, lw=1.6, label=label, gid="gtc")
    ax.axhline(
        g_crit, color="#b22222", lw=1.1, ls="--", label=f"G_crit = {g_crit:g} m", gid="g_crit"
    )
    k = int(np.argmin(gtc))
    word = "impact" if gtc[k] <= 0 else "min"
    ax.plot(
        [t[k]],
        [gtc[k]],
        "o",
        ms=6,
        mfc="white",
        mec="black",
        zorder=5,
        gid="gtc_min",
        label=f"{word}: {gtc[k]:.2f} m at {t[k]:.2f} s",
    )
    if t_mark is not None:
        ax.axvline(
            t_mark,
            color="0.3",
            lw=0.9,
            ls="-.",
            gid="t_mark",
            label=f"{mark_label} = {t_mark:.2f} s",
        )
    _shade_stops(ax, stops)
    ax.set_xlim(t[0], t[-1])
    top = ymax if ymax is not None else max(float(np.nanmax(gtc)), 2.0 * g_crit)
    if yscale == "symlog":
        ax.set_yscale("symlog", linthresh=g_crit, linscale=0.6)
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
        ax.set_ylim(0.0, 1.4 * top)
    else:
        ax.set_ylim(0.0, 1.05 * top)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("GTC [m]")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(loc="best", fontsize=8, framealpha=0.9)
    if title:
        ax.set_title(title)
    return fig


def plot_speeds(
    ego: Trajectory,
    opp: Trajectory,
    stops: Stops | None = None,
    *,
    index: tuple[int, int] = (0, 0),
    v_max: float | None = None,
    title: str | None = "Speed profiles",
    ax: Axes | None = None,
) -> Figure:
    """Speed of both vehicles over time, stop intervals shaded.

    Args:
        ego: ego trajectories; opp: opponent trajectories.
        stops: stop intervals to shade (see :data:`Stops`), e.g.
            ``{"ego": stop_intervals(ego)}``.
        index: (ego row, opponent row).
        v_max: speed limit V_max to draw as a dotted line [m/s].
        title: axes title (None: none).
        ax: draw into this axes instead of a new figure.

    Returns:
        The figure. Lines carry gids ``"v_ego"``, ``"v_opponent"`` (and ``"v_max"``).
    """
    i, j = _row(ego, index[0], "ego"), _row(opp, index[1], "opponent")
    fig, ax = _new_axes(ax, (6.0, 3.2))
    ax.plot(ego.t, ego.v[i], color=EGO_COLOUR, lw=1.6, label="ego (AV)", gid="v_ego")
    ax.plot(opp.t, opp.v[j], color=OPPONENT_COLOUR, lw=1.6, label="opponent", gid="v_opponent")
    top = max(float(ego.v[i].max()), float(opp.v[j].max()), 1.0)
    if v_max is not None:
        ax.axhline(v_max, color="0.4", lw=0.9, ls=":", label=f"V_max = {v_max:g} m/s", gid="v_max")
        top = max(top, v_max)
    _shade_stops(ax, stops)
    ax.set_xlim(min(ego.t[0], opp.t[0]), max(ego.t[-1], opp.t[-1]))
    ax.set_ylim(0.0, 1.08 * top)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("speed v [m/s]")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(loc="best", fontsize=8, framealpha=0.9)
    if title:
        ax.set_title(title)
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: float = 200) -> Path:
    """Write a figure atomically (temporary file in the same folder, then ``os.replace``).

    Args:
        fig: the figure.
        path: target file; the format comes from the suffix: ``.png``, ``.pdf`` or ``.svg``.
        dpi: resolution of raster output [dots/inch].

    Returns:
        The written path.

    Raises:
        ValueError: for another suffix.
    """
    path = Path(path)
    fmt = _FIGURE_FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise ValueError(
            f"unsupported figure format {path.suffix!r} for {str(path)!r}; use one of "
            f"{tuple(_FIGURE_FORMATS)}"
        )
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, dpi=dpi)
    return path
