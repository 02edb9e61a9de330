"""Human-driver models with the shared interface: gap acceptance and random.

``GapAcceptanceAgent`` is the classic gap-acceptance driver: it predicts the
other vehicle driving on at its current speed (the other's nominal strategy),
and its own nominal crossing; it goes when the predicted time gap between the
two vehicles' occupancy of the conflict zone is at least its threshold, and
otherwise yields (stops at the line, or slows down when it can no longer stop).
Presets: ``cautious`` (4 s), ``normal`` (2.5 s), ``aggressive`` (1.2 s).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.base import role_and_scene
from gtp_env.model.payoff import in_conflict_zone
from gtp_env.model.rollout import stop_position
from gtp_env.model.scene import rollout_agent
from gtp_env.model.strategy import STRATEGY_DIM, TAU, V_C, agent_bounds, strategy_to_action

PRESETS = {"cautious": 4.0, "normal": 2.5, "aggressive": 1.2}
"""Accepted time gap of each preset [s] (**[choice: gap-acceptance-presets]**: the paper has
no human-driver model; three gaps that span a cautious to an aggressive driver)."""

_OTHER = {"ego": "opponent", "opponent": "ego"}


def _occupancy(mask: np.ndarray, t: np.ndarray) -> tuple[float, float] | None:
    """[t_enter, t_clear] of the first occupancy of the conflict zone, or None."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return None
    return float(t[idx[0]]), float(t[idx[-1]])


def time_gap(zone_a: tuple[float, float] | None, zone_b: tuple[float, float] | None) -> float:
    """Time separating two occupancies of the conflict zone [s] (inf if one never enters,
    negative when they overlap)."""
    if zone_a is None or zone_b is None:
        return np.inf
    return max(zone_b[0] - zone_a[1], zone_a[0] - zone_b[1])


class GapAcceptanceAgent:
    """Goes when the predicted time gap in the conflict zone is at least ``threshold``.

    Args:
        preset: ``"cautious"``, ``"normal"`` or ``"aggressive"`` (threshold 4, 2.5, 1.2 s).
        threshold: accepted gap [s], overrides the preset.
        wait: wait asked at the stop line when yielding [s] (re-decided at every decision).
        desired_speed: cruise speed when going [m/s] (None: the speed at the first decision).
    """

    def __init__(
        self,
        preset: str = "normal",
        threshold: float | None = None,
        wait: float = 1.0,
        desired_speed: float | None = None,
    ) -> None:
        if preset not in PRESETS:
            raise ValueError(f"unknown preset {preset!r}; expected one of {sorted(PRESETS)}")
        self.threshold = PRESETS[preset] if threshold is None else float(threshold)
        if not self.threshold >= 0:
            raise ValueError(f"threshold must be a non-negative time [s], got {threshold!r}")
        self.preset, self.wait, self.desired_speed = preset, float(wait), desired_speed
        self._speed: float | None = None
        self.last_gap: float | None = None

    def reset(self, seed: int | None = None) -> None:
        self._speed = self.desired_speed
        self.last_gap = None

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        agent, scene = role_and_scene(info)
        me = scene.vehicle(agent)
        if self._speed is None:
            self._speed = max(me.v, 1.0)
        low, high = agent_bounds(scene.config, agent)
        go = scene.nominal(agent)
        go[V_C] = float(np.clip(self._speed, low[V_C], high[V_C]))
        own = rollout_agent(scene, agent, go)
        other = rollout_agent(scene, _OTHER[agent], scene.nominal(_OTHER[agent]))
        t = own.t
        gap = time_gap(
            _occupancy(in_conflict_zone(own, scene.config)[0], t),
            _occupancy(in_conflict_zone(other, scene.config)[0], t),
        )
        self.last_gap = gap
        if gap >= self.threshold or me.s > stop_position(own.vehicle) + 0.5:
            strategy = go  # accept the gap, or already past the line: go on
        else:
            strategy = go.copy()
            can_stop = me.v**2 / (2 * own.vehicle.b_max) <= stop_position(own.vehicle) - me.s + 1.0
            if can_stop:
                strategy[TAU] = float(np.clip(self.wait, max(low[TAU], 0.05), high[TAU]))
            else:
                strategy[V_C] = low[V_C]  # too late to stop at the line: brake
        return np.clip(strategy_to_action(strategy, low, high), -1, 1).astype(np.float32)


class RandomAgent:
    """Uniformly random normalized actions (continuous), or random lattice indices.

    Args:
        n_actions: for a discrete environment, the lattice size K (None: continuous).
    """

    def __init__(self, n_actions: int | None = None) -> None:
        self.n_actions = n_actions
        self._rng = np.random.default_rng()

    def reset(self, seed: int | None = None) -> None:
        """A seed restarts the draws; None continues them (as a Gymnasium env's reset), so
        that an env seeded once replays its episodes, this opponent's actions included."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> Any:
        if self.n_actions is not None:
            return int(self._rng.integers(self.n_actions))
        return self._rng.uniform(-1.0, 1.0, STRATEGY_DIM).astype(np.float32)
