"""The game of one scene as the solver sees it: payoff evaluations, counted and memoized.

:class:`Game` holds the scene, both players' strategy boxes and the solve's deadline,
and answers "Q^p of these strategies against that trajectory of the other player"
(eq. 15) for every search of a solve, fast or reference mode, in two compiled calls
(:mod:`gtp_env.kernels.against`). :class:`PathStore` keeps the fitted paths of a road's
route for every solve of the process (fits are the costliest step of a search, and a
pure function of the waypoints).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from gtp_env.config import AGENTS
from gtp_env.kernels import against, rowtable
from gtp_env.kernels import paths as path_kernel
from gtp_env.kernels import trajectory as trajectory_kernel
from gtp_env.kernels.own_terms import ROUTE_CODE
from gtp_env.kernels.pair import pair_radii
from gtp_env.model.frozen import frozen
from gtp_env.model.pair_reference import NO_INTERACTION_GTC
from gtp_env.model.paths import (
    _HEADINGS,
    _N_ARCS,
    PathBatch,
    _assembly_consts,
    batch_from_packed,
)
from gtp_env.model.payoff import (
    _own,
    assembly_weights,
    pair_sizes_against,
    payoff_against,
    respond_params,
    safety_indicator,
)
from gtp_env.model.rollout import Trajectory, time_grid
from gtp_env.model.scene import Scene, committed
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
        self._against: dict[tuple[str, bytes], tuple] = {}
        """Per player and other trajectory: the table of exact payoffs by strategy row (its
        bits) and the other trajectory's terms, as :func:`gtp_env.kernels.against.respond`
        reads them."""
        self._bounds = {a: rowtable.strategy_table() for a in AGENTS}
        """Per player: lower bounds of Q by strategy (they hold against any other player)."""
        self._player = {a: _player_constants(scene, a) for a in AGENTS}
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
        """``agent``'s rollout of strategies (N, 6) from the scene; one strategy is kept.

        :func:`gtp_env.model.scene.rollout_agent`'s trajectories, with the paths from the
        process's :class:`PathStore`."""
        strategies = np.atleast_2d(strategies)
        if len(strategies) != 1:
            return self._rollout(agent, strategies)
        key = (agent, np.ascontiguousarray(strategies, dtype=np.float64).tobytes())
        hit = self._rollouts.get(key)
        if hit is None:
            hit = self._rollouts[key] = self._rollout(agent, strategies)
        return hit

    def _rollout(self, agent: str, strategies: np.ndarray) -> Trajectory:
        """The rollout of ``plan_speeds`` and ``trajectory_of``, to the last bit, in one
        compiled call (:func:`gtp_env.kernels.trajectory.roll_rows`) on the stored paths."""
        s = committed(self.scene, agent, strategies)  # validated
        st, player, time_cfg = self.scene.vehicle(agent), self.cfg.player(agent), self.cfg.time
        seg, feasible, max_abs_kappa, _, s_end = self._stores[agent].packed(s[:, WAYPOINTS])
        n = len(s)
        s_out, v_out, skipped, xc, yc, thc, kappa, x, y, th = trajectory_kernel.roll_rows(
            seg, s_end, np.full(n, float(st.s)), np.full(n, float(st.v)),
            np.ascontiguousarray(s[:, V_C]), np.ascontiguousarray(s[:, TAU]),
            self._player[agent]["params"], time_cfg.n_steps, path_kernel.GL_U, path_kernel.GL_W2,
        )  # fmt: skip
        a = np.zeros_like(v_out)
        a[:, :-1] = np.diff(v_out, axis=1) / time_cfg.dt
        return frozen(
            Trajectory, t=time_grid(v_out.shape[1], time_cfg.dt), s=s_out, v=v_out, a=a, x=x,
            y=y, theta=th, xc=xc, yc=yc, thetac=thc, kappa=kappa,
            feasible=feasible, max_abs_kappa=max_abs_kappa,
            stop_skipped=skipped, route=player.route, approach=player.approach,
            vehicle=player.vehicle, cache={},
        )  # fmt: skip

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
        process's :class:`PathStore`, the payoffs from two compiled calls
        (:mod:`gtp_env.kernels.against`): the numbers of
        :func:`gtp_env.model.payoff.strategy_payoffs_against`, to the last bit.
        """
        strategies = np.ascontiguousarray(np.atleast_2d(strategies), dtype=np.float64)
        key = (agent, trajectory_key(other))
        terms = self._against.get(key)
        if terms is None:
            terms = self._against[key] = _other_terms(self.cfg, agent, other)
        memo, other_arrays, oz, sizes = terms
        c = self._player[agent]
        n = len(strategies)
        self.evaluations += n
        iwork = np.empty((3, n), dtype=np.int64)
        fwork = np.empty((3, n))
        use_above = above is not None
        bars = np.ascontiguousarray(above, dtype=np.float64) if use_above else fwork[0]
        bounds = self._bounds[agent]
        st = self._stores[agent]
        m, n_kept, min_gtc, zone, own = against.respond(
            strategies, bars, use_above, memo, bounds, st.index, st.seg, st.rows, st.feasible,
            st.count, st.fit, c["player"], c["params"], other_arrays, oz, sizes, iwork, fwork,
        )  # fmt: skip
        if m:
            i_safe = safety_indicator(min_gtc, c["g_crit"])  # eq. 9, numpy's exp
            against.finish(
                strategies, m, n_kept, i_safe, zone, own, c["weights"], memo, bounds, iwork, fwork
            )
        return fwork[against.Q]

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


def _player_constants(scene: Scene, agent: str) -> dict[str, Any]:
    """What :func:`gtp_env.kernels.against.respond` reads of ``agent`` in ``scene``."""
    cfg = scene.config
    st = scene.vehicle(agent)
    fixed = st.waypoints is not None
    route = ROUTE_CODE[cfg.player(agent).route]
    wp = st.waypoints if fixed else (0.0, 0.0, 0.0, 0.0)
    player = [st.s, st.v, route, cfg.time.n_steps, float(fixed), float(agent == "ego"), *wp]
    return {
        "params": respond_params(cfg, agent),
        "player": np.array(player, dtype=np.float64),  # gtp_env.kernels.against.PLAYER
        "weights": assembly_weights(cfg),
        "g_crit": cfg.safety.g_crit,
    }


def _other_terms(cfg: Any, agent: str, other: Trajectory) -> tuple:
    """A new table of exact payoffs of ``agent``'s rows against ``other``, and the other
    trajectory's arrays and the pair kernel's sizes (ego first) as
    :func:`gtp_env.kernels.against.respond` reads them."""
    terms = _own(other, cfg)
    arrays = np.stack([other.x, other.y, terms["cos"], terms["sin"], terms["D"]])  # (5, 1, T)
    zone = np.ascontiguousarray(terms["in_zone"], dtype=np.bool_)
    size = pair_sizes_against(agent, other, terms["d"], cfg)
    sizes = np.array([*size, *pair_radii(*size[:4]), NO_INTERACTION_GTC], dtype=np.float64)
    return rowtable.strategy_table(), arrays, zone, sizes


class PathStore:
    """Fitted paths of one route and road, by waypoints: the solver's costliest step.

    A left turn's two G2 fits take tens of microseconds; the searches of a solve, and of
    the solves after it in an episode, visit the same waypoints again (their steps are
    fixed fractions of a fixed unit). The store keeps up to ``capacity`` paths (then
    starts over): a pure cache, so a solve's answer does not depend on what it holds.
    Its paths are ``build_paths``' (approach and exit 250 m), fitted and looked up in
    compiled code (:func:`gtp_env.kernels.against.stored_paths`).
    """

    def __init__(self, route: str, lane_width: float, R: float, capacity: int = 32768) -> None:
        self.route, self.lane_width, self.R, self.capacity = route, lane_width, R, capacity
        self.index = rowtable.waypoint_table()
        """A waypoint row's bits -> its slot."""
        self.seg = np.empty((7, capacity, _N_ARCS[route] + 2))
        """The stored paths' segments (:attr:`~gtp_env.model.paths.PathBatch.packed`)."""
        self.rows = np.empty((3, capacity))
        """s_end, max_abs_kappa, curve_end of each slot."""
        self.feasible = np.empty(capacity, dtype=np.bool_)
        self.count = np.zeros(1, dtype=np.int64)
        """Slots in use."""
        th1, th2, th3 = _HEADINGS[route]
        code = path_kernel.ROUTE_CODES[route]
        consts = _assembly_consts(route, float(lane_width), float(R), 250.0, 250.0)
        self.fit = np.concatenate([[code, lane_width / 2.0, R, th1, th2, th3, 250.0], consts])
        """:data:`gtp_env.kernels.against.STORE`."""

    def _indices(self, waypoints: np.ndarray) -> np.ndarray:
        """Store slots of waypoint rows (N, 4), the missing rows fitted and kept."""
        waypoints = np.ascontiguousarray(waypoints, dtype=np.float64)
        idx = np.empty(len(waypoints), dtype=np.int64)
        nfit = len(against.FIT)
        against.stored_paths(
            waypoints, waypoints.view(np.int64), self.index, self.seg, self.rows,
            self.feasible, self.count, self.fit[:nfit], self.fit[nfit:], path_kernel.GL_U,
            path_kernel.GL_W2, idx,
        )  # fmt: skip
        return idx

    def known(self, waypoints: np.ndarray) -> np.ndarray:
        """(N,) bool: each row of ``waypoints`` (N, 4) is in the store."""
        b = rowtable.bits(waypoints)
        idx = np.empty(len(b), dtype=np.int64)
        rowtable.lookup_paths(b, self.index, idx, np.empty(len(b), dtype=np.int64))
        return idx >= 0

    def packed(self, waypoints: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(seg, feasible, max_abs_kappa, curve_end, s_end)`` of waypoint rows (N, 4) [m],
        finite (the solver's: in the box), as new arrays: the segments (7, N, K)
        (:attr:`~gtp_env.model.paths.PathBatch.packed`), then (N,) each; the rows not in
        the store are fitted and kept (each distinct row once)."""
        idx = self._indices(waypoints)
        seg = self.seg.take(idx, axis=1)  # (7, N, K), a new C-contiguous array
        s_end, kappa, curve_end = self.rows.take(idx, axis=1)
        return seg, self.feasible.take(idx), kappa, curve_end, s_end

    def paths(self, waypoints: np.ndarray) -> PathBatch:
        """The :class:`~gtp_env.model.paths.PathBatch` of waypoint rows (N, 4) [m]
        (:meth:`packed`'s): ``build_paths``' paths, field by field."""
        return batch_from_packed(*self.packed(waypoints))


_STORES: dict[tuple, PathStore] = {}


def path_store(route: str, lane_width: float, R: float) -> PathStore:
    """The process's :class:`PathStore` of a route on a road (one per road: solves of
    different scenes on the same road share it)."""
    key = (route, float(lane_width), float(R))
    store = _STORES.get(key)
    if store is None:
        store = _STORES[key] = PathStore(route, float(lane_width), float(R))
    return store
