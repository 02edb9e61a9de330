"""Fast mode: the pool game, then alternating best responses from its ranked equilibria.

1. *Pool game* (:mod:`agents.gtp.pool`): every pure equilibrium of the pool
   (nominal waypoints x cruise speeds x waits) exactly, ranked by a rule that
   depends on the scene alone.
2. *Refinement* (:func:`refine`): alternating best responses (eqs. 3.a, 3.b), each
   a batched pattern search over the full 6-D strategy
   (:func:`agents.gtp.search.local_best_response`), until neither player improves
   by more than ``tol``: a generalized Nash equilibrium (eq. 4), its gap J (eq. 5)
   the sum of the last improvements.

Warm-started (receding horizon, :func:`refine_warm`), the last equilibrium is first
shifted to the new scene (:func:`shift_plans`: a wait already served is taken off) and
checked for each player (:func:`agents.gtp.search.best_deviation`, one batch of moves at
three scales, the other basins and the pool): most decisions end there, the last
equilibrium still holds. A player who gains searches from the best row the check found;
the pool game runs only when the warm refinement does not converge. Deterministic: fixed
search directions and poll order (never what is cached), no seed.

On the first re-solve after a cold solve, a check that finds a player gaining more than
``warm_stale`` ends the checks: the cold answer has gone stale (a waypoint corner whose
turn the new speed no longer allows), and a search from the best local move would stay in
its basin. The shifted pair is then refined in full (:func:`refine`: each player searches,
its pool and other basins among the starts). Without that, 90% of the first re-solves
after a cold solve were certified on the scenes 0-99 (95% with it, 96% refining every
re-solve in full). On the later re-solves a large gain is searched like any other: there
it was the safety indicator (eq. 9) switching off, the interaction gone after a slow-down
of a centimetre per second (a gain of about 0.1), which the local search takes.

Once a player is through the conflict zone and out of the other's reach, its payoff no
longer depends on the other's strategy (:mod:`agents.gtp.decoupling`, exact by
construction): the game has come apart. A warm re-solve then answers that player first, on
its own (:func:`respond_alone`: its answer is a best response to every strategy of the
other), and the other player best-responds to it; neither is checked again when the other
moves. A solve asked by the player who is apart (``player``) stops after its own answer:
the other's part cannot change it. Both agents of a game compute that player's answer the
same way, from the same inputs, so they still agree on it to the last bit.

The warm checks run the ego first (:data:`WARM_ORDER`): in the default scenario the
left-turning ego, whose waypoints are free, gains at the shifted equilibrium about half
the time and the straight-driving opponent about one time in seven (in-play seeds 0-9),
so checking the opponent after the ego has moved saves its second check.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.gtp.config import SolverConfig
from agents.gtp.game import OTHER, Game
from agents.gtp.pool import pool_equilibria, pool_strategies
from agents.gtp.search import best_deviation, local_best_response
from gtp_env.config import AGENTS
from gtp_env.model.rollout import STOP_REACH, Trajectory, stop_position
from gtp_env.model.scene import Scene, rollout_agent
from gtp_env.model.strategy import TAU

WARM_ORDER = ("ego", "opponent")
"""Order of the players' checks and searches in a warm re-solve (:func:`refine_warm`)."""


def refine(
    game: Game,
    cfg: SolverConfig,
    se: np.ndarray,
    so: np.ndarray,
    step: float,
    pools: dict[str, tuple[np.ndarray, Trajectory | None]] | None,
    iters: int | None = None,
    n_starts: int | None = None,
) -> tuple[np.ndarray, np.ndarray, dict[str, float], int]:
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
            game,
            agent,
            strat[agent],
            other,
            iters=iters or cfg.search_iters,
            step=min(step, max(cfg.later_step, cfg.search_min_step)) if later else step,
            min_step=cfg.search_min_step,
            race_step=cfg.race_step,
            pool=None if pools is None else pools[agent],
            n_starts=min(n_starts, cfg.later_starts) if later else n_starts,
        )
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


