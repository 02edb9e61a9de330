"""Episode metrics from trajectories: stops, conflict-zone occupancy, the critical instant.

Plain functions on :class:`gtp_env.model.rollout.Trajectory` rows, shared by the
``simulate`` command, the plots and the tournament, so every report measures
the same way. Times in seconds, on the trajectory's grid.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gtp_env.config import ScenarioConfig
from gtp_env.model.payoff import Payoffs, in_conflict_zone
from gtp_env.model.rollout import Trajectory

STOP_SPEED = 0.05
"""Speed at or below which a vehicle counts as stopped [m/s] (**[choice: stop-speed]**: the
paper's stop interval [t1, t2] of case 2 has no threshold; a car crawling at under
0.05 m/s, 18 cm per 3.6 s, counts as standing)."""


def stop_intervals(
    traj: Trajectory, index: int = 0, v_stop: float = STOP_SPEED, *, skip_initial: bool = True
) -> list[tuple[float, float]]:
    """Intervals during which the vehicle stands still (the paper's [t1, t2] of case 2).

    Args:
        traj: trajectories.
        index: row.
        v_stop: speed at or below which the vehicle counts as stopped [m/s].
        skip_initial: drop a run that starts at t = 0 (a vehicle that starts at rest
            has not stopped).

    Returns:
        ``[(t_start, t_end), ...]`` [s]: first and last grid instant of each run of
        stopped samples.
    """
    stopped = traj.v[index] <= v_stop
    if not stopped.any():
        return []
    edges = np.diff(np.concatenate([[0], stopped.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    out = [(float(traj.t[a]), float(traj.t[b])) for a, b in zip(starts, ends, strict=True)]
    if skip_initial and out and starts[0] == 0 and traj.v[index, 0] <= v_stop:
        out = out[1:]
    return out


def conflict_zone_interval(
    traj: Trajectory, cfg: ScenarioConfig, index: int = 0
) -> tuple[float, float] | None:
    """``(t_enter, t_clear)`` [s]: first instant a corner is in the conflict zone, and the
    first instant after that with all four corners out (the horizon end if never), or None
    if the vehicle never enters."""
    inside = in_conflict_zone(traj, cfg)[index]
    idx = np.flatnonzero(inside)
    if idx.size == 0:
        return None
    enter = idx[0]
    after = np.flatnonzero(~inside[enter:])
    clear = enter + after[0] if after.size else inside.size - 1
    return float(traj.t[enter]), float(traj.t[clear])


GAP_TIE = 1e-9
"""Gaps closer than this to the smallest one count as equal when the summary reports the
first instant of the smallest gap [m]."""


def episode_summary(
    ego: Trajectory, opp: Trajectory, pay: Payoffs, cfg: ScenarioConfig, i: int = 0, j: int = 0
) -> dict[str, Any]:
    """The summary of one played pair (times in s, gaps in m), JSON-ready (None for absent).

    Keys: ``collision``, ``t_collision`` (first instant with GTC = 0, else None),
    ``min_gtc`` and ``t_min_gtc`` (the smallest gap over the whole horizon and the first
    instant it is reached, to within :data:`GAP_TIE`: the curve of the paper's figures),
    ``min_gtc_interaction`` (the payoff's
    minimum over the interaction window, eq. 9), ``stops`` (per agent,
    ``[[t_start, t_end], ...]``), ``conflict_zone`` (per agent, ``[t_enter, t_clear]`` or
    None).
    """
    from gtp_env.geometry import gap_to_collision_poses  # local: keeps the import light

    ve, vo = ego.vehicle, opp.vehicle
    gtc = gap_to_collision_poses(
        ego.x[i],
        ego.y[i],
        np.cos(ego.theta[i]),
        np.sin(ego.theta[i]),
        ve.length,
        ve.width,
        opp.x[j],
        opp.y[j],
        np.cos(opp.theta[j]),
        np.sin(opp.theta[j]),
        vo.length,
        vo.width,
    )
    hit = np.flatnonzero(gtc <= 0.0)
    # the first instant within GAP_TIE of the minimum: on a plateau (cars side by side in
    # their lanes) the last bits of the gaps must not pick the instant
    k_min = int(np.argmax(gtc <= gtc.min() + GAP_TIE))
    zones = {
        "ego": conflict_zone_interval(ego, cfg, i),
        "opponent": conflict_zone_interval(opp, cfg, j),
    }
    return {
        "collision": bool(pay.collision[i, j]),
        "t_collision": float(ego.t[hit[0]]) if hit.size else None,
        "min_gtc": float(gtc[k_min]),
        "t_min_gtc": float(ego.t[k_min]),
        "min_gtc_interaction": float(pay.min_gtc[i, j]),
        "stops": {
            "ego": [list(x) for x in stop_intervals(ego, i)],
            "opponent": [list(x) for x in stop_intervals(opp, j)],
        },
        "conflict_zone": {a: (list(z) if z else None) for a, z in zones.items()},
    }
