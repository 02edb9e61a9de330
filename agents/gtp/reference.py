"""Reference mode: the paper's nested Particle Swarm Optimization.

An outer PSO over the joint 12-D strategy space minimizes the Nikaido-Isoda gap J
(eq. 5); each J is evaluated with two inner PSOs, one per player, for the ``min``
terms (the best responses of eqs. 3.a, 3.b). For validation and as the speed
baseline of fast mode. Seeded by ``SolverConfig.seed``.

The paper names the algorithm (its reference [naidja2023interactive]) but gives none of
its settings: ours (:class:`~agents.gtp.config.SolverConfig`, the reference-mode fields)
are **[choice: reference-pso-settings]**, chosen on default scenes 0-4 so that the
answer is an equilibrium the independent certificate (:func:`agents.equilibrium_gap`)
confirms (docs/solver.md has the measurements). What they change against the first
literal version (16 x 20 outer,
16 x 12 inner, constant inertia 0.72, every swarm drawn uniformly), which stopped at a
certified J of 0.52 on case 1:

- *Inner swarms strong enough* (24 x 50, inertia falling linearly from 0.9 to 0.4, Shi
  and Eberhart's schedule): an inner PSO that misses the best response makes the gap
  look small, and the outer swarm converges on such misses. Each inner swarm starts at
  the particle's own strategy, the nominal strategy and the answers of the player's last
  inner searches (against nearby strategies of the other, as the outer swarm contracts);
  the best payoff any search found against the same strategy of the other is kept.
- *Half the random particles do not wait* (``no_wait_share``): the strategies that do
  not stop are the box's face tau = 0, which uniform draws never hit; without them the
  swarms settled on short stops.
- *The outer swarm's first particles* are the nominal pair and two rounds of alternating
  best responses from it (``seed_rounds``, opponent then ego, each an inner PSO); the
  rest are drawn uniformly.
- *The global best is scored again* after every outer iteration with fresh inner
  searches, keeping each player's largest gap: an unlucky (too low) estimate of J does
  not stay the swarm's attractor, and the J returned is the largest estimate.
- *A stopping rule*: the outer PSO stops when its global best's J, scored again, is at
  most ``target_J``, or after ``patience`` iterations without a better global best, or
  after ``iters``.
- *Pruned inner evaluations*: a move whose lower bound of Q already reaches its
  particle's personal best cannot improve it and is not sampled
  (:meth:`agents.gtp.game.Game.payoffs_against`'s ``above``); the swarm's path is the same.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from agents.gtp.config import SolverConfig
from agents.gtp.game import OTHER, Game
from gtp_env.config import AGENTS
from gtp_env.model.strategy import STRATEGY_DIM, TAU

JOINT = {"ego": slice(None, STRATEGY_DIM), "opponent": slice(STRATEGY_DIM, None)}
"""Each player's half of a joint particle (ego strategy, then opponent strategy), on the
normalized action cube [-1, 1]^12."""

Objective = Callable[[np.ndarray, np.ndarray | None], np.ndarray]
"""``objective(X (swarm, dim), above (swarm,) or None) -> (swarm,)``: a row whose value is
at least its ``above`` entry may get any value at least that (a lower bound)."""


def pso(
    objective: Objective,
    dim: int,
    swarm: int,
    iters: int,
    rng: np.random.Generator,
    cfg: SolverConfig,
    game: Game,
    init: np.ndarray | None = None,
    patience: int | None = None,
    target: float = -math.inf,
    after_iteration: Callable[[np.ndarray, float], float] | None = None,
    no_wait: tuple[int, ...] = (),
) -> tuple[np.ndarray, float, int]:
    """Minimize ``objective`` over the cube [-1, 1]^dim by particle swarm optimization.

    Velocity ``v <- w v + c_p r1 (p_best - x) + c_s r2 (g_best - x)``, each component
    clamped to ``cfg.velocity_clamp`` (the cube's half width = 1), positions clipped to the
    cube; the inertia ``w`` falls linearly from ``cfg.inertia`` to ``cfg.inertia_end`` over
    ``iters`` iterations.

    Args:
        objective: the function (see :data:`Objective`); it is passed each particle's
            personal best as ``above`` after the first evaluation.
        dim, swarm, iters: dimension, particles, iterations.
        rng: the solve's random generator; cfg: the solver settings; game: for the
            deadline.
        init: rows (K <= swarm, dim) that replace the first random particles.
        patience: stop after this many iterations without a better global best (None:
            never).
        target: stop as soon as the global best is at most this.
        after_iteration: ``f(g_best, g_val) -> g_val`` called after each iteration (the
            outer PSO re-scores its global best there); its answer replaces ``g_val``.
        no_wait: columns of the waits tau: a share ``cfg.no_wait_share`` of the random
            initial particles gets tau = 0 there (the low face, -1 on the cube).

    Returns:
        ``(g_best (dim,), g_val, iterations run)``.
    """
    x = rng.uniform(-1.0, 1.0, (swarm, dim))
    for col in no_wait:  # tau = 0 (do not stop) is a face of the box that draws never hit
        x[rng.uniform(size=swarm) < cfg.no_wait_share, col] = -1.0
    if init is not None:
        k = min(len(init), swarm)
        x[:k] = init[:k]
    clamp = cfg.velocity_clamp
    v = rng.uniform(-clamp, clamp, (swarm, dim))
    f = objective(x, None)
    p_best, p_val = x.copy(), f.copy()
    g = int(np.argmin(f))
    g_best, g_val = x[g].copy(), float(f[g])

    def rescore() -> None:
        nonlocal g_best, g_val
        if after_iteration is None:
            return
        rescored = after_iteration(g_best, g_val)
        if rescored > g_val:  # the estimate was too low: the particle keeps the truth
            p_val[np.all(p_best == g_best, axis=1)] = rescored
            g = int(np.argmin(p_val))
            g_best, g_val = p_best[g].copy(), float(p_val[g])

    rescore()
    stale, it = 0, 0
    for it in range(1, iters + 1):  # noqa: B007 (read after the loop)
        if g_val <= target or game.out_of_time() or (patience is not None and stale >= patience):
            it -= 1
            break
        w = cfg.inertia + (cfg.inertia_end - cfg.inertia) * (it - 1) / max(iters - 1, 1)
        r1, r2 = rng.uniform(size=(2, swarm, dim))
        v = w * v + cfg.c_personal * r1 * (p_best - x) + cfg.c_social * r2 * (g_best - x)
        v = np.clip(v, -clamp, clamp)
        x = np.clip(x + v, -1.0, 1.0)
        f = objective(x, p_val)
        better = f < p_val
        p_best[better], p_val[better] = x[better], f[better]
        g = int(np.argmin(p_val))
        stale += 1
        if p_val[g] < g_val - 1e-12:
            g_best, g_val, stale = p_best[g].copy(), float(p_val[g]), 0
        rescore()
    return g_best, g_val, it


class _BestResponses:
    """The inner PSOs of one solve: each player's best response to a strategy of the other.

    Keeps, per player, the answers of its latest searches (extra starts of the next ones)
    and, per strategy of the other player, the lowest payoff any search found against it.
    """

    def __init__(self, game: Game, cfg: SolverConfig, rng: np.random.Generator) -> None:
        self.game, self.cfg, self.rng = game, cfg, rng
        self.recent: dict[str, list[np.ndarray]] = {a: [] for a in AGENTS}
        self.lowest: dict[tuple[str, bytes], float] = {}
        self.nominal = {a: game.to_action(a, game.scene.nominal(a)) for a in AGENTS}

    def value(
        self, agent: str, own: np.ndarray, other_action: np.ndarray
    ) -> tuple[float, float, np.ndarray]:
        """``agent``'s payoff at ``own`` (its normalized strategy) against the other's
        normalized strategy, the best payoff its inner PSO finds there (eqs. 3.a, 3.b) and
        the (normalized) strategy the search found."""
        game, cfg = self.game, self.cfg
        other = game.rollout(OTHER[agent], game.to_strategy(OTHER[agent], other_action))
        q_here = float(game.payoffs_against(agent, game.to_strategy(agent, own), other)[0])

        def inner(x: np.ndarray, above: np.ndarray | None) -> np.ndarray:
            return game.payoffs_against(agent, game.to_strategy(agent, x), other, above)

        keep = cfg.inner_swarm // 4
        starts = [own, self.nominal[agent], *self.recent[agent][-keep:]]
        best, q_best, _ = pso(
            inner,
            STRATEGY_DIM,
            cfg.inner_swarm,
            cfg.inner_iters,
            self.rng,
            cfg,
            game,
            init=np.array(starts),
            patience=cfg.inner_patience,
            no_wait=(TAU,),
        )
        key = (agent, np.ascontiguousarray(other_action).tobytes())
        q_best = min(q_best, self.lowest.get(key, math.inf))
        self.lowest[key] = q_best
        self.recent[agent].append(best)
        del self.recent[agent][:-keep]
        return q_here, q_best, best


def solve_reference(game: Game, cfg: SolverConfig) -> dict[str, Any]:
    """The paper's nested PSO: an outer PSO on J (eq. 5), inner PSOs for its min terms.

    Returns:
        ``{"ego", "opponent", "gaps", "J", "iterations", "info"}``; ``J`` and ``gaps`` are
        the inner searches' estimates at the returned pair (inf if the deadline cut the
        only scored particle's searches). ``info["trace"]`` has one entry per outer
        iteration: ``{"t": seconds since the start, "J": the global best's estimated J,
        "ego", "opponent": its strategies}`` (the convergence benchmark certifies them).
    """
    rng = np.random.default_rng(cfg.seed)
    responses = _BestResponses(game, cfg, rng)
    scored: dict[bytes, dict[str, float]] = {}
    """Each scored joint particle's gaps (the largest of its scorings, per player)."""

    def score(z: np.ndarray) -> float:
        """J (eq. 5) at the joint particle z, each min term by an inner PSO; inf if the
        deadline cut a search (which may not have left its start: its gap is unknown)."""
        gaps = {}
        for agent in AGENTS:
            q_here, q_best, _ = responses.value(agent, z[JOINT[agent]], z[JOINT[OTHER[agent]]])
            gaps[agent] = max(q_here - q_best, 0.0)
        if game.out_of_time():
            return math.inf
        old = scored.get(z.tobytes(), gaps)
        scored[z.tobytes()] = gaps = {a: max(gaps[a], old[a]) for a in AGENTS}
        return float(sum(gaps.values()))

    def J_of(joint: np.ndarray, above: np.ndarray | None) -> np.ndarray:
        """eq. 5 for each joint particle."""
        out = np.full(len(joint), math.inf)
        for n, z in enumerate(joint):
            if game.out_of_time() and n:
                break  # anytime: the particles left keep J = inf
            out[n] = score(z)
        return out

    t0 = time.perf_counter()
    trace: list[dict[str, Any]] = []

    def rescore(g_best: np.ndarray, g_val: float) -> float:
        """The global best scored again by fresh inner searches (its J can only rise),
        and recorded in the trace."""
        if not game.out_of_time() and math.isfinite(g_val):
            J = score(g_best)
            if math.isfinite(J):  # (not cut by the deadline)
                g_val = max(J, g_val)
        trace.append(
            {
                "t": time.perf_counter() - t0,
                "J": g_val,
                "ego": game.to_strategy("ego", g_best[JOINT["ego"]]).tolist(),
                "opponent": game.to_strategy("opponent", g_best[JOINT["opponent"]]).tolist(),
            }
        )
        return g_val

    # -- the outer swarm's first particles: the nominal pair, then alternating best
    # responses from it (each player's inner PSO against the other's half) ------------
    z = np.concatenate([responses.nominal[a] for a in AGENTS])
    starts = [z.copy()]
    for _ in range(cfg.seed_rounds):
        for agent in ("opponent", "ego"):
            if game.out_of_time():
                break
            _, _, z[JOINT[agent]] = responses.value(agent, z[JOINT[agent]], z[JOINT[OTHER[agent]]])
            starts.append(z.copy())
    z, J, iterations = pso(
        J_of,
        2 * STRATEGY_DIM,
        cfg.swarm,
        cfg.iters,
        rng,
        cfg,
        game,
        init=np.array(starts),
        patience=cfg.patience,
        target=cfg.target_J,
        after_iteration=rescore,
        no_wait=(TAU, STRATEGY_DIM + TAU),
    )
    gaps = scored.get(z.tobytes(), dict.fromkeys(AGENTS, math.inf))
    return {
        "ego": game.to_strategy("ego", z[JOINT["ego"]]),
        "opponent": game.to_strategy("opponent", z[JOINT["opponent"]]),
        "gaps": gaps,
        "J": float(sum(gaps.values())) if math.isfinite(J) else math.inf,
        "iterations": iterations,
        "info": {"trace": trace},
    }
