"""A player's best response (eqs. 3.a, 3.b) by a batched pattern search, as fast mode runs it.

:func:`local_best_response` minimizes one player's payoff Q^p (eq. 15) over its 6-D
strategy box against the other player's one trajectory: Hooke-Jeeves in the
strategy's own units, several starts raced side by side. :data:`MOVES` are its
moves per route, :data:`STEP_SCALE` its unit step per strategy field, and
:func:`good_waypoints` the extra starts on the gentlest waypoints of the box.
"""

from __future__ import annotations

import itertools

import numpy as np

from agents.gtp.config import SolverConfig
from agents.gtp.game import Game
from gtp_env.model.paths import build_paths
from gtp_env.model.rollout import Trajectory
from gtp_env.model.scene import Scene
from gtp_env.model.strategy import (
    SPEED_PLAN,
    STRATEGY_DIM,
    TAU,
    V_C,
    WAYPOINTS,
    X2,
    X3,
    Y2,
    Y3,
    agent_bounds,
)


def compass_moves(route: str) -> np.ndarray:
    """Unit moves of the pattern search on a route (times the step and ``STEP_SCALE``).

    Every route: each coordinate +-1, and the speed fields v_c and tau also +-2 (16).
    A straight route's best waypoints are its lane centre, which coordinate moves reach.
    A left turn adds the waypoint diagonals (y2, y3), (x2, x3), (x2, y2), (x3, y3) and
    the (y2, x3) moves (+-1/2, +-1) and (+-1/4, +-1) (40 in all): the curvature limit
    leaves the best waypoints of a free left turn in narrow valleys across several
    coordinates, one of which lowers p2 by a quarter to a half of what it moves p3
    outwards. A right turn, whose curve depends on p3 only, adds the (x3, y3) diagonals.
    (How these moves were chosen, and what they gain: the README's solver section.)
    """
    eye = np.eye(STRATEGY_DIM)
    moves = [eye, -eye, 2 * eye[SPEED_PLAN], -2 * eye[SPEED_PLAN]]  # and +-2 in v_c and tau
    diagonals = {
        "straight": (),
        "right": ((X3, Y3),),
        "left": ((Y2, Y3), (X2, X3), (X2, Y2), (X3, Y3)),
    }[route]
    for dims in diagonals:
        for signs in itertools.product((1.0, -1.0), repeat=len(dims)):
            d = np.zeros(STRATEGY_DIM)
            d[list(dims)] = signs
            moves.append(d[None, :])
    if route == "left":
        valley = np.zeros((4, STRATEGY_DIM))
        valley[:, Y2] = (-0.5, 0.5, -0.25, 0.25)
        valley[:, X3] = -1.0
        moves += [valley, -valley]
    return np.concatenate(moves)


MOVES = {route: compass_moves(route) for route in ("left", "straight", "right")}
"""Pattern-search moves per route (:func:`compass_moves`)."""
STEP_SCALE = np.empty(STRATEGY_DIM)
"""Unit step of the local search per strategy field: waypoints 0.25 m, v_c 0.5 m/s, tau 0.5 s."""
STEP_SCALE[WAYPOINTS] = 0.25
STEP_SCALE[SPEED_PLAN] = 0.5


SPEED_MOVES = {route: m[~np.any(m[:, WAYPOINTS] != 0.0, axis=1)] for route, m in MOVES.items()}
"""The moves of :data:`MOVES` that change the speed plan only (a player whose waypoints are
committed has no others: its waypoint moves would evaluate its committed path again)."""


COORDINATE_MOVES = {
    route: m[np.count_nonzero(m[:, WAYPOINTS], axis=1) <= 1] for route, m in MOVES.items()
}
"""The moves of :data:`MOVES` that change one coordinate at a time."""


