"""The game of one scene as the solver sees it: payoff evaluations, counted and memoized.

:class:`Game` holds the scene, both players' strategy boxes and the solve's deadline,
and answers "Q^p of these strategies against that trajectory of the other player"
(eq. 15) for every search of a solve, fast or reference mode. :class:`PathStore` keeps
the fitted paths of a road's route for every solve of the process (fits are the costliest
step of a search, and a pure function of the waypoints).
"""

from __future__ import annotations

import math
import time

import numpy as np

from gtp_env.config import AGENTS
from gtp_env.model.paths import PathBatch, batch_from_packed, build_paths
from gtp_env.model.payoff import payoff_against, respond_params, strategy_payoffs_against
from gtp_env.model.rollout import Trajectory
from gtp_env.model.scene import Scene, committed, rollout_agent
from gtp_env.model.strategy import (
    TAU,
    V_C,
    WAYPOINTS,
    action_to_strategy,
    agent_bounds,
    strategy_to_action,
)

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
        self._params = {a: respond_params(self.cfg, a) for a in AGENTS}
        """Per player: the constants of its payoff evaluations."""
        road = self.cfg.road
        self._stores = {
            a: path_store(self.cfg.player(a).route, road.lane_width, road.R) for a in AGENTS
        }
        """Per player: the fitted paths of its route, shared by every solve on this road."""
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
        best). A row whose lower bound of Q already reaches it gets that bound instead of
        Q: then both are ``>= above``, so which move improves, and by how much, is the same
        as with Q (the search's path is unchanged). The bound is
        :func:`gtp_env.model.payoff.payoff_lower_bound` from the row's speed plan, or a
        weaker one from its speed limits alone when that already reaches ``above`` (the
        plan is then skipped too: :mod:`gtp_env.kernels.respond`). The paths come from the
        process's :class:`PathStore`, the payoffs from one compiled call
        (:func:`gtp_env.model.payoff.strategy_payoffs_against`).
        """
        strategies = np.ascontiguousarray(np.atleast_2d(strategies), dtype=np.float64)
        memo = self._memo.setdefault((agent, trajectory_key(other)), {})
        bounds = self._bounds.setdefault(agent, {})
        keys = row_keys(strategies)  # each row's bytes
        self.evaluations += len(keys)
        q = list(map(memo.get, keys))  # Python floats, None where not known yet
        if None not in q:
            return np.array(q, dtype=np.float64)
        missing = [i for i, qi in enumerate(q) if qi is None]
        # the rows not known yet, each distinct strategy once (by first occurrence) with
        # the highest payoff it must be compared with; a row whose known bound already
        # reaches its threshold gets the bound
        need: dict[bytes, list] = {}  # key -> [first row, threshold]
        todo: list[int] = []  # the rows that wait for need's values
        if above is None:
            todo = missing
            for i in missing:
                k = keys[i]
                if k not in need:
                    need[k] = [i, -math.inf]
        else:
            bars = np.asarray(above, dtype=np.float64).tolist()
            bound_of = bounds.get
            for i in missing:
                k = keys[i]
                bar = bars[i]
                b = bound_of(k)
                if b is not None and b >= bar:
                    q[i] = b
                    continue
                todo.append(i)
                row = need.get(k)
                if row is None:
                    need[k] = [i, bar]
                elif bar > row[1]:
                    row[1] = bar
        if not need:
            return np.array(q, dtype=np.float64)
        rows = np.array([r for r, _ in need.values()], dtype=np.intp)
        s = committed(self.scene, agent, strategies.take(rows, axis=0), check=False)  # in the box
        thresholds = None if above is None else np.array([t for _, t in need.values()])
        st = self.scene.vehicle(agent)
        values, exact = strategy_payoffs_against(
            agent,
            self._paths(agent, s[:, WAYPOINTS]),
            s[:, V_C],
            s[:, TAU],
            st.s,
            st.v,
            other,
            self.cfg,
            thresholds,
            self._params[agent],
        )
        for k, qi, e in zip(need, values.tolist(), exact.tolist(), strict=True):
            (memo if e else bounds)[k] = qi
        for i in todo:
            k = keys[i]
            q[i] = memo[k] if k in memo else bounds[k]
        return np.array(q, dtype=np.float64)

    def _paths(self, agent: str, waypoints: np.ndarray) -> PathBatch:
        """The paths of waypoint rows (N, 4), from the store of fitted paths."""
        return self._stores[agent].paths(waypoints)

    def payoffs_of(self, agent: str, own: Trajectory, other: Trajectory) -> np.ndarray:
        """Q of ``agent``'s rolled-out trajectories (N) against the other's one, shape (N,)."""
        self.evaluations += len(own)
        return payoff_against(agent, own, other, self.cfg)


def row_keys(a: np.ndarray) -> list[bytes]:
    """Each row of a C-contiguous float64 array (N, M) as its ``8 M`` bytes (dict keys)."""
    return a.view(np.dtype((np.void, a.itemsize * a.shape[1]))).ravel().tolist()


def trajectory_key(traj: Trajectory) -> bytes:
    """What the other player's one-row trajectory contributes to a payoff: its poses and
    speeds, as bytes (cached on the trajectory)."""
    key = traj.cache.get("memo_key")
    if key is None:
        key = traj.cache["memo_key"] = b"".join(
            np.ascontiguousarray(a).tobytes() for a in (traj.x, traj.y, traj.theta, traj.v)
        )
    return key


class PathStore:
    """Fitted paths of one route and road, by waypoints: the solver's costliest step.

    A left turn's two G2 fits take tens of microseconds; the searches of a solve, and of
    the solves after it in an episode, visit the same waypoints again (their steps are
    fixed fractions of a fixed unit). The store keeps up to ``capacity`` paths (then
    starts over): a pure cache, so a solve's answer does not depend on what it holds.
    """

    def __init__(self, route: str, lane_width: float, R: float, capacity: int = 32768) -> None:
        self.route, self.lane_width, self.R, self.capacity = route, lane_width, R, capacity
        self._index: dict[bytes, int] = {}
        self._seg: np.ndarray | None = None  # (7, capacity, K)
        self._rows = np.empty((3, capacity))  # s_end, max_abs_kappa, curve_end
        self._feasible = np.empty(capacity, dtype=np.bool_)

    def known(self, waypoints: np.ndarray) -> np.ndarray:
        """(N,) bool: each row of ``waypoints`` (N, 4) is in the store."""
        index = self._index
        return np.array([k in index for k in row_keys(waypoints)], dtype=bool)

    def paths(self, waypoints: np.ndarray) -> PathBatch:
        """The :class:`~gtp_env.model.paths.PathBatch` of waypoint rows (N, 4) [m], finite
        (the solver's: in the box); the rows not in the store are fitted
        (:func:`gtp_env.model.paths.build_paths`) and kept."""
        waypoints = np.ascontiguousarray(waypoints, dtype=np.float64)
        keys = row_keys(waypoints)
        idx = list(map(self._index.get, keys))  # None where not in the store
        if None in idx:
            idx = self._fit(waypoints, keys, idx)
        idx = np.array(idx, dtype=np.intp)
        seg = self._seg.take(idx, axis=1)  # (7, N, K), a new C-contiguous array
        s_end, kappa, curve_end = self._rows.take(idx, axis=1)
        return batch_from_packed(seg, self._feasible.take(idx), kappa, curve_end, s_end)

    def _fit(self, waypoints: np.ndarray, keys: list[bytes], idx: list) -> list[int]:
        """Fit and keep the rows of ``waypoints`` whose ``idx`` is None (each distinct row
        once, by first occurrence); the store indices of all rows."""
        index = self._index
        missing: dict[bytes, int] = {}
        for i, j in enumerate(idx):
            if j is None:
                missing.setdefault(keys[i], i)
        if len(index) + len(missing) > self.capacity:  # full: start over
            index.clear()
            missing = {}
            for i, k in enumerate(keys):
                missing.setdefault(k, i)
        rows = np.array(list(missing.values()), dtype=np.intp)
        new = build_paths(
            self.route,
            waypoints.take(rows, axis=0),
            self.lane_width,
            self.R,
            check=False,
            cache=False,
        )
        if self._seg is None:
            self._seg = np.empty((7, self.capacity, new.n_segments))
        at = len(index)
        end = at + len(rows)
        self._seg[:, at:end] = new.packed
        self._rows[0, at:end] = new.s_end
        self._rows[1, at:end] = new.max_abs_kappa
        self._rows[2, at:end] = new.curve_end
        self._feasible[at:end] = new.feasible
        for j, k in enumerate(missing, start=at):
            index[k] = j
        return list(map(index.get, keys))


_STORES: dict[tuple, PathStore] = {}


def path_store(route: str, lane_width: float, R: float) -> PathStore:
    """The process's :class:`PathStore` of a route on a road (one per road: solves of
    different scenes on the same road share it)."""
    key = (route, float(lane_width), float(R))
    store = _STORES.get(key)
    if store is None:
        store = _STORES[key] = PathStore(route, float(lane_width), float(R))
    return store
