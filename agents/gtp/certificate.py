"""An equilibrium certificate independent of the solver: J of eq. 5 by its own search.

:func:`equilibrium_gap` takes any pair of strategies (the solver's, an RL
policy's, a human model's) and recomputes the Nikaido-Isoda gap

    J = [Q^v(s^v, s^o) - min_s Q^v(s, s^o)]_+ + [Q^o(s^v, s^o) - min_s Q^o(s^v, s)]_+

with a best-response search that shares no code with :mod:`agents.gtp.solver`:
a large seeded uniform sample of the strategy box plus a grid over the speed
plan (cruise speed x wait) on the given and the nominal waypoints, then
coordinate descent (halving steps) from the best few starts. A small J means
neither player can gain by deviating alone, as far as this search can tell.

Strategies whose lower bound of Q (:func:`gtp_env.model.payoff.payoff_lower_bound`, from
the path and the speed plan alone) shows they cannot be among the best samples, or
cannot improve a descent, skip the rest of their evaluation; the search's answer is
the same as with every Q computed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gtp_env.checks import check_int
from gtp_env.config import AGENTS
from gtp_env.model.payoff import payoff_lower_bound, payoff_matrix
from gtp_env.model.rollout import SpeedProfiles, trajectory_of
from gtp_env.model.scene import Scene, plan_agent, rollout_agent
from gtp_env.model.strategy import (
    SPEED_PLAN,
    STRATEGY_DIM,
    TAU,
    V_C,
    action_to_strategy,
    agent_bounds,
    strategy_to_action,
)

_OTHER = {"ego": "opponent", "opponent": "ego"}


@dataclass(frozen=True)
class Certificate:
    """J of eq. 5 for a given pair, with each player's best response found."""

    J: float
    """Nikaido-Isoda gap (eq. 5) [-]."""
    gaps: dict[str, float]
    """Each player's gain from its best response [-] (>= 0)."""
    Q: dict[str, float]
    """Each player's payoff at the given pair (eq. 15)."""
    best_response: dict[str, np.ndarray]
    """Each player's best strategy found against the other's given strategy."""
    best_Q: dict[str, float]
    """Payoff of that best response."""
    evaluations: int
    """Strategies evaluated."""