def player_moves(game: Game, agent: str) -> np.ndarray:
    """The pattern-search moves of ``agent`` in ``game``'s scene: its route's, or the speed
    plan's alone once its waypoints are committed."""
    route = game.cfg.player(agent).route
    return MOVES[route] if game.scene.vehicle(agent).waypoints is None else SPEED_MOVES[route]


def canonical(game: Game, agent: str, strategy: np.ndarray) -> np.ndarray:
    """``strategy`` (6,) clipped into ``agent``'s box, with its committed waypoints if any
    (what its rollout drives), as a new array."""
    low, high = game.bounds[agent]
    x = np.clip(np.asarray(strategy, dtype=np.float64), low, high)
    wp = game.scene.vehicle(agent).waypoints
    if wp is not None:
        x[WAYPOINTS] = wp
    return x


_WAYPOINT_CACHE: dict[tuple, np.ndarray] = {}


def good_waypoints(scene: Scene, agent: str, count: int = 6, grid: int = 7) -> np.ndarray:
    """The ``count`` waypoint sets (x2, y2, x3, y3) of the agent's box with the gentlest
    curves, shape (count, 4): extra starts of the best-response search.

    The box is gridded (``grid`` levels per coordinate) and the feasible paths ranked by
    their peak curvature: the lateral-acceleration cap makes it the turn's speed limit, and
    the curvature limit leaves the good waypoints in narrow valleys a local search finds
    hard to follow. The choice depends on the scenario only, so it is cached per road,
    box and vehicle.
    """
    cfg = scene.config
    player = cfg.player(agent)
    key = (
        player.route,
        cfg.road,
        player.vehicle,
        cfg.safety.v_max,
        repr(cfg.box(agent)),
        count,
        grid,
    )
    hit = _WAYPOINT_CACHE.get(key)
    if hit is not None:
        return hit
    low, high = agent_bounds(cfg, agent)
    lo, hi = low[WAYPOINTS], high[WAYPOINTS]
    axes = [np.linspace(lo[i], hi[i], grid) for i in range(len(lo))]
    wp = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
    wp = np.concatenate([scene.nominal(agent)[None, WAYPOINTS], wp])
    paths = build_paths(player.route, wp, cfg.road.lane_width, cfg.road.R)
    veh = player.vehicle
    ok = paths.feasible & (paths.max_abs_kappa <= veh.kappa_max)
    cost = np.where(ok, paths.max_abs_kappa, np.inf)
    order = np.argsort(cost, kind="stable")[:count]
    out = wp[order[np.isfinite(cost[order])]]
    if len(out) == 0:
        out = wp[:1]
    _WAYPOINT_CACHE[key] = out
    return out