def warm_search(
    game: Game,
    cfg: SolverConfig,
    agent: str,
    start: np.ndarray,
    other: Trajectory,
    step: float | None,
) -> tuple[np.ndarray, bool]:
    """A warm re-solve's local search of ``agent`` from a check's best row ``start`` (6,),
    at the step factor of the move that found it (None: ``warm_step``): one start, the cheap
    moves polled first, the step divided by ``warm_shrink`` on failure, down to
    ``warm_min_step``. Returns the answer and whether the search converged (no move at its
    smallest step gains) rather than ran out of ``warm_iters``."""
    warm_min_step = cfg.search_min_step if cfg.warm_min_step is None else cfg.warm_min_step
    search: dict[str, bool] = {}
    x, _, _ = local_best_response(
        game, agent, start, other, iters=cfg.warm_iters,
        step=cfg.warm_step if step is None else step, min_step=warm_min_step, n_starts=1,
        explore=False, cheap_first=True, shrink=cfg.warm_shrink, report=search,
    )  # fmt: skip
    return x, search["converged"]


def refine_warm(
    game: Game,
    cfg: SolverConfig,
    se: np.ndarray,
    so: np.ndarray,
    pools: dict[str, np.ndarray],
    stale_in_full: bool = True,
) -> tuple[np.ndarray, np.ndarray, dict[str, float], int, bool]:
    """Alternating best responses from the shifted last equilibrium, each one checked first.

    Each player in turn (:data:`WARM_ORDER`) is checked against the other's current
    strategy (:func:`~agents.gtp.search.best_deviation`); only a player who gains more than
    ``tol`` searches (:func:`~agents.gtp.search.local_best_response` from the best row the
    check found, from the step of the move that found it, the cheap moves polled first,
    the step shrinking by ``warm_shrink``). A search that ends where no move at its
    smallest step gains needs no check; one that runs out of ``warm_iters`` first is
    checked again in the next round, and the other player's answer is. It ends when
    both are verified against each other's final strategy: the gaps are those of the
    returned pair (eq. 5), 0 for an answer a search just verified. With ``stale_in_full``
    (the first re-solve after a cold solve) a gain above ``warm_stale`` ends it with
    infinite gaps (the caller then refines in full); without, that player searches too.

    Returns:
        ``(ego, opponent, gaps, rounds, moved)``: the pair, each player's gap (inf when
        ``max_rounds`` ran out first), the rounds, and whether anyone moved (False: the
        shifted last equilibrium held).
    """
    strat = {"ego": se, "opponent": so}
    gaps = {"ego": np.inf, "opponent": np.inf}
    verified = {"ego": False, "opponent": False}  # against the other's current strategy
    moved = False
    rounds = 0
    for rounds in range(1, cfg.max_rounds + 1):  # noqa: B007 (read after the loop)
        for agent in WARM_ORDER:
            if verified[agent]:
                continue
            other = game.rollout(OTHER[agent], strat[OTHER[agent]])
            best, q, q0, step = best_deviation(
                game, agent, strat[agent], other, step=cfg.later_step, tol=cfg.tol,
                pool=pools[agent],
            )  # fmt: skip
            gaps[agent] = max(q0 - q, 0.0)
            if stale_in_full and gaps[agent] > cfg.warm_stale:  # the cold answer is stale
                return strat["ego"], strat["opponent"], {a: np.inf for a in AGENTS}, rounds, True
            verified[agent] = True
            if gaps[agent] > cfg.tol:
                strat[agent], converged = warm_search(game, cfg, agent, best, other, step)
                # a search that ends because no move at its smallest step gains has its
                # point verified; one that ran out of iterations is checked again in the
                # next round. The other player's answer is not verified any more.
                verified[agent] = converged
                gaps[agent] = 0.0 if converged else np.inf
                verified[OTHER[agent]] = False
                moved = True
            if game.out_of_time():
                return strat["ego"], strat["opponent"], gaps, rounds, moved
        if all(verified.values()):
            break
    else:
        gaps = {a: np.inf for a in AGENTS}  # not converged: no gap of the final pair known
    return strat["ego"], strat["opponent"], gaps, rounds, moved