def best_response_search(
    scene: Scene,
    agent: str,
    other_strategy: np.ndarray,
    *,
    budget: int = 2048,
    starts: int = 6,
    descent_iters: int = 24,
    seed: int = 0,
    include: np.ndarray | None = None,
    prune: bool = True,
) -> tuple[np.ndarray, float, int]:
    """Best response of ``agent`` to the other's strategy, by sampling then coordinate descent.

    Args:
        scene: the scene both play from.
        agent: ``"ego"`` or ``"opponent"``.
        other_strategy: the other player's strategy (6,).
        budget: uniform samples of the strategy box.
        starts: best samples refined by coordinate descent.
        descent_iters: halving rounds of the descent.
        seed: seed of the sampling.
        include: strategies (K, 6) always evaluated (e.g. the one being certified).
        prune: skip the sampling and pair terms of strategies whose lower bound of Q
            rules them out (the same answer; False computes every Q).

    Returns:
        ``(strategy, Q, evaluations)``.

    Raises:
        ValueError: ``budget``, ``starts`` or ``descent_iters`` not an integer >= 1
            (``budget`` >= 0 with ``include``), or an unknown ``agent``.
    """
    if agent not in AGENTS:
        raise ValueError(f"agent must be one of {list(AGENTS)}, got {agent!r}")
    check_int("budget", budget, 0 if include is not None else 1)
    check_int("starts", starts, 1)
    check_int("descent_iters", descent_iters, 0)
    cfg = scene.config
    low, high = agent_bounds(cfg, agent)
    vehicle = cfg.player(agent).vehicle
    other = rollout_agent(scene, _OTHER[agent], np.atleast_2d(other_strategy))
    count = 0

    def exact(profiles: SpeedProfiles) -> np.ndarray:
        own = trajectory_of(cfg, agent, profiles)
        if agent == "ego":
            return payoff_matrix(own, other, cfg).ego.Q[:, 0]
        return payoff_matrix(other, own, cfg).opponent.Q[0, :]

    def lower_bound(profiles: SpeedProfiles) -> np.ndarray:
        paths = profiles.paths
        return payoff_lower_bound(profiles.v, paths.max_abs_kappa, paths.feasible, vehicle, cfg)

    def q_of(strategies: np.ndarray, above: np.ndarray | None = None) -> np.ndarray:
        """Q of each strategy; with ``above``, a row whose lower bound of Q reaches its
        entry gets that bound instead (>= above, so no comparison with it changes)."""
        nonlocal count
        profiles = plan_agent(scene, agent, strategies)
        count += len(profiles)
        if above is None or not prune:
            return exact(profiles)
        q = lower_bound(profiles)
        keep = q < above
        if keep.any():
            q[keep] = exact(profiles.take(keep))
        return q

    def smallest(strategies: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Payoffs, exact wherever they can be among the k smallest (NaN elsewhere), and
        those k rows in stable order of Q: rows are evaluated in order of their lower
        bound until the k-th smallest Q found lies under every remaining bound."""
        nonlocal count
        profiles = plan_agent(scene, agent, strategies)
        count += len(profiles)
        bound = lower_bound(profiles)
        order = np.argsort(bound, kind="stable")
        q = np.full(len(strategies), np.nan)
        chunk = 256 if prune else len(order)
        for lo in range(0, len(order), chunk):
            rows = order[lo : lo + chunk]
            q[rows] = exact(profiles.take(rows))
            done = np.sort(q[~np.isnan(q)])
            rest = order[lo + chunk :]
            if len(done) >= k and (not rest.size or done[k - 1] < bound[rest[0]]):
                break
        ranked = np.argsort(np.where(np.isnan(q), np.inf, q), kind="stable")
        return q, ranked[:k]

    rng = np.random.default_rng(seed)
    cand = [action_to_strategy(rng.uniform(-1, 1, (budget, STRATEGY_DIM)), low, high)]
    # the speed plan on a fine grid, on the nominal and on the included waypoints
    speeds = np.linspace(low[V_C], high[V_C], 27)
    waits = np.concatenate([[0.0], np.linspace(max(low[TAU], 0.1), high[TAU], 12)])
    # a box without waits (the 4-D game: tau in [0, 0]) keeps only tau = 0
    waits = np.unique(np.clip(waits, low[TAU], high[TAU]))
    grid = np.array([(v, w) for v in speeds for w in waits])
    bases = [scene.nominal(agent)] + ([] if include is None else list(np.atleast_2d(include)))
    for base in bases:
        g = np.tile(base, (len(grid), 1))
        g[:, SPEED_PLAN] = grid
        cand.append(g)
    if include is not None:
        cand.append(np.atleast_2d(include))
    cand = np.concatenate(cand)
    q, ranked = smallest(cand, starts)
    top = cand[ranked]
    best_q = float(q[ranked[0]])
    best = cand[ranked[0]]

    # coordinate descent on the normalized cube from each start, all starts batched
    x = strategy_to_action(top, low, high)
    fx = q_of(top)
    step = np.full(len(x), 0.25)
    eye = np.concatenate([np.eye(STRATEGY_DIM), -np.eye(STRATEGY_DIM)])  # +- each field
    n_moves = len(eye)
    for _ in range(descent_iters):
        trial = np.clip(x[:, None, :] + step[:, None, None] * eye[None], -1, 1)  # (S, 12, 6)
        flat = action_to_strategy(trial.reshape(-1, STRATEGY_DIM), low, high)
        qt = q_of(flat, np.repeat(fx, n_moves)).reshape(len(x), n_moves)
        k = qt.argmin(axis=1)
        gain = qt[np.arange(len(x)), k] < fx - 1e-12
        x[gain] = trial[np.arange(len(x)), k][gain]
        fx[gain] = qt[np.arange(len(x)), k][gain]
        step[~gain] *= 0.5
        if step.max() < 1e-3:
            break
    i = int(np.argmin(fx))
    if fx[i] < best_q:
        best_q, best = float(fx[i]), action_to_strategy(x[i], low, high)
    return best, best_q, count


def equilibrium_gap(
    scene: Scene,
    ego_strategy: np.ndarray,
    opponent_strategy: np.ndarray,
    *,
    budget: int = 2048,
    starts: int = 6,
    seed: int = 0,
) -> Certificate:
    """Certify a pair of strategies: J of eq. 5 with an independent best-response search.

    Args:
        scene: the scene (``env.scene``, or ``initial_scene(cfg, seed)``).
        ego_strategy, opponent_strategy: the pair, each (6,) (x2, y2, x3, y3, v_c, tau).
        budget: uniform samples per player (larger = a stronger certificate).
        starts: samples refined by coordinate descent per player.
        seed: seed of the sampling.

    Returns:
        The :class:`Certificate`.

    Raises:
        ValueError: ``budget`` or ``starts`` not an integer >= 1.
    """
    check_int("budget", budget, 1)
    check_int("starts", starts, 1)
    pair = {
        "ego": np.asarray(ego_strategy, float),
        "opponent": np.asarray(opponent_strategy, float),
    }
    ego = rollout_agent(scene, "ego", pair["ego"][None, :])
    opp = rollout_agent(scene, "opponent", pair["opponent"][None, :])
    pay = payoff_matrix(ego, opp, scene.config)
    here = {"ego": float(pay.ego.Q[0, 0]), "opponent": float(pay.opponent.Q[0, 0])}
    gaps, brs, best_q, evals = {}, {}, {}, 0
    for n, agent in enumerate(AGENTS):
        br, q, count = best_response_search(
            scene,
            agent,
            pair[_OTHER[agent]],
            budget=budget,
            starts=starts,
            seed=seed + n,
            include=pair[agent][None, :],
        )
        evals += count
        brs[agent], best_q[agent] = br, q
        gaps[agent] = max(here[agent] - q, 0.0)
    return Certificate(
        J=float(sum(gaps.values())),
        gaps=gaps,
        Q=here,
        best_response=brs,
        best_Q=best_q,
        evaluations=evals,
    )