def local_best_response(
    game: Game,
    agent: str,
    start: np.ndarray,
    other: Trajectory,
    *,
    iters: int,
    step: float,
    min_step: float = SolverConfig.search_min_step,
    race_step: float = SolverConfig.race_step,
    pool: tuple[np.ndarray, Trajectory | None] | None = None,
    n_starts: int = SolverConfig.search_starts,
    explore: bool = True,
    cheap_first: bool = False,
    shrink: float = 2.0,
    report: dict | None = None,
) -> tuple[np.ndarray, float, float]:
    """Batched pattern search for ``agent``'s best response (eqs. 3.a/3.b).

    Hooke-Jeeves in the strategy's own units (metres, m/s, s): each iteration tries
    the route's moves (:data:`MOVES`: every coordinate; on a left turn also waypoint
    diagonals and valley moves, since the curvature limit leaves narrow valleys across
    several coordinates, see :func:`compass_moves`) and pattern moves along the last
    improvement; the step shrinks (halves, by default) on failure. Several starts are
    searched side by side until every step is below ``race_step``; the best of them is
    then refined alone.

    Args:
        game: the scene's evaluations.
        agent: the player who moves.
        start: its current strategy (6,).
        other: the other player's rolled-out strategy (one row).
        iters: iterations; step, min_step: initial and smallest step factor
            (times ``STEP_SCALE``); race_step: step factor below which only the best
            start goes on.
        pool: ``(strategies (P, 6), their trajectories or None)`` tried first, so the
            search is global at the pool's resolution (it hops to another basin when one
            is better); without trajectories they are rolled out as needed.
        n_starts: searches run side by side (1: the best candidate only; 2: also the best
            of the other wait basin, stopping or not; 3: also the best candidate on other
            waypoints than those two).
        explore: try the other side of the wait, other cruise speeds and the gentlest
            waypoints as starts too (False: ``start`` alone, e.g. the best row of a
            :func:`best_deviation` that already tried them).
        cheap_first: poll the moves that keep the current path (the speed plan's) and the
            pattern moves first, the others (each a new path to fit) only when none of
            those gains: an opportunistic poll; a step still shrinks only after every
            move failed. Which moves are polled depends on the search alone, never on
            what is cached, so two agents solving one game take the same steps.
        shrink: factor the step is divided by after a failed poll (> 1).
        report: a dict that gets ``"converged"``: whether the search ended because no
            move at its smallest step gained (False: ``iters`` or the budget ran out).

    Returns:
        ``(strategy, Q, Q_start)``: the best strategy found, its payoff, and the payoff
        of ``start`` (so ``Q_start - Q`` is the improvement).
    """
    low, high = game.bounds[agent]
    moves = player_moves(game, agent)
    x0 = canonical(game, agent, start)
    # the wait is discontinuous at 0 (tau = 0 means no stop): always try the other side
    hop = x0.copy()
    hop[TAU] = 0.0 if x0[TAU] > 0.0 else min(high[TAU], 0.3)
    cand = [x0, hop] if explore else [x0]
    if n_starts == 1 and explore:
        # one search only (warm starts): both sides of the wait at a few cruise speeds,
        # since leaving a stop may pay only together with a slower cruise, two moves a
        # local search does not make at once
        for base in (x0, hop):
            for v in _speed_levels(low[V_C], high[V_C]):
                c = base.copy()
                c[V_C] = v
                cand.append(c)
    if explore and game.scene.vehicle(agent).waypoints is None:  # free waypoints: the fast ones
        for wp in good_waypoints(game.scene, agent):
            for base in (x0, hop):
                c = base.copy()
                c[WAYPOINTS] = wp
                cand.append(c)
    cand = np.stack(cand)
    q = game.payoffs_against(agent, cand, other)
    q_start = float(q[0])
    if pool is not None:
        strategies, trajectories = pool
        if trajectories is None:  # not rolled out (warm starts): evaluated as needed
            # with one start only the best candidate matters: a pool strategy that cannot
            # get under the best so far may keep its lower bound (never selected)
            above = np.nextafter(q.min(), np.inf) if n_starts == 1 else np.inf
            q_pool = game.payoffs_against(agent, strategies, other, np.full(len(strategies), above))
        else:
            q_pool = game.payoffs_of(agent, trajectories, other)
        cand = np.concatenate([cand, strategies])
        q = np.concatenate([q, q_pool])
    # starts searched side by side: the best stopping and the best non-stopping candidate
    # (the two basins of the wait), so a better basin is found after refinement
    starts = []
    for mask in (cand[:, TAU] <= 0.0, cand[:, TAU] > 0.0):
        if mask.any():
            k = int(np.flatnonzero(mask)[np.argmin(q[mask])])
            starts.append((cand[k].copy(), float(q[k])))
    if n_starts >= 3:  # and the best candidate on other waypoints than those
        used = np.stack([xs[0][WAYPOINTS] for xs in starts])
        other_wp = ~np.any(np.all(cand[:, None, WAYPOINTS] == used[None], axis=2), axis=1)
        if other_wp.any():
            k = int(np.flatnonzero(other_wp)[np.argmin(q[other_wp])])
            starts.append((cand[k].copy(), float(q[k])))
    starts.sort(key=lambda xs: xs[1])
    starts = starts[:n_starts]
    x = np.stack([xs[0] for xs in starts])  # (S, 6)
    fx = np.array([xs[1] for xs in starts])
    steps = np.full(len(x), float(step))
    last = np.zeros_like(x)
    pattern = np.array([[1.0], [2.0], [4.0]])
    for _ in range(iters):
        if len(x) > 1 and (steps <= race_step).all():  # the race is over: refine the winner
            keep = int(np.argmin(fx))
            x, fx, steps, last = (a[keep : keep + 1] for a in (x, fx, steps, last))
        live = steps >= min_step
        if game.out_of_time() or not live.any():
            break
        trials = []
        for i in np.flatnonzero(live):
            t = x[i][None, :] + steps[i] * STEP_SCALE * moves
            if last[i].any():
                t = np.concatenate([t, x[i] + last[i][None, :] * pattern])
            trials.append((i, t.clip(low, high)))  # (the methods: less call overhead)
        if cheap_first:  # the moves on the current path (no new fit) and the pattern first
            known = []
            for i, t in trials:
                k = np.all(t[:, WAYPOINTS] == x[i][WAYPOINTS], axis=1)
                if last[i].any():
                    k[-len(pattern) :] = True
                known.append(k)
            polls = [
                [(i, t[k]) for (i, t), k in zip(trials, known, strict=True)],
                [(i, t[~k]) for (i, t), k in zip(trials, known, strict=True)],
            ]
        else:
            polls = [trials]
        failed = {i: True for i, _ in trials}
        for poll in polls:
            poll = [(i, t) for i, t in poll if failed[i] and len(t)]
            if not poll:
                continue
            above = np.concatenate([np.full(len(t), fx[i]) for i, t in poll])
            q = game.payoffs_against(agent, np.concatenate([t for _, t in poll]), other, above)
            at = 0
            for i, t in poll:
                qi = q[at : at + len(t)]
                at += len(t)
                k = int(qi.argmin())
                if qi[k] < fx[i] - 1e-12:
                    last[i] = t[k] - x[i]
                    x[i], fx[i] = t[k], float(qi[k])
                    failed[i] = False
        for i, fail in failed.items():
            if fail:
                last[i] = 0.0
                steps[i] /= shrink
    if report is not None:  # every step below the smallest: no move at it gains
        report["converged"] = bool((steps < min_step).all())
    best = int(np.argmin(fx))
    return x[best], float(fx[best]), q_start


