"""The game of one scene as the solver sees it: payoff evaluations, counted and memoized.

:class:`Game` holds the scene, both players' strategy boxes and the solve's deadline,
and answers "Q^p of these strategies against that trajectory of the other player"
(eq. 15) for every search of a solve, fast or reference mode.
"""

from __future__ import annotations

import math
import time

import numpy as np

from gtp_env.config import AGENTS
from gtp_env.model.payoff import payoff_against, payoff_lower_bound
from gtp_env.model.rollout import Trajectory, trajectory_of
from gtp_env.model.scene import Scene, plan_agent, rollout_agent
from gtp_env.model.strategy import action_to_strategy, agent_bounds, strategy_to_action

OTHER = {"ego": "opponent", "opponent": "ego"}
"""The other player of each player."""


class Game:
    """Payoff evaluations of one scene, counted and memoized, with the players' boxes.

    The searches of a solve revisit strategies (the confirming round of the
    alternating best responses repeats the previous search, pattern moves come back,
    moves clipped at the box collapse onto the centre): many candidates of a solve are
    a strategy already evaluated against the same trajectory of the other player.
    Their payoffs are looked up, not recomputed; a row's payoff does not depend on the
    batch it is computed in, so the answer is unchanged.
    """

    def __init__(self, scene: Scene, deadline: float | None) -> None:
        self.scene = scene
        self.cfg = scene.config
        self.bounds = {a: agent_bounds(self.cfg, a) for a in AGENTS}
        self.evaluations = 0
        """Strategies evaluated (memo hits included)."""
        self.deadline = deadline
        self._memo: dict[tuple[str, bytes], dict[bytes, float]] = {}
        self._bounds: dict[str, dict[bytes, float]] = {}
        """Per player: lower bounds of Q by strategy (they hold against any other player)."""
        self._rollouts: dict[tuple[str, bytes], Trajectory] = {}
        """One-strategy rollouts by player and strategy: each best response rolls the other
        player out, who often has not moved since (and the answer is rolled out again)."""

    def out_of_time(self) -> bool:
        """Whether the solve's deadline has passed (never without a budget)."""
        return self.deadline is not None and time.perf_counter() >= self.deadline

    def to_strategy(self, agent: str, action: np.ndarray) -> np.ndarray:
        """Strategies (..., 6) of normalized actions (..., 6), clipped into [-1, 1] first."""
        return action_to_strategy(np.clip(action, -1.0, 1.0), *self.bounds[agent])

    def to_action(self, agent: str, strategy: np.ndarray) -> np.ndarray:
        """Normalized actions (..., 6) of strategies (..., 6) in ``agent``'s box."""
        return strategy_to_action(strategy, *self.bounds[agent])

    def rollout(self, agent: str, strategies: np.ndarray) -> Trajectory:
        """``agent``'s rollout of strategies (N, 6) from the scene; one strategy is kept."""
        strategies = np.atleast_2d(strategies)
        if len(strategies) != 1:
            return rollout_agent(self.scene, agent, strategies)
        key = (agent, np.ascontiguousarray(strategies, dtype=np.float64).tobytes())
        hit = self._rollouts.get(key)
        if hit is None:
            hit = self._rollouts[key] = rollout_agent(self.scene, agent, strategies)
        return hit

    def payoffs_against(
        self,
        agent: str,
        strategies: np.ndarray,
        other: Trajectory,
        above: np.ndarray | None = None,
    ) -> np.ndarray:
        """Q of ``agent``'s strategies (N, 6) against the other's one trajectory, shape (N,).

        ``above`` (N,): the payoff each row must get under to matter (a search's current
        best). A row whose lower bound (:func:`gtp_env.model.payoff.payoff_lower_bound`, from its
        path and speed profile) already reaches it gets that bound instead of Q, without
        the sampling and the pair terms: then both are ``>= above``, so which move
        improves, and by how much, is the same as with Q (the search's path is unchanged).
        """
        strategies = np.ascontiguousarray(np.atleast_2d(strategies), dtype=np.float64)
        memo = self._memo.setdefault((agent, trajectory_key(other)), {})
        bounds = self._bounds.setdefault(agent, {})
        raw, width = strategies.tobytes(), 8 * strategies.shape[1]
        keys = [raw[k : k + width] for k in range(0, len(raw), width)]  # each row's bytes
        q = [memo.get(k, math.nan) for k in keys]  # Python floats: no per-element numpy
        bars = None if above is None else np.asarray(above, dtype=np.float64).tolist()
        if bars is not None:  # bounds already known to be high enough
            for i, k in enumerate(keys):
                if q[i] != q[i] and bounds.get(k, -math.inf) >= bars[i]:
                    q[i] = bounds[k]
        todo = [i for i, qi in enumerate(q) if qi != qi]  # NaN: not known yet
        if not todo:
            self.evaluations += len(strategies)
            return np.array(q, dtype=np.float64)
        first: dict[bytes, int] = {}  # distinct strategies, by first occurrence
        need: dict[bytes, float] = {}  # the highest payoff each must be compared with
        for i in todo:
            first.setdefault(keys[i], i)
            if bars is not None:
                need[keys[i]] = max(need.get(keys[i], -math.inf), bars[i])
        rows = np.array(list(first.values()))
        profiles = plan_agent(self.scene, agent, strategies[rows], check=False)  # in the box
        if bars is not None:
            veh = self.cfg.player(agent).vehicle
            bound = payoff_lower_bound(
                profiles.v, profiles.paths.max_abs_kappa, profiles.paths.feasible, veh, self.cfg
            )
            low = bound < np.array([need[keys[i]] for i in rows.tolist()])
            for i, b in zip(rows[~low].tolist(), bound[~low].tolist(), strict=True):
                bounds[keys[i]] = b
            self.evaluations += int((~low).sum())
            rows = rows[low]
            if not low.all():
                profiles = profiles.take(low)
        if rows.size:
            traj = trajectory_of(self.cfg, agent, profiles)
            for i, qi in zip(
                rows.tolist(), self.payoffs_of(agent, traj, other).tolist(), strict=True
            ):
                memo[keys[i]] = qi
        for i in todo:
            q[i] = memo[keys[i]] if keys[i] in memo else bounds[keys[i]]
        self.evaluations += len(strategies) - len(first)
        return np.array(q, dtype=np.float64)

    def payoffs_of(self, agent: str, own: Trajectory, other: Trajectory) -> np.ndarray:
        """Q of ``agent``'s rolled-out trajectories (N) against the other's one, shape (N,)."""
        self.evaluations += len(own)
        return payoff_against(agent, own, other, self.cfg)


def trajectory_key(traj: Trajectory) -> bytes:
    """What the other player's one-row trajectory contributes to a payoff: its poses and
    speeds, as bytes (cached on the trajectory)."""
    key = traj.cache.get("memo_key")
    if key is None:
        key = traj.cache["memo_key"] = b"".join(
            np.ascontiguousarray(a).tobytes() for a in (traj.x, traj.y, traj.theta, traj.v)
        )
    return key
