"""Reference mode: the paper's nested Particle Swarm Optimization, taken literally.

An outer PSO over the joint 12-D strategy space minimizes the Nikaido-Isoda gap J
(eq. 5); each J is evaluated with two inner PSOs, one per player, for the ``min``
terms (the best responses of eqs. 3.a, 3.b). For validation and as the speed
baseline of fast mode. Seeded by ``SolverConfig.seed``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from agents.gtp.config import SolverConfig
from agents.gtp.game import OTHER, Game
from gtp_env.config import AGENTS
from gtp_env.model.strategy import STRATEGY_DIM

JOINT = {"ego": slice(None, STRATEGY_DIM), "opponent": slice(STRATEGY_DIM, None)}
"""Each player's half of a joint particle (ego strategy, then opponent strategy), on the
normalized action cube [-1, 1]^12."""


def pso(
    objective,
    dim: int,
    swarm: int,
    iters: int,
    rng: np.random.Generator,
    cfg: SolverConfig,
    game: Game,
    init: np.ndarray | None = None,
) -> tuple[np.ndarray, float]:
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


def solve_reference(game: Game, cfg: SolverConfig) -> dict[str, Any]:
    rng = np.random.default_rng(cfg.seed)
    best: dict[str, Any] = {"J": np.inf, "gaps": {a: np.inf for a in AGENTS}, "z": None}

    def J_of(joint: np.ndarray) -> np.ndarray:
        """eq. 5 for each joint particle, each min term by an inner PSO."""
        out = np.full(len(joint), np.inf)
        for n, z in enumerate(joint):
            if game.out_of_time() and best["z"] is not None:
                break  # anytime: the particles left keep J = inf
            s = {
                "ego": game.to_strategy("ego", z[JOINT["ego"]]),
                "opponent": game.to_strategy("opponent", z[JOINT["opponent"]]),
            }
            gaps, cut = {}, False
            for agent in AGENTS:
                other = game.rollout(OTHER[agent], s[OTHER[agent]])
                q_here = float(game.payoffs_against(agent, s[agent], other)[0])

                def inner(x, agent=agent, other=other):
                    return game.payoffs_against(agent, game.to_strategy(agent, x), other)

                _, q_best = pso(
                    inner,
                    STRATEGY_DIM,
                    cfg.inner_swarm,
                    cfg.inner_iters,
                    rng,
                    cfg,
                    game,
                    init=z[None, JOINT[agent]],
                )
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
    pso(J_of, 2 * STRATEGY_DIM, cfg.swarm, cfg.iters, rng, cfg, game, init=nominal[None, :])
    z = best["z"]
    return {
        "ego": game.to_strategy("ego", z[JOINT["ego"]]),
        "opponent": game.to_strategy("opponent", z[JOINT["opponent"]]),
        "gaps": best["gaps"],
        "J": best["J"],
        "iterations": cfg.iters,
        "info": {},
    }
