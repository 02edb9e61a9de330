"""Tournament metrics: one record per episode, then means with 95% confidence intervals over seeds.

Per episode (:func:`episode_metrics`, from the executed trajectories and the
environment's payoff terms; times in s, gaps in m):

| Key | Meaning |
|-----|---------|
| ``collision`` | 1 if the boxes touched (GTC = 0) at some instant |
| ``safety_violation`` | 1 if the ego's payoff term ``safety_zone`` > 0 (the other car's box entered its safety ellipse, eqs. 10-12) |
| ``min_gtc`` | smallest gap to collision over the interaction window [m] (100 m = the two never shared the conflict zone) |
| ``clear_time`` | instant the ego's box has left the conflict zone after entering it [s]; **[choice: clear-time-censored]** censored at the episode's length limit (one-shot: the horizon ``T_h``; receding: the episode duration ``time.episode_duration``) when it never clears or collides |
| ``stop`` | 1 if the ego stood still (v <= 0.05 m/s) at some point after the start |
| ``stop_time`` | total stopped time of the ego [s], NaN in episodes without a stop (so its mean is over stopping episodes) |
| ``Q_ego``, ``Q_opponent`` | each player's payoff Q (eq. 15; lower is better; the reward is -Q) |
| ``br_gap`` | the ego's best-response gap: ``Q_ego`` minus the payoff of the best response found to the opponent's played strategy (one-shot mode; NaN otherwise) |

Aggregation (:func:`aggregate`): every metric is averaged over the episodes of
each seed (``min_gtc_p5``: the 5th percentile of ``min_gtc`` within the seed),
then over seeds; the 95% confidence interval is Student's t over the seed
values: ``t_{0.975, n-1} * sd / sqrt(n)`` (NaN with one seed).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from gtp_env.config import ScenarioConfig
from gtp_env.model.metrics import conflict_zone_interval, stop_intervals
from gtp_env.model.payoff import in_conflict_zone
from gtp_env.model.rollout import Trajectory

METRICS: dict[str, str] = {
    "collision": "collision rate",
    "safety_violation": "safety-zone violation rate",
    "min_gtc": "min GTC mean [m]",
    "min_gtc_p5": "min GTC 5th pct [m]",
    "clear_time": "ego clear time [s]",
    "stop": "ego stop rate",
    "stop_time": "ego stop time [s]",
    "Q_ego": "ego payoff Q",
    "Q_opponent": "opponent payoff Q",
    "br_gap": "ego best-response gap",
}
"""Aggregated metrics and their labels (tables, plots)."""

_T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
         2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
         2.060, 2.056, 2.052, 2.048, 2.045, 2.042]  # fmt: skip
"""Student's t quantile 0.975 for 1..30 degrees of freedom."""


def t_quantile(df: int) -> float:
    """Student's t 0.975 quantile for ``df`` degrees of freedom (1.96 beyond 30)."""
    if df < 1:
        return math.nan
    return _T975[df - 1] if df <= len(_T975) else 1.96


def ego_clear_time(
    traj: Trajectory, cfg: ScenarioConfig, collision: bool = False, censor_at: float | None = None
) -> float:
    """When the ego's box has left the conflict zone after entering it [s].

    Censored at ``censor_at`` [s] (default: the horizon ``cfg.time.horizon``, the length
    of a one-shot episode; for receding episodes the episode duration) when the ego never
    enters, never clears within the trajectory, or ``collision`` is True.
    """
    horizon = float(cfg.time.horizon if censor_at is None else censor_at)
    if collision:
        return horizon
    zone = conflict_zone_interval(traj, cfg)
    if zone is None:
        return horizon
    inside = in_conflict_zone(traj, cfg)[0]
    if zone[1] >= float(traj.t[-1]) and inside[-1]:
        return horizon  # still inside at the end
    return float(zone[1])


def episode_metrics(
    ego: Trajectory,
    opponent: Trajectory,
    terms_ego: Mapping[str, Any],
    terms_opponent: Mapping[str, Any],
    cfg: ScenarioConfig,
    censor_at: float | None = None,
) -> dict[str, float]:
    """The per-episode metrics of the module docstring (``br_gap`` excluded).

    Args:
        ego, opponent: executed trajectories (one row each, ``env.trajectories()``).
        terms_ego, terms_opponent: each agent's ``info["payoff_terms"]`` at the end.
        cfg: the scenario.
        censor_at: the clear time of an ego that never clears [s] (:func:`ego_clear_time`;
            default the horizon).
    """
    collision = bool(terms_ego["collision"])
    stops = stop_intervals(ego)
    return {
        "collision": float(collision),
        "safety_violation": float(terms_ego["safety_zone"] > 0.0),
        "min_gtc": float(terms_ego["min_gtc"]),
        "clear_time": ego_clear_time(ego, cfg, collision, censor_at),
        "stop": float(bool(stops)),
        "stop_time": float(sum(b - a for a, b in stops)) if stops else math.nan,
        "Q_ego": float(terms_ego["Q"]),
        "Q_opponent": float(terms_opponent["Q"]),
    }


def mean_ci(values: Sequence[float]) -> tuple[float, float, int]:
    """(mean, 95% CI half-width, n) of the finite values (Student's t)."""
    v = np.asarray([x for x in values if x is not None and np.isfinite(x)], dtype=float)
    n = v.size
    if n == 0:
        return math.nan, math.nan, 0
    if n == 1:
        return float(v[0]), math.nan, 1
    return float(v.mean()), float(t_quantile(n - 1) * v.std(ddof=1) / math.sqrt(n)), n


def seed_value(metric: str, episodes: Sequence[Mapping[str, Any]]) -> float:
    """One seed's value of ``metric`` from its episode records."""
    if metric == "min_gtc_p5":
        v = np.asarray([e["min_gtc"] for e in episodes], dtype=float)
        return float(np.percentile(v, 5)) if v.size else math.nan
    v = np.asarray([e.get(metric, math.nan) for e in episodes], dtype=float)
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else math.nan


def aggregate(
    records: Iterable[Mapping[str, Any]],
    keys: Sequence[str] = ("ego", "opponent"),
    seed_key: str = "seed",
    metrics: Sequence[str] = tuple(METRICS),
) -> list[dict[str, Any]]:
    """Means and 95% CIs over seeds of every metric, per group of ``keys``.

    Returns:
        One dict per group (in first-seen order): the keys, ``episodes``, ``seeds``,
        and ``<metric>`` / ``<metric>_ci95`` for each metric.
    """
    groups: dict[tuple, dict[Any, list]] = defaultdict(lambda: defaultdict(list))
    for r in records:
        groups[tuple(r[k] for k in keys)][r[seed_key]].append(r)
    rows = []
    for gkey, by_seed in groups.items():
        row: dict[str, Any] = dict(zip(keys, gkey, strict=True))
        row["episodes"] = sum(len(v) for v in by_seed.values())
        row["seeds"] = len(by_seed)
        for m in metrics:
            mean, ci, _ = mean_ci([seed_value(m, eps) for eps in by_seed.values()])
            row[m], row[f"{m}_ci95"] = mean, ci
        rows.append(row)
    return rows
