"""GTP-UDrive solver: a generalized Nash equilibrium of the crossing game (paper eqs. 3-5).

Each player p minimizes its payoff Q^p (eq. 15) over its strategy box, given
the other's strategy (eqs. 3.a, 3.b). A generalized Nash equilibrium (eq. 4)
is a joint strategy where neither can improve alone, i.e. where the
Nikaido-Isoda gap (eq. 5)

    J(s^v, s^o) = [Q^v(s^v, s^o) - min_s Q^v(s, s^o)]_+ + [Q^o(s^v, s^o) - min_s Q^o(s^v, s)]_+

is zero. The paper minimizes J with Particle Swarm Optimization over the joint
strategy space. Two modes:

- ``mode="reference"``: the paper taken literally: an outer PSO over the joint
  space minimizes J, each J evaluated with two inner PSOs (the ``min`` terms).
  For validation and as the speed baseline.
- ``mode="fast"`` (default): the same fixed point, far sooner.
  1. *Pool game*: both players' strategies on a pool (nominal waypoints x a
     grid of cruise speeds and waits) are rolled out once; the payoff
     bimatrix of the pool gives every pure equilibrium of the pool exactly.
  2. *Selection*: candidates are ranked by a rule that depends on the scene
     alone (lowest J, then the lower sum of both payoffs, then a fixed order),
     never on the seed, so two agents solving the same game independently
     pick the same equilibrium (who yields to whom).
  3. *Refinement*: alternating best responses from the selected pool pair,
     each a batched pattern search over the full 6-D strategy (waypoints
     included), until neither player improves by more than ``tol``. A player's
     first search races three starts through the coarse steps; its later ones
     start from its last best response with fine steps.
  Warm-started (receding horizon), step 1 is skipped and the refinement starts
  from the last equilibrium. Fast mode uses fixed search directions: it is
  deterministic and seed-independent.

Both modes are anytime: with ``budget_ms`` they return their best point when
the budget ends. Strategies are 6-vectors (x2, y2, x3, y3, v_c, tau), see
:mod:`gtp_env.model.strategy`; the search runs on the normalized action cube.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gtp_env.checks import check_int
from gtp_env.config import AGENTS
from gtp_env.model.payoff import payoff_against, payoff_lower_bound, payoff_matrix
from gtp_env.model.rollout import Trajectory, trajectory_of
from gtp_env.model.scene import Scene, plan_agent, rollout_agent
from gtp_env.model.strategy import action_to_strategy, agent_bounds, strategy_to_action

OTHER = {"ego": "opponent", "opponent": "ego"}


# --------------------------------------------------------------------------- #
# Configuration and result
# --------------------------------------------------------------------------- #


_COUNT_FIELDS = ("pool_speeds", "max_rounds", "max_candidates", "search_iters", "warm_iters",
                 "swarm", "iters", "inner_swarm", "inner_iters")  # fmt: skip
"""Fields of :class:`SolverConfig` that count something (integers >= 1)."""
_REAL_FIELDS = ("tol", "search_step", "warm_step", "inertia", "c_personal", "c_social")
"""Fields of :class:`SolverConfig` that are finite numbers >= 0."""


def _is_real(x: Any) -> bool:
    return isinstance(x, int | float | np.integer | np.floating) and not isinstance(x, bool)


@dataclass(frozen=True)
class SolverConfig:
    """Settings of :func:`solve`."""

    mode: str = "fast"
    """``"fast"`` or ``"reference"`` (the paper's nested PSO)."""
    budget_ms: float | None = None
    """Wall-time budget of one solve [ms]; None = run to convergence."""
    seed: int = 0
    """Seed of the reference PSO (fast mode is deterministic and ignores it)."""
    tol: float = 2e-4
    """Improvement below which a best response counts as converged [-]."""
    # fast mode
    pool_speeds: int = 14
    """Cruise-speed levels in the pool game (evenly spaced over the v_c box)."""
    pool_waits: tuple[float, ...] = (0.0, 1.0, 2.5, 4.5)
    """Waits at the stop line in the pool game [s]."""
    max_rounds: int = 5
    """Alternating best-response rounds of the refinement."""
    max_candidates: int = 4
    """Pool equilibria refined, in rank order, until one converges."""
    search_iters: int = 16
    """Iterations of one local best-response search (about 45 candidates per start each)."""
    search_step: float = 1.0
    """Initial step factor of the local search (times its per-field unit step) [-]."""
    search_min_step: float = 0.02
    """Step factor at which a local search stops (5 mm in waypoints, 1 cm/s in v_c) [-].
    Against 0.01: 14% faster fast solves, the same certified J on 96 of 100 scenes."""
    search_starts: int = 3
    """Starts a player's first best-response search of a cold solve runs side by side: the
    best candidate that does not stop, the best that stops, and the best on other waypoints
    than those two (1-3)."""
    race_step: float = 0.25
    """Step factor below which a search follows its best start only [-]. The starts race
    through the coarse steps, the winner alone goes down to ``search_min_step``. With
    ``later_starts`` 1, against two starts in every search run to the end: certified
    J <= 1e-3 on 95% against 93% of the held-out scenes 100-199 and on 99% against 96% of
    scenes 0-99, at the same speed."""
    later_starts: int = 1
    """Starts of a player's later searches in the same refinement, which begin at its own
    best response of the round before (1-3). One start: 20% faster fast solves than three,
    certified J <= 1e-3 on 95% against 96% of scenes 100-199, 99% on scenes 0-99 for both."""
    later_step: float = 0.03125
    """Initial step factor of those later searches, cold or warm (at least
    ``search_min_step``) [-]: they start at a converged search's answer, so only fine
    moves (and the candidates' basin hops) remain.
    Against the initial step (1.0 cold, 0.5 warm): 10-17% faster fast solves and 13-20%
    faster warm re-solves, the same certified misses on scenes 0-199 (one warm fewer)."""
    warm_step: float = 0.5
    """Initial step factor when warm-started (receding horizon) [-]."""
    warm_iters: int = 8
    """Iterations of each local search when warm-started."""
    # reference mode
    swarm: int = 16
    """Particles of the outer PSO (joint strategies)."""
    iters: int = 20
    """Iterations of the outer PSO."""
    inner_swarm: int = 16
    """Particles of each inner best-response PSO."""
    inner_iters: int = 12
    """Iterations of each inner PSO."""
    inertia: float = 0.72
    """PSO inertia weight [-]."""
    c_personal: float = 1.49
    """PSO cognitive coefficient [-]."""
    c_social: float = 1.49
    """PSO social coefficient [-]."""

    def __post_init__(self) -> None:
        if self.mode not in ("fast", "reference"):
            raise ValueError(f"mode must be 'fast' or 'reference', got {self.mode!r}")
        if self.budget_ms is not None and not (_is_real(self.budget_ms) and self.budget_ms > 0):
            raise ValueError(f"budget_ms must be positive [ms] or None, got {self.budget_ms!r}")
        for name in _COUNT_FIELDS:
            check_int(name, getattr(self, name), 1)
        if not (isinstance(self.seed, int | np.integer) and 0 <= self.seed < 2**63):
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        for name in _REAL_FIELDS:
            value = getattr(self, name)
            if not (_is_real(value) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        waits = self.pool_waits
        if not (isinstance(waits, tuple | list) and waits
                and all(_is_real(w) and math.isfinite(w) and w >= 0 for w in waits)):  # fmt: skip
            raise ValueError(
                f"pool_waits must be a non-empty list of waits >= 0 [s], got {waits!r}"
            )
        for name in ("search_starts", "later_starts"):
            if getattr(self, name) not in (1, 2, 3):
                raise ValueError(f"{name} must be 1, 2 or 3, got {getattr(self, name)!r}")
        if not 0 <= self.race_step <= self.search_step:
            raise ValueError(
                f"race_step must be in [0, search_step = {self.search_step}], got "
                f"{self.race_step!r}"
            )
        if not 0 < self.later_step <= self.search_step:
            raise ValueError(
                f"later_step must be in (0, search_step = {self.search_step}], got "
                f"{self.later_step!r}"
            )
        if not 0 < self.search_min_step <= self.search_step:
            raise ValueError(
                f"search_min_step must be in (0, search_step = {self.search_step}], got "
                f"{self.search_min_step!r}"
            )


@dataclass(frozen=True)
class Equilibrium:
    """A solver's answer: a joint strategy, its gap J (eq. 5), payoffs and their terms."""

    ego: np.ndarray
    """Ego strategy (x2, y2, x3, y3, v_c, tau), canonical frame [m, m, m, m, m/s, s]."""
    opponent: np.ndarray
    """Opponent strategy, same layout."""
    J: float
    """Nikaido-Isoda gap of eq. 5 as estimated by the solver's own best-response search."""
    Q: dict[str, float]
    """Payoff Q^p (eq. 15) of each player."""
    terms: dict[str, dict[str, float]]
    """Every payoff term of each player (see :mod:`gtp_env.model.payoff`)."""
    gaps: dict[str, float]
    """Each player's improvement found by its last best-response search [-]."""
    iterations: int
    """Refinement rounds (fast) or outer PSO iterations (reference)."""
    evaluations: int
    """Strategy evaluations (one strategy against one other) spent."""
    wall_time: float
    """Wall time of the solve [s]."""
    mode: str
    """Solver mode."""
    label: str = ""
    """Who yields: ``"ego yields"``, ``"opponent yields"`` or ``"no conflict"``."""
    info: dict[str, Any] = field(default_factory=dict)
    """Extra diagnostics (pool equilibria found, budget hit, ...)."""

    def strategy(self, agent: str) -> np.ndarray:
        return self.ego if agent == "ego" else self.opponent


# --------------------------------------------------------------------------- #
# Evaluation helpers
# --------------------------------------------------------------------------- #


class _Game:
    """Payoff evaluations of one scene, counted and memoized, with the players' boxes.

    The searches of a solve revisit strategies (the confirming round of the
    alternating best responses repeats the previous search, pattern moves come back,
    moves clipped at the box collapse onto the centre): about half the candidates of a
    default-scene solve are a strategy already evaluated against the same trajectory
    of the other player. Their payoffs are looked up, not recomputed; a row's payoff
    does not depend on the batch it is computed in, so the answer is unchanged.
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
        return self.deadline is not None and time.perf_counter() >= self.deadline

    def to_strategy(self, agent: str, action: np.ndarray) -> np.ndarray:
        return action_to_strategy(np.clip(action, -1.0, 1.0), *self.bounds[agent])

    def to_action(self, agent: str, strategy: np.ndarray) -> np.ndarray:
        return strategy_to_action(strategy, *self.bounds[agent])

    def rollout(self, agent: str, strategies: np.ndarray) -> Trajectory:
        strategies = np.atleast_2d(strategies)
        if len(strategies) != 1:
            return rollout_agent(self.scene, agent, strategies)
        key = (agent, np.ascontiguousarray(strategies, dtype=np.float64).tobytes())
        hit = self._rollouts.get(key)
        if hit is None:
            hit = self._rollouts[key] = rollout_agent(self.scene, agent, strategies)
        return hit

    def payoffs_against(
        self, agent: str, strategies: np.ndarray, other: Trajectory,
        above: np.ndarray | None = None,
    ) -> np.ndarray:  # fmt: skip
        """Q of ``agent``'s strategies (N, 6) against the other's one trajectory, shape (N,).

        ``above`` (N,): the payoff each row must get under to matter (a search's current
        best). A row whose lower bound (:func:`gtp_env.model.payoff.payoff_lower_bound`, from its
        path and speed profile) already reaches it gets that bound instead of Q, without
        the sampling and the pair terms: then both are ``>= above``, so which move
        improves, and by how much, is the same as with Q (the search's path is unchanged).
        """
        strategies = np.ascontiguousarray(np.atleast_2d(strategies), dtype=np.float64)
        memo = self._memo.setdefault((agent, _trajectory_key(other)), {})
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
            bound = payoff_lower_bound(profiles.v, profiles.paths.max_abs_kappa,
                                       profiles.paths.feasible, veh, self.cfg)  # fmt: skip
            low = bound < np.array([need[keys[i]] for i in rows.tolist()])
            for i, b in zip(rows[~low].tolist(), bound[~low].tolist(), strict=True):
                bounds[keys[i]] = b
            self.evaluations += int((~low).sum())
            rows = rows[low]
            if not low.all():
                profiles = profiles.take(low)
        if rows.size:
            traj = trajectory_of(self.cfg, agent, profiles)
            for i, qi in zip(rows.tolist(), self.payoffs_of(agent, traj, other).tolist(),
                             strict=True):  # fmt: skip
                memo[keys[i]] = qi
        for i in todo:
            q[i] = memo[keys[i]] if keys[i] in memo else bounds[keys[i]]
        self.evaluations += len(strategies) - len(first)
        return np.array(q, dtype=np.float64)

    def payoffs_of(self, agent: str, own: Trajectory, other: Trajectory) -> np.ndarray:
        """Q of ``agent``'s rolled-out trajectories (N) against the other's one, shape (N,)."""
        self.evaluations += len(own)
        return payoff_against(agent, own, other, self.cfg)


def _trajectory_key(traj: Trajectory) -> bytes:
    """What the other player's one-row trajectory contributes to a payoff: its poses and
    speeds, as bytes (cached on the trajectory)."""
    key = traj.cache.get("memo_key")
    if key is None:
        key = traj.cache["memo_key"] = b"".join(
            np.ascontiguousarray(a).tobytes() for a in (traj.x, traj.y, traj.theta, traj.v)
        )
    return key


def _compass_moves(route: str) -> np.ndarray:
    """Unit moves of the pattern search on a route (times the step and ``STEP_SCALE``).

    Every route: each coordinate +-1, and the speed fields v_c and tau also +-2 (16).
    A straight route's best waypoints are its lane centre, which coordinate moves reach.
    A left turn adds the waypoint diagonals (y2, y3), (x2, x3), (x2, y2), (x3, y3) and
    the (y2, x3) moves (+-1/2, +-1) and (+-1/4, +-1) (40 in all): the curvature limit
    leaves the best waypoints of a free left turn in narrow valleys across several
    coordinates, one of which lowers p2 by a quarter to a half of what it moves p3
    outwards (the misses of the 2026-12-15 solver). A right turn, whose curve depends
    on p3 only, adds the (x3, y3) diagonals.

    Fast solves certifying J <= 1e-3 (certificate budget 2048), with these moves
    against the 2026-12-15 moves (48 on both routes, three-waypoint diagonals
    included): 96% against 91% on the scenes 0-99 of ``benchmarks/bench_solver.py``'s
    draw, and 94% against 88% on the scenes 50-99, held out when the ratios were
    chosen. The three-waypoint diagonals (x2, y2, x3), (x2, y2, y3), which those misses
    had called for, are redundant next to the valley moves: without them the solves
    are 22-27% faster with the same misses on the 200 scenes 0-199.
    """
    eye = np.eye(6)
    moves = [eye, -eye, 2 * eye[4:], -2 * eye[4:]]  # and +-2 in v_c and tau
    diagonals = {"straight": (), "right": ((2, 3),),
                 "left": ((1, 3), (0, 2), (0, 1), (2, 3))}[route]  # fmt: skip
    for dims in diagonals:
        for signs in itertools.product((1.0, -1.0), repeat=len(dims)):
            d = np.zeros(6)
            d[list(dims)] = signs
            moves.append(d[None, :])
    if route == "left":
        valley = np.zeros((4, 6))
        valley[:, 1] = (-0.5, 0.5, -0.25, 0.25)  # y2
        valley[:, 2] = -1.0  # x3
        moves += [valley, -valley]
    return np.concatenate(moves)


MOVES = {route: _compass_moves(route) for route in ("left", "straight", "right")}
"""Pattern-search moves per route (:func:`_compass_moves`)."""
STEP_SCALE = np.array([0.25, 0.25, 0.25, 0.25, 0.5, 0.5])
"""Unit step of the local search per strategy field: waypoints [m], v_c [m/s], tau [s]."""


def local_best_response(
    game: _Game,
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
    several coordinates, see :func:`_compass_moves`) and pattern moves along the last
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
    hop[5] = 0.0 if x0[5] > 0.0 else min(high[5], 0.3)
    cand = [x0, hop]
    if n_starts == 1:
        # one search only (warm starts): both sides of the wait at a few cruise speeds,
        # since leaving a stop may pay only together with a slower cruise, two moves a
        # local search does not make at once
        for base in (x0, hop):
            for v in np.linspace(low[4], high[4], 5):
                c = base.copy()
                c[4] = v
                cand.append(c)
    if game.scene.vehicle(agent).waypoints is None:  # waypoints still free: try the fast ones
        for wp in good_waypoints(game.scene, agent):
            for base in (x0, hop):
                c = base.copy()
                c[:4] = wp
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
            q_pool = game.payoffs_against(agent, strategies, other,
                                          np.full(len(strategies), above))  # fmt: skip
        else:
            q_pool = game.payoffs_of(agent, trajectories, other)
        cand = np.concatenate([cand, strategies])
        q = np.concatenate([q, q_pool])
    # starts searched side by side: the best stopping and the best non-stopping candidate
    # (the two basins of the wait), so a better basin is found after refinement
    starts = []
    for mask in (cand[:, 5] <= 0.0, cand[:, 5] > 0.0):
        if mask.any():
            k = int(np.flatnonzero(mask)[np.argmin(q[mask])])
            starts.append((cand[k].copy(), float(q[k])))
    if n_starts >= 3:  # and the best candidate on other waypoints than those
        used = np.stack([xs[0][:4] for xs in starts])
        other_wp = ~np.any(np.all(cand[:, None, :4] == used[None], axis=2), axis=1)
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


# --------------------------------------------------------------------------- #
# Fast mode
# --------------------------------------------------------------------------- #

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
    from gtp_env.model.paths import build_paths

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
    axes = [np.linspace(low[i], high[i], grid) for i in range(4)]
    wp = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 4)
    wp = np.concatenate([scene.nominal(agent)[None, :4], wp])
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


def _pool(game: _Game, agent: str, cfg: SolverConfig) -> np.ndarray:
    """Pool strategies: nominal waypoints x cruise speeds x waits, shape (P, 6)."""
    low, high = game.bounds[agent]
    base = game.scene.nominal(agent)
    speeds = np.linspace(low[4], high[4], cfg.pool_speeds)
    waits = np.array([w for w in cfg.pool_waits if low[5] <= w <= high[5]])
    grid = np.array([(v, w) for w in waits for v in speeds])
    pool = np.tile(base, (len(grid), 1))
    pool[:, 4:] = grid
    return pool


def _rank_key(J: float, q_sum: float, order: int, tol: float) -> tuple:
    """Selection rule (scene-only): lowest J (to tol), then lowest Q^v + Q^o, then fixed order."""
    return (round(J / tol) if np.isfinite(J) else np.inf, q_sum, order)


def _pool_equilibria(
    game: _Game, cfg: SolverConfig, pools: dict[str, tuple[np.ndarray, Trajectory]]
) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Pure equilibria of the pool bimatrix (or its lowest-J pairs), ranked by the rule."""
    trajs = {a: pools[a][1] for a in AGENTS}
    pools = {a: pools[a][0] for a in AGENTS}
    pay = payoff_matrix(trajs["ego"], trajs["opponent"], game.cfg)
    game.evaluations += pay.min_gtc.size
    qe, qo = pay.ego.Q, pay.opponent.Q
    J = (qe - qe.min(axis=0, keepdims=True)) + (qo - qo.min(axis=1, keepdims=True))  # eq. 5
    flat = np.argsort(J, axis=None, kind="stable")[:8]
    ranked = sorted(
        (_rank_key(J.flat[f], qe.flat[f] + qo.flat[f], int(f), cfg.tol), int(f)) for f in flat
    )
    out = []
    for _, f in ranked:
        i, j = np.unravel_index(f, J.shape)
        out.append((pools["ego"][i], pools["opponent"][j], float(J[i, j])))
    return out


def _refine(
    game: _Game, cfg: SolverConfig, se: np.ndarray, so: np.ndarray, step: float,
    pools: dict[str, tuple[np.ndarray, Trajectory | None]] | None, iters: int | None = None,
    n_starts: int | None = None,
) -> tuple[np.ndarray, np.ndarray, dict[str, float], int]:  # fmt: skip
    """Alternating best responses (opponent, then ego) until a round in which neither moves.

    Each search tries the player's whole pool first (a better basin is taken), then
    refines locally. A player moves only when it gains more than ``tol``, so in the last
    round each gain was measured against the other's final strategy: the returned gaps
    are those of the returned pair (eq. 5). When ``max_rounds`` ends first, one more
    round measures the gaps without moving. ``n_starts`` (default ``search_starts``) and
    ``step`` are each player's starts and initial step in its first search; its later
    searches, from its own last best response, run ``later_starts`` from ``later_step``.
    """
    n_starts = n_starts or cfg.search_starts
    strat = {"ego": se, "opponent": so}
    gaps = {"ego": np.inf, "opponent": np.inf}
    searched = {"ego": False, "opponent": False}

    def best_response(agent: str) -> tuple[np.ndarray, float]:
        other = game.rollout(OTHER[agent], strat[OTHER[agent]])
        later, searched[agent] = searched[agent], True
        best, q, q0 = local_best_response(
            game, agent, strat[agent], other, iters=iters or cfg.search_iters,
            step=min(step, max(cfg.later_step, cfg.search_min_step)) if later else step,
            min_step=cfg.search_min_step, race_step=cfg.race_step,
            pool=None if pools is None else pools[agent],
            n_starts=min(n_starts, cfg.later_starts) if later else n_starts,
        )  # fmt: skip
        return best, max(q0 - q, 0.0)

    rounds = 0
    converged = False
    for rounds in range(1, cfg.max_rounds + 1):  # noqa: B007 (read after the loop)
        moved = False
        for agent in ("opponent", "ego"):
            best, gaps[agent] = best_response(agent)
            if gaps[agent] > cfg.tol:
                strat[agent], moved = best, True
            if game.out_of_time():
                break
        if game.out_of_time():
            break
        if not moved:
            converged = True
            break
    if not converged and not game.out_of_time():
        for agent in ("opponent", "ego"):
            _, gaps[agent] = best_response(agent)
    return strat["ego"], strat["opponent"], gaps, rounds


def _solve_fast(game: _Game, cfg: SolverConfig, warm: Equilibrium | None) -> dict[str, Any]:
    """Pool game, then refinement of the ranked candidates until one converges.

    Warm-started, it first refines the previous equilibrium alone (one search start,
    ``warm_step``, the pools tried first so that a better basin is still seen); only if
    that does not converge does it solve cold.
    """
    info: dict[str, Any] = {}
    strategies = {agent: _pool(game, agent, cfg) for agent in AGENTS}
    if warm is not None:  # the pools are tried in each search, rolled out as needed
        se, so, gaps, rounds = _refine(
            game, cfg, warm.ego, warm.opponent, cfg.warm_step,
            {a: (strategies[a], None) for a in AGENTS}, iters=cfg.warm_iters, n_starts=1,
        )  # fmt: skip
        J = float(sum(gaps.values()))
        if J <= cfg.tol or game.out_of_time():
            return {"ego": se, "opponent": so, "gaps": gaps, "J": J, "iterations": rounds,
                    "info": {"warm": True}}  # fmt: skip
        info["warm_fallback"] = True
    pools = {a: (strategies[a], game.rollout(a, strategies[a])) for a in AGENTS}
    starts = _pool_equilibria(game, cfg, pools)
    info["pool_J"] = [round(j, 6) for _, _, j in starts[:3]]
    best = None
    for order, (se, so, _) in enumerate(starts[: cfg.max_candidates]):
        se, so, gaps, rounds = _refine(game, cfg, se, so, cfg.search_step, pools)
        J = float(sum(gaps.values()))
        key = (J > cfg.tol, J, order)  # the first converged candidate in rank order wins
        if best is None or key < best[0]:
            best = (key, {"ego": se, "opponent": so, "gaps": gaps, "J": J,
                          "iterations": rounds, "candidate": order})  # fmt: skip
        if J <= cfg.tol or game.out_of_time():
            break
    out = best[1]
    info["candidate"] = out.pop("candidate")
    out["info"] = info
    return out


# --------------------------------------------------------------------------- #
# Reference mode: the paper's nested PSO
# --------------------------------------------------------------------------- #


def _pso(
    objective, dim: int, swarm: int, iters: int, rng: np.random.Generator, cfg: SolverConfig,
    game: _Game, init: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:  # fmt: skip
    """Minimize ``objective(X (swarm, dim)) -> (swarm,)`` over [-1, 1]^dim by PSO."""
    x = rng.uniform(-1.0, 1.0, (swarm, dim))
    if init is not None:
        x[: len(init)] = init
    v = rng.uniform(-0.2, 0.2, (swarm, dim))
    f = objective(x)
    p_best, p_val = x.copy(), f.copy()
    g = int(np.argmin(f))
    g_best, g_val = x[g].copy(), float(f[g])
    for _ in range(iters):
        if game.out_of_time():
            break
        r1, r2 = rng.uniform(size=(2, swarm, dim))
        v = cfg.inertia * v + cfg.c_personal * r1 * (p_best - x) + cfg.c_social * r2 * (g_best - x)
        x = np.clip(x + v, -1.0, 1.0)
        f = objective(x)
        better = f < p_val
        p_best[better], p_val[better] = x[better], f[better]
        g = int(np.argmin(p_val))
        if p_val[g] < g_val:
            g_best, g_val = p_best[g].copy(), float(p_val[g])
    return g_best, g_val


def _solve_reference(game: _Game, cfg: SolverConfig) -> dict[str, Any]:
    rng = np.random.default_rng(cfg.seed)
    best: dict[str, Any] = {"J": np.inf, "gaps": {a: np.inf for a in AGENTS}, "z": None}

    def J_of(joint: np.ndarray) -> np.ndarray:
        """eq. 5 for each joint particle, each min term by an inner PSO."""
        out = np.full(len(joint), np.inf)
        for n, z in enumerate(joint):
            if game.out_of_time() and best["z"] is not None:
                break  # anytime: the particles left keep J = inf
            s = {
                "ego": game.to_strategy("ego", z[:6]),
                "opponent": game.to_strategy("opponent", z[6:]),
            }
            gaps, cut = {}, False
            for agent in AGENTS:
                other = game.rollout(OTHER[agent], s[OTHER[agent]])
                q_here = float(game.payoffs_against(agent, s[agent], other)[0])

                def inner(x, agent=agent, other=other):
                    return game.payoffs_against(agent, game.to_strategy(agent, x), other)

                _, q_best = _pso(inner, 6, cfg.inner_swarm, cfg.inner_iters, rng, cfg, game,
                                 init=z[None, :6] if agent == "ego" else z[None, 6:])  # fmt: skip
                gaps[agent] = max(q_here - q_best, 0.0)
                # a search the deadline cut may not have left its start: its gap is unknown
                cut = cut or game.out_of_time()
            if cut:
                gaps = dict.fromkeys(AGENTS, math.inf)
            out[n] = sum(gaps.values())
            if out[n] < best["J"] or best["z"] is None:
                best.update(J=float(out[n]), gaps=gaps, z=z.copy())
        return out

    nominal = np.concatenate([game.to_action(a, game.scene.nominal(a)) for a in AGENTS])
    _pso(J_of, 12, cfg.swarm, cfg.iters, rng, cfg, game, init=nominal[None, :])
    z = best["z"]
    return {"ego": game.to_strategy("ego", z[:6]), "opponent": game.to_strategy("opponent", z[6:]),
            "gaps": best["gaps"], "J": best["J"], "iterations": cfg.iters, "info": {}}  # fmt: skip


# --------------------------------------------------------------------------- #
# Entry point
# --------------------------------------------------------------------------- #


def _label(terms: dict[str, dict[str, float]], se: np.ndarray, so: np.ndarray) -> str:
    if terms["ego"]["min_gtc"] >= 100.0:
        return "no conflict"
    # the player whose plan is slower (relative to its box) yields
    return "ego yields" if se[4] - 2.0 * se[5] < so[4] - 2.0 * so[5] else "opponent yields"


def check_lattice(lattice: Any) -> dict[str, np.ndarray]:
    """``{"ego": (K, 6), "opponent": (L, 6)}`` finite strategies (K, L >= 1), as float arrays.

    Raises:
        ValueError: not such a mapping.
    """
    if not isinstance(lattice, Mapping) or set(lattice) != set(AGENTS):
        raise ValueError(f"lattice must map {list(AGENTS)} to (K, 6) strategies, got {lattice!r}")
    out = {}
    for agent in AGENTS:
        try:
            s = np.atleast_2d(np.asarray(lattice[agent], dtype=np.float64))
        except (TypeError, ValueError) as err:
            raise ValueError(f"lattice[{agent!r}] must be numeric (K, 6) strategies") from err
        if s.ndim != 2 or s.shape[1] != 6 or s.shape[0] < 1 or not np.isfinite(s).all():
            raise ValueError(
                f"lattice[{agent!r}] must be finite strategies of shape (K, 6) with K >= 1, "
                f"got shape {s.shape}"
            )
        out[agent] = s
    return out


def _solve_lattice(
    game: _Game, cfg: SolverConfig, lattice: dict[str, np.ndarray]
) -> dict[str, Any]:
    """The pool game on given strategy lattices, without refinement (exact on the lattice)."""
    pools = {}
    for agent in AGENTS:
        low, high = game.bounds[agent]
        strategies = np.clip(np.atleast_2d(np.asarray(lattice[agent], dtype=np.float64)), low, high)
        pools[agent] = (strategies, game.rollout(agent, strategies))
    se, so, J = _pool_equilibria(game, cfg, pools)[0]
    return {"ego": se, "opponent": so, "J": J, "gaps": {"lattice": J}, "iterations": 0,
            "info": {"lattice": True}}  # fmt: skip


def solve(
    scene: Scene, config: SolverConfig | None = None, warm_start: Equilibrium | None = None,
    lattice: dict[str, np.ndarray] | None = None, **overrides: Any,
) -> Equilibrium:  # fmt: skip
    """Find a generalized Nash equilibrium of the game played from ``scene``.

    Args:
        scene: both vehicles' states and the scenario (``env.state()``).
        config: solver settings (defaults: :class:`SolverConfig`).
        warm_start: the previous equilibrium (receding horizon): fast mode starts there.
        lattice: ``{"ego": (K, 6), "opponent": (L, 6)}`` strategies: solve the finite
            game on them only (the pool game, exact, no refinement); ``J`` is then the
            lattice gap.
        **overrides: fields of :class:`SolverConfig` to change, e.g. ``budget_ms=30``.

    Returns:
        The :class:`Equilibrium`.
    """
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be a gtp_env.model.scene.Scene (env.state()), got {scene!r}")
    if config is not None and not isinstance(config, SolverConfig):
        raise ValueError(f"config must be a SolverConfig or None, got {config!r}")
    if warm_start is not None and not isinstance(warm_start, Equilibrium):
        raise ValueError(f"warm_start must be an Equilibrium (a previous solve) or None, "
                         f"got {warm_start!r}")  # fmt: skip
    unknown = sorted(set(overrides) - {f.name for f in dataclasses.fields(SolverConfig)})
    if unknown:
        raise ValueError(f"unknown solver setting(s) {unknown}; see agents.SolverConfig")
    cfg = SolverConfig(**{**(config.__dict__ if config else {}), **overrides})
    if lattice is not None:
        lattice = check_lattice(lattice)
    t0 = time.perf_counter()
    deadline = None if cfg.budget_ms is None else t0 + cfg.budget_ms / 1e3
    game = _Game(scene, deadline)
    if lattice is not None:
        raw = _solve_lattice(game, cfg, lattice)
    elif cfg.mode == "reference":
        raw = _solve_reference(game, cfg)
    else:
        raw = _solve_fast(game, cfg, warm_start)
    se, so = raw["ego"], raw["opponent"]
    pay = payoff_matrix(game.rollout("ego", se), game.rollout("opponent", so), scene.config)
    terms = {a: pay.terms(a, 0, 0) for a in AGENTS}
    return Equilibrium(
        ego=se, opponent=so, J=raw["J"], Q={a: terms[a]["Q"] for a in AGENTS}, terms=terms,
        gaps=raw["gaps"], iterations=raw["iterations"], evaluations=game.evaluations,
        wall_time=time.perf_counter() - t0, mode=cfg.mode, label=_label(terms, se, so),
        info={**raw.get("info", {}), "budget_hit": game.out_of_time()},
    )  # fmt: skip
