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
) -> tuple[np.ndarray, float, float]:
    """Batched pattern search for ``agent``'s best response (eqs. 3.a/3.b).

    Hooke-Jeeves in the strategy's own units (metres, m/s, s): each iteration tries
    the route's moves (:data:`MOVES`: every coordinate; on a left turn also waypoint
    diagonals and valley moves, since the curvature limit leaves narrow valleys across
    several coordinates, see :func:`compass_moves`) and pattern moves along the last
    improvement; the step halves on failure. Several starts are searched side by side
    until every step is below ``race_step``; the best of them is then refined alone.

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

    Returns:
        ``(strategy, Q, Q_start)``: the best strategy found, its payoff, and the payoff
        of ``start`` (so ``Q_start - Q`` is the improvement).
    """
    low, high = game.bounds[agent]
    moves = MOVES[game.cfg.player(agent).route]
    x0 = np.clip(np.asarray(start, dtype=np.float64), low, high)
    # the wait is discontinuous at 0 (tau = 0 means no stop): always try the other side
    hop = x0.copy()
    hop[TAU] = 0.0 if x0[TAU] > 0.0 else min(high[TAU], 0.3)
    cand = [x0, hop]
    if n_starts == 1:
        # one search only (warm starts): both sides of the wait at a few cruise speeds,
        # since leaving a stop may pay only together with a slower cruise, two moves a
        # local search does not make at once
        for base in (x0, hop):
            for v in np.linspace(low[V_C], high[V_C], 5):
                c = base.copy()
                c[V_C] = v
                cand.append(c)
    if game.scene.vehicle(agent).waypoints is None:  # waypoints still free: try the fast ones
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
        above = np.concatenate([np.full(len(t), fx[i]) for i, t in trials])
        q = game.payoffs_against(agent, np.concatenate([t for _, t in trials]), other, above)
        at = 0
        for i, t in trials:
            qi = q[at : at + len(t)]
            at += len(t)
            k = int(qi.argmin())
            if qi[k] < fx[i] - 1e-12:
                last[i] = t[k] - x[i]
                x[i], fx[i] = t[k], float(qi[k])
            else:
                last[i] = 0.0
                steps[i] /= 2.0
    best = int(np.argmin(fx))
    return x[best], float(fx[best]), q_start