def respond_alone(
    game: Game,
    cfg: SolverConfig,
    agent: str,
    x0: np.ndarray,
    other: Trajectory,
    pool: np.ndarray,
    stale_in_full: bool,
) -> tuple[np.ndarray, float, bool]:
    """``agent``'s best response to the other's one trajectory, from ``x0`` (6,): checked
    first (:func:`~agents.gtp.search.best_deviation`), searched only when it gains.

    A gain above ``warm_stale`` on the first re-solve after a cold solve (``stale_in_full``),
    or a warm search that runs out of ``warm_iters``, sends the player to a full search
    (its pool and ``search_starts`` starts, as in :func:`refine`), which is checked again.
    At most ``max_rounds`` checks.

    Returns:
        ``(strategy, gap, moved)``: the answer, its gap (0 after a converged warm search,
        inf when ``max_rounds`` ran out first) and whether it left ``x0``.
    """
    x, moved, full = x0, False, False
    for _ in range(cfg.max_rounds):
        best, q, q0, step = best_deviation(
            game, agent, x, other, step=cfg.later_step, tol=cfg.tol, pool=pool
        )
        gap = max(q0 - q, 0.0)
        if gap <= cfg.tol:
            return x, gap, moved
        moved = True
        full = full or (stale_in_full and gap > cfg.warm_stale)
        if full:
            x, _, _ = local_best_response(
                game, agent, x, other, iters=cfg.search_iters, step=cfg.warm_step,
                min_step=cfg.search_min_step, race_step=cfg.race_step, pool=(pool, None),
                n_starts=cfg.search_starts,
            )  # fmt: skip
            continue
        x, converged = warm_search(game, cfg, agent, best, other, step)
        if converged:
            return x, 0.0, True
        full = True  # cut short: the next gain is searched in full
        if game.out_of_time():
            break
    return x, np.inf, moved


def refine_apart(
    game: Game,
    cfg: SolverConfig,
    se: np.ndarray,
    so: np.ndarray,
    pools: dict[str, np.ndarray],
    stale_in_full: bool,
    apart: tuple[str, ...],
    only: str | None,
) -> tuple[np.ndarray, np.ndarray, dict[str, float], bool]:
    """A warm re-solve of a game come apart: each player of ``apart`` (whose payoff no
    strategy of the other changes) answers on its own first (:func:`respond_alone`), then
    the other player best-responds to the answers. ``only`` (a player of ``apart``): that
    player alone; the other keeps its shifted strategy and a NaN gap.

    Returns:
        ``(ego, opponent, gaps, moved)``.
    """
    strat = {"ego": se, "opponent": so}
    gaps = {a: np.nan for a in AGENTS}
    order = (only,) if only is not None else (*apart, *(a for a in WARM_ORDER if a not in apart))
    moved = False
    for agent in order:
        other = game.rollout(OTHER[agent], strat[OTHER[agent]])
        strat[agent], gaps[agent], m = respond_alone(
            game, cfg, agent, strat[agent], other, pools[agent], stale_in_full
        )
        moved = moved or m
    return strat["ego"], strat["opponent"], gaps, moved