CHECK_SCALES = (1.0, 4.0, 16.0)
"""Step factors of the moves of :func:`best_deviation`, times its ``step`` (fast mode's
``later_step``: 1/32, 1/8 and 1/2 of :data:`STEP_SCALE`)."""


def best_deviation(
    game: Game,
    agent: str,
    x0: np.ndarray,
    other: Trajectory,
    *,
    step: float,
    tol: float,
    pool: np.ndarray | None = None,
) -> tuple[np.ndarray, float, float, float | None]:
    """Whether ``agent`` gains more than ``tol`` by leaving ``x0``: a cheap check of eq. 4
    for one player, before any search.

    The rows: the route's moves around ``x0`` at step factors :data:`CHECK_SCALES` times
    ``step``; the other side of the wait (no wait, or a wait of one time step and of
    0.3 s), each at five cruise speeds; the gentlest waypoints (:func:`good_waypoints`)
    with ``x0``'s speed plan and with each other side; and ``pool``. The rows on ``x0``'s
    path and the pool's are evaluated first; the rows with new paths (fitted, the costly
    part) only when those gain no more than ``tol``. A row whose lower bound of Q cannot
    get ``tol`` under ``Q(x0)`` keeps its bound.

    Args:
        game: the scene's evaluations; agent: the player; x0: its strategy (6,);
        other: the other player's one trajectory; step: the moves' base step factor;
        tol: the gain that counts; pool: (P, 6) strategies tried too.

    Returns:
        ``(strategy, Q, Q_start, step)``: the best row found, its payoff (exact when it
        gains more than ``tol``), the payoff of ``x0``, and the step factor of the move
        that found it (None: another basin, or no gain).
    """
    low, high = game.bounds[agent]
    x0 = canonical(game, agent, x0)
    q0 = float(game.payoffs_against(agent, x0[None, :], other)[0])
    hops = []  # the other side of the wait: stopping is discontinuous at tau = 0
    for w in (0.0,) if x0[TAU] > 0.0 else (game.cfg.time.dt, 0.3):
        h = x0.copy()
        h[TAU] = min(high[TAU], w)
        hops.append(h)
    offsets, ends = _check_offsets(game, agent, step)
    speeds = _speed_levels(low[V_C], high[V_C])
    good = (
        good_waypoints(game.scene, agent) if game.scene.vehicle(agent).waypoints is None else None
    )
    n_pool = 0 if pool is None else len(pool)
    bases = [x0, *hops]
    n_good = 0 if good is None else len(good)
    cand = np.empty((len(offsets) + len(hops) + len(bases) * (len(speeds) + n_good) + n_pool, 6))
    np.add(x0, offsets, out=cand[: len(offsets)])  # the moves at each scale
    at = len(offsets)
    for h in hops:
        cand[at] = h
        at += 1
    for base in bases:  # each side of the wait at five cruise speeds
        cand[at : at + len(speeds)] = base
        cand[at : at + len(speeds), V_C] = speeds
        at += len(speeds)
    for base in bases if good is not None else ():  # and on the gentlest waypoints
        cand[at : at + n_good] = base
        cand[at : at + n_good, WAYPOINTS] = good
        at += n_good
    if pool is not None:
        cand[at:] = pool
    np.clip(cand, low, high, out=cand)
    cheap = np.all(cand[:, WAYPOINTS] == x0[WAYPOINTS], axis=1)
    cheap[len(cand) - n_pool :] = True
    q = np.full(len(cand), np.inf)
    for rows in (np.flatnonzero(cheap), np.flatnonzero(~cheap)):
        if rows.size:
            q[rows] = game.payoffs_against(agent, cand[rows], other, np.full(rows.size, q0 - tol))
        if q0 - q.min() > tol:  # a gain already: the rows with new paths can wait
            break
    k = int(np.argmin(q))
    if q[k] >= q0:
        return x0, q0, q0, None
    scale = np.searchsorted(ends, k, side="right")
    return cand[k], float(q[k]), q0, CHECK_SCALES[scale] * step if scale < len(ends) else None


