"""The shield's arithmetic: candidate plans and their time separation in highway-env's strips.

Our compact intersection is not highway-env's, so a gap in our geometry does not
guarantee one there **[choice: highway-shield]**. The adapter (:mod:`agents.highway.adapter`)
therefore checks every :class:`Candidate` plan in highway-env's own geometry: the
time window in which the ego occupies a threat's lane strip must be ``margin``
seconds apart from the window in which the threat occupies the ego's strip
(:func:`strip_separation`). Windows are ``(t_in, t_out)`` pairs [s], None when
the strip is never entered.
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as dataclass_field
from typing import Any

import numpy as np
from highway_env.vehicle.kinematics import Vehicle

from agents.highway.road import CONFLICT_GAP

Window = tuple[float, float]
"""An occupancy window ``(t_in, t_out)`` [s]; ``t_out`` is inf when it never leaves."""
Strip = tuple[Window | None, float, float] | tuple[Window | None, float, float, float]
"""A threat's strip as the shield checks it: the threat's predicted occupancy of the ego's
strip, and where the ego enters and clears the threat's strip (highway-env arc length) [m];
optionally the time from which the ego's plan is checked against it [s] (before it, the
bodies are, :mod:`agents.highway.footprint`)."""

MAX_STRETCH = float(Vehicle.LENGTH) + CONFLICT_GAP + 5.0
"""Longest strip occupancy checked by the shield (merging routes share the exit lane
over tens of metres: after the merge, car following takes over) [m]."""
MERGE_STRETCH = float(Vehicle.LENGTH) + CONFLICT_GAP
"""Strip occupancy checked for a car merging into the ego's exit lane: one body length
past the merge point (then the one behind follows the one ahead) [m]."""


@dataclass
class Candidate:
    """One speed plan of the ego and how it fares in each game."""

    source: str
    """``"agent"`` (a game's equilibrium plan), ``"go"`` (cruise at v_max), ``"yield"``
    (brake to rest before a conflict strip, wait, go) or ``"sequence"`` (a sequence of
    highway-env actions, :func:`agents.highway.plans.action_sequences`)."""
    t: np.ndarray
    """Time grid of the rollout [s]."""
    v: np.ndarray
    """Planned speed [m/s] on ``t``."""
    s_hw: np.ndarray
    """Planned highway-env arc length [m] on ``t``."""
    strategy: np.ndarray | None = None
    """Its strategy (6,) in our model (None for the yield plans)."""
    Q: list[float] = dataclass_field(default_factory=list)
    """The ego's payoff Q in each game (eq. 15; nan for the yield plans)."""
    separation: list[float] = dataclass_field(default_factory=list)
    """Time between the ego's and the threat's occupancy of each other's strip in
    highway-env's geometry, per game [s] (negative: they overlap; inf: no overlap)."""

    first: Any = None
    """The action a ``"sequence"`` plan sends now (meta-action index or acceleration
    [m/s^2]); None for the other plans."""

    def safe(self, margin: float) -> bool:
        """No predicted overlap within ``margin`` seconds in any game."""
        return all(sep >= margin for sep in self.separation)


def occupancy_window(t: np.ndarray, s: np.ndarray, enter: float, clear: float) -> Window | None:
    """``(t_in, t_out)`` while ``s`` (T,) lies in ``[enter, clear]`` (t_out inf: never leaves)."""
    inside = (s >= enter) & (s <= clear)
    idx = np.flatnonzero(inside)
    if idx.size == 0:
        return None
    t_in = float(t[idx[0]])
    after = np.flatnonzero(s[idx[0] :] > clear)
    t_out = float(t[idx[0] + after[0]]) if after.size else np.inf
    return t_in, t_out


def window_union(a: Window | None, b: Window | None) -> Window | None:
    """The smallest window holding both (None when both are empty)."""
    if a is None or b is None:
        return a if b is None else b
    return min(a[0], b[0]), max(a[1], b[1])


def separation(a: Window | None, b: Window | None) -> float:
    """Time between two occupancy windows [s]: negative when they overlap, inf when one is empty."""
    if a is None or b is None:
        return np.inf
    return max(b[0] - a[1], a[0] - b[1])


def strip_separation(strip: Strip | None, t: np.ndarray, s_hw: np.ndarray) -> float:
    """Time between the ego's occupancy of a threat's strip and the threat's of the ego's [s].

    ``t`` (T,) [s] and ``s_hw`` (T,) [m] are the ego's plan in highway-env arc length;
    no strip (nobody to check against) gives inf.
    """
    if strip is None:
        return np.inf
    o_win, enter, clear, *rest = strip
    if rest and rest[0] > 0.0:  # only the plan from then on
        m = t >= rest[0]
        if not m.any():
            return np.inf
        t, s_hw = t[m], s_hw[m]
    return separation(occupancy_window(t, s_hw, enter, clear), o_win)


def check_separation(check: Any, t: np.ndarray, s_hw: np.ndarray) -> float:
    """A plan's separation [s] from one check of the shield: a :data:`Strip` (a tuple), a
    :class:`~agents.highway.footprint.Footprint` (its ``separation``) or None (inf)."""
    if check is None or isinstance(check, tuple):
        return strip_separation(check, t, s_hw)
    return float(check.separation(t, s_hw))


def yield_plans(
    s_ego: float,
    v: float,
    t: np.ndarray,
    launch: np.ndarray,
    strips: list[Strip | None],
    margin: float,
    stop_decel: float,
) -> list[Candidate]:
    """Yield plans: brake to rest, wait, then pull away (speed ``launch`` from rest).

    One plan per place to stop: 0.5 m before each strip entry ahead that the
    braking (at most ``stop_decel`` [m/s^2]) can still stop before, and as soon as
    possible (0.8 ``stop_decel``; where the ego stands when at rest). Each
    waits for the first start time (0.5 s grid) after which pulling away
    keeps the ``margin`` [s] with every threat's strip; plans without one within
    the horizon are dropped.

    Args:
        s_ego: the ego's highway-env arc length [m]; v: its speed [m/s].
        t: the plans' time grid (T,) [s]; launch: speed (T,) pulling away from rest
            (:func:`agents.highway.actuator.launch_profile`) [m/s].
        strips: the strip of each checked game (None: nobody to check), and the
            footprints of the body check (:func:`check_separation`).
    """
    entries = sorted(
        {st[1] - 0.5 for st in strips if isinstance(st, tuple) and st[1] - 0.5 > s_ego}
    )
    b_soon = 0.8 * stop_decel
    stops = [s_ego + v * v / (2.0 * b_soon)] + entries
    d_launch = np.concatenate([[0.0], np.cumsum(0.5 * (launch[1:] + launch[:-1]) * np.diff(t))])
    out = []
    for stop in stops:
        gap = stop - s_ego
        b = v * v / (2.0 * gap) if gap > 1e-6 else np.inf
        if v > 1e-3 and b > stop_decel:
            continue
        t_rest = v / b if v > 1e-3 else 0.0
        brake = np.where(t < t_rest, v * t - 0.5 * b * t * t, gap) if v > 1e-3 else 0.0 * t
        v_brake = np.maximum(v - b * t, 0.0) if v > 1e-3 else 0.0 * t
        for t_go in np.arange(np.ceil(t_rest / 0.5) * 0.5, float(t[-1]), 0.5):
            tau = np.maximum(t - t_go, 0.0)
            s_t = s_ego + brake + np.interp(tau, t, d_launch)
            v_t = np.where(t < t_go, v_brake, np.interp(tau, t, launch))
            if all(check_separation(st, t, s_t) >= margin for st in strips):
                out.append(Candidate("yield", t, v_t, s_t))
                break
    return out


def safe_meta_actions(
    responses: dict[int, np.ndarray],
    plan: Candidate,
    s_ego: float,
    t_win: np.ndarray,
    d_max: float | None,
    strips: list[Strip | None],
    margin: float,
    stop_decel: float,
    v_max: float,
) -> set[int]:
    """Meta actions that keep the shield's margin, held over the window then continued.

    After the window (at the reached ``s1, v1``) the ego either goes on with
    the plan's speed changes (``v1 + v_plan(t) - v_plan(w)``) or brakes to
    rest at 0.8 ``stop_decel`` [m/s^2]; an action is kept when one of the two keeps
    the ``margin`` [s], so that the next decision still has a safe way out. With
    ``d_max`` [m] (a car ahead), actions that cover more than that over the
    window are dropped first. When no action keeps the margin: the one with
    the largest separation.

    Args:
        responses: each meta action's speed response on ``t_win`` [m/s], by action index
            (:meth:`agents.highway.actuator.Actuator.meta_responses`).
        plan: the plan chosen; s_ego: the ego's highway-env arc length [m].
        t_win: the window's time grid [s]; strips: the strip of each checked game.
        v_max: the speed limit of the plan's continuation [m/s].
    """
    c = plan
    w = float(t_win[-1])
    after = c.t > w
    dv_plan = np.interp(c.t, c.t, c.v) - float(np.interp(w, c.t, c.v))
    b = 0.8 * stop_decel
    seps, dists = {}, {}
    for i, v in responses.items():
        d = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t_win))])
        s1, v1 = s_ego + float(d[-1]), float(v[-1])
        head = s_ego + np.interp(c.t, t_win, d)
        tau = np.maximum(c.t - w, 0.0)
        go_v = np.clip(v1 + dv_plan, 0.0, v_max)
        go_s = s1 + np.concatenate([[0.0], np.cumsum(0.5 * (go_v[1:] + go_v[:-1]) * np.diff(c.t))])
        go_s = go_s - float(np.interp(w, c.t, go_s)) + s1
        brake_s = s1 + np.where(v1 - b * tau > 0, v1 * tau - 0.5 * b * tau * tau, v1 * v1 / (2 * b))
        best = -np.inf
        for tail in (go_s, brake_s):
            s_hw = np.where(after, tail, head)
            sep = min((check_separation(st, c.t, s_hw) for st in strips), default=np.inf)
            best = max(best, sep)
        seps[i], dists[i] = best, float(d[-1])
    pool = set(seps)
    if d_max is not None:
        pool = {i for i in pool if dists[i] <= d_max + 0.25} or {min(dists, key=dists.get)}
    ok = {i for i in pool if seps[i] >= margin}
    return ok or {max(pool, key=seps.get)}