def solve_fast(
    game: Game,
    cfg: SolverConfig,
    warm: tuple[np.ndarray, np.ndarray] | None,
    stale_in_full: bool = True,
    apart: tuple[str, ...] = (),
    player: str | None = None,
) -> dict[str, Any]:
    """Pool game, then refinement of the ranked candidates until one converges.

    Warm-started, it first refines the shifted previous equilibrium alone
    (:func:`refine_warm`, the pools among each check's rows so that a better basin is
    still seen; when it has gone stale or that does not converge, :func:`refine` from it,
    every player searching); only if that does not converge either does it solve cold.

    Args:
        game: the scene's evaluations; cfg: the solver settings.
        warm: the previous equilibrium's (ego, opponent) strategies, each (6,), or None
            (a cold solve).
        stale_in_full: whether a warm check's gain above ``warm_stale`` sends the shifted
            pair to a full refinement (the first re-solve after a cold solve) rather than
            to that player's local search.
        apart: the players whose payoff no longer depends on the other's strategy
            (:func:`agents.gtp.decoupling.independent_of_other`). Warm-started, the solve
            is then :func:`refine_apart`'s, whatever its gaps (the answer of a player
            apart must not depend on the other's shifted strategy, which a fallback to
            the refinements below would make it do).
        player: who will play the answer. A player of ``apart`` is solved alone: the
            other's gap is NaN, and J is the player's own gap.

    Returns:
        ``{"ego", "opponent", "gaps", "J", "iterations", "info"}``.
    """
    info: dict[str, Any] = {}
    strategies = {agent: pool_strategies(game, agent, cfg) for agent in AGENTS}
    if warm is not None and apart:
        only = player if player in apart else None
        se, so, gaps, moved = refine_apart(
            game, cfg, warm[0], warm[1], strategies, stale_in_full, apart, only
        )
        info = {"warm": True, "held": not moved, "apart": list(apart)}
        if only is not None:
            info["alone"] = only
        return {
            "ego": se,
            "opponent": so,
            "gaps": gaps,
            "J": float(np.nansum(list(gaps.values()))),
            "iterations": 1,
            "info": info,
        }
    if warm is not None:
        se, so, gaps, rounds, moved = refine_warm(
            game, cfg, warm[0], warm[1], strategies, stale_in_full
        )
        if not np.isfinite(sum(gaps.values())) and not game.out_of_time():
            lazy = {a: (strategies[a], None) for a in AGENTS}  # stale: refined in full
            se, so, gaps, rounds = refine(
                game, cfg, warm[0], warm[1], cfg.warm_step, lazy, iters=cfg.warm_iters, n_starts=1
            )
            moved = True
        J = float(sum(gaps.values()))
        if J <= cfg.tol or game.out_of_time():
            return {
                "ego": se,
                "opponent": so,
                "gaps": gaps,
                "J": J,
                "iterations": rounds,
                "info": {"warm": True, "held": not moved},
            }
        info["warm_fallback"] = True
    pools = {a: (strategies[a], game.rollout(a, strategies[a])) for a in AGENTS}
    starts = pool_equilibria(game, cfg, pools)
    info["pool_J"] = [round(j, 6) for _, _, j in starts[:3]]
    best = None
    for order, (se, so, _) in enumerate(starts[: cfg.max_candidates]):
        se, so, gaps, rounds = refine(game, cfg, se, so, cfg.search_step, pools)
        J = float(sum(gaps.values()))
        key = (J > cfg.tol, J, order)  # the first converged candidate in rank order wins
        if best is None or key < best[0]:
            best = (
                key,
                {
                    "ego": se,
                    "opponent": so,
                    "gaps": gaps,
                    "J": J,
                    "iterations": rounds,
                    "candidate": order,
                },
            )
        if J <= cfg.tol or game.out_of_time():
            break
    out = best[1]
    info["candidate"] = out.pop("candidate")
    out["info"] = info
    return out


def shift_plans(
    before: Scene | None, scene: Scene, se: np.ndarray, so: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The plans ``se``, ``so`` (each (6,)) made at ``before`` as seen from ``scene``: each
    wait ``tau`` shortened by the time the vehicle has waited at its line since [s].

    A scene keeps no wait clock (a vehicle at rest at its line with ``tau`` left waits
    ``tau`` from now), so the plan that goes on where it was is the one with the wait
    served taken off: the steps of ``before``'s rollout of the plan over the interval in
    which the vehicle stays at rest at its line. ``before`` None: the plans unchanged.
    """
    out = []
    for agent, s in (("ego", se), ("opponent", so)):
        s = np.array(s, dtype=np.float64)
        k = 0 if before is None else int(round((scene.time - before.time) / scene.config.time.dt))
        if s[TAU] > 0.0 and k > 0:
            tr = rollout_agent(before, agent, s[None, :], n_steps=k)
            v, pos = tr.v[0], tr.s[0]
            near = pos[1:] >= stop_position(tr.vehicle) - STOP_REACH
            waited = int(np.count_nonzero((v[1:] == 0.0) & (v[:-1] == 0.0) & near))
            s[TAU] = max(s[TAU] - waited * scene.config.time.dt, 0.0)
            if s[TAU] <= 1e-9:
                s[TAU] = 0.0
        out.append(s)
    return out[0], out[1]