_OFFSETS: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}


def _check_offsets(game: Game, agent: str, step: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`best_deviation`'s moves, each scale of :data:`CHECK_SCALES` times ``step``
    times :data:`STEP_SCALE` (stacked, read-only), and where each scale's rows end; kept
    per route, commitment and step (every check of a solve asks for them)."""
    committed_wp = game.scene.vehicle(agent).waypoints is not None
    key = (game.cfg.player(agent).route, committed_wp, float(step))
    hit = _OFFSETS.get(key)
    if hit is None:
        moves = player_moves(game, agent)
        scaled = [f * step * STEP_SCALE * moves for f in CHECK_SCALES]
        offsets = np.concatenate(scaled)
        offsets.flags.writeable = False
        hit = _OFFSETS[key] = (offsets, np.cumsum([len(c) for c in scaled]))
    return hit


_SPEEDS: dict[tuple[float, float], np.ndarray] = {}


def _speed_levels(low: float, high: float) -> np.ndarray:
    """Five cruise speeds evenly over ``[low, high]`` [m/s] (read-only, kept per box)."""
    key = (float(low), float(high))
    hit = _SPEEDS.get(key)
    if hit is None:
        hit = _SPEEDS[key] = np.linspace(low, high, 5)
        hit.flags.writeable = False
    return hit
