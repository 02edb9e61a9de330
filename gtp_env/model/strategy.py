"""Strategies: the 6-vector (x2, y2, x3, y3, v_c, tau) and its normalized action.

A strategy (DESIGN.md section 3) holds the waypoints p2 = (x2, y2) and
p3 = (x3, y3) in the vehicle's canonical frame [m] (``y`` absolute, so the
paper's p2 near (0.4, R + 3.8) is ``y2 = 83.8``), the cruise speed ``v_c``
[m/s] and the wait at the stop line ``tau`` [s] (0 = do not stop). The
environment's action is the same vector mapped affinely onto ``[-1, 1]^6``.
"""

from __future__ import annotations

import numpy as np

from gtp_env.config import ScenarioConfig, StrategyBox

STRATEGY_FIELDS = ("x2", "y2", "x3", "y3", "v_c", "tau")
"""Names of a strategy's columns, in order."""
STRATEGY_DIM = len(STRATEGY_FIELDS)
X2, Y2, X3, Y3, V_C, TAU = range(STRATEGY_DIM)
"""Column of each field: ``strategy[..., V_C]`` is the cruise speed [m/s]."""
P2 = slice(X2, Y2 + 1)
"""Columns of the mid-curve waypoint p2 = (x2, y2) [m]."""
P3 = slice(X3, Y3 + 1)
"""Columns of the curve's end p3 = (x3, y3) [m]."""
WAYPOINTS = slice(X2, Y3 + 1)
"""Columns of both waypoints, the paper's 4-D W_p = (x2, y2, x3, y3) [m]."""
SPEED_PLAN = slice(V_C, TAU + 1)
"""Columns of the speed plan (v_c [m/s], tau [s]), **[choice: speed-plan-strategy]** added to
the paper's W_p."""


def strategy_bounds(box: StrategyBox, R: float) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corner of a route's strategy box in strategy units, shape (6,) each."""
    shift = np.array([0.0, R, 0.0, R, 0.0, 0.0])
    return box.low + shift, box.high + shift


def agent_bounds(cfg: ScenarioConfig, agent: str) -> tuple[np.ndarray, np.ndarray]:
    """Strategy box of ``agent`` ("ego" or "opponent") in strategy units (read-only
    arrays, computed once per configuration object)."""
    cache = cfg.__dict__.setdefault("_agent_bounds", {})  # not a field: eq and hash ignore it
    hit = cache.get(agent)
    if hit is None:
        hit = strategy_bounds(cfg.box(agent), cfg.road.R)
        for a in hit:
            a.setflags(write=False)
        cache[agent] = hit
    return hit


def nominal_strategy(cfg: ScenarioConfig, agent: str, speed: float) -> np.ndarray:
    """Lane-centre waypoints, cruise at ``speed`` [m/s], no wait: shape (6,)."""
    box = cfg.box(agent)
    x2, y2, x3, y3 = box.nominal
    R = cfg.road.R
    v = float(np.clip(speed, box.v_c.low, box.v_c.high))
    return np.array([x2, y2 + R, x3, y3 + R, v, 0.0])


def action_to_strategy(action: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Map a normalized action in [-1, 1]^6 (shape (..., 6)) onto the box [low, high]."""
    a = np.asarray(action, dtype=np.float64)
    return low + 0.5 * (a + 1.0) * (high - low)


def strategy_to_action(strategy: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Inverse of :func:`action_to_strategy`; a degenerate box dimension maps to 0."""
    s = np.asarray(strategy, dtype=np.float64)
    span = high - low
    safe = np.where(span > 0, span, 1.0)
    return np.where(span > 0, 2.0 * (s - low) / safe - 1.0, 0.0)


def check_strategies(
    strategies: np.ndarray, low: np.ndarray, high: np.ndarray, name: str = "strategies"
) -> np.ndarray:
    """Validate a batch of strategies; return it as a float64 array of shape (N, 6).

    Raises:
        ValueError: wrong shape, NaN or infinite entries, or values outside the box
            (each message names the offending row and field and the expected range).
    """
    s = np.asarray(strategies, dtype=np.float64)
    if s.ndim == 1:
        s = s[None, :]
    if s.ndim != 2 or s.shape[1] != STRATEGY_DIM:
        raise ValueError(
            f"{name} must have shape (N, {STRATEGY_DIM}) or ({STRATEGY_DIM},) "
            f"[x2, y2, x3, y3, v_c, tau], got shape {np.shape(strategies)}"
        )
    bad = ~np.isfinite(s)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ValueError(f"{name}[{i}].{STRATEGY_FIELDS[j]} must be finite, got {s[i, j]}")
    tol = 1e-9 * np.maximum(1.0, np.abs(high))
    out = (s < low - tol) | (s > high + tol)
    if out.any():
        i, j = np.argwhere(out)[0]
        raise ValueError(
            f"{name}[{i}].{STRATEGY_FIELDS[j]} = {s[i, j]:.6g} lies outside its strategy box "
            f"[{low[j]:.6g}, {high[j]:.6g}]"
        )
    return np.clip(s, low, high)
