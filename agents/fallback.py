"""What a shielded policy plays when its safety critic refuses every lattice row.

:class:`agents.safety.SafetyCritic` lets a policy play only the rows whose unsafe
probability ``p`` is below its threshold. In a few scenes per 20,000 (issue 18, one-shot
against ``gtp``) it refuses every row, and its fallback decides the scene. Two rules
(the critic's ``fallback``):

- ``"min_p"``: the row with the lowest ``p`` (the critic's own guess; the rule of every
  model saved before the field existed).
- ``"pool_equilibrium"``: model-based, independent of the critic. The ego knows the game
  (the payoffs of eqs. 6-16 and the scene, ``info["scene"]``). It solves the *pool game*
  of the scene, both players on the GTP-UDrive solver's pools (nominal waypoints x
  :attr:`~agents.gtp.config.SolverConfig.pool_speeds` cruise speeds x
  :attr:`~agents.gtp.config.SolverConfig.pool_waits` waits,
  :func:`agents.gtp.pool.pool_strategies`), exactly (``solve(scene, lattice=...)``: the
  selected pure equilibrium of the bimatrix). It takes that equilibrium's opponent
  strategy as its prediction of the other car and plays the lattice row with the lowest
  ego payoff Q (eq. 15) against it. The scenes where the critic refuses every row are
  those where the other car's answer flips between going first and yielding; the pool
  game's selection (lowest gap, then lowest sum of both payoffs) says which side. It
  uses no outcome of the scene and not the other car's own solve (no refinement of the
  equilibrium, no waypoint search): about 10-20 ms per scene.
"""

from __future__ import annotations

from typing import Any

import numpy as np

MIN_P = "min_p"
POOL_EQUILIBRIUM = "pool_equilibrium"
FALLBACKS = (MIN_P, POOL_EQUILIBRIUM)
"""The fallback rules, by name; the first is the default."""
SCENE_FALLBACKS = frozenset({POOL_EQUILIBRIUM})
"""The rules that need the scene (``info["scene"]``) and the ego's lattice."""
POOL_SETTINGS = {"pool_speeds": 14, "pool_waits": (0.0, 1.0, 2.5, 4.5), "tol": 2e-4}
"""The pool game of ``"pool_equilibrium"``, pinned (the solver's defaults of 2026-12-25,
so that the rule does not move with them): cruise-speed levels over each player's v_c
box, waits at the stop line [s], and the gap [-] below which pairs tie in the selection."""


def check_fallback(name: Any) -> str:
    """``name`` if it is one of :data:`FALLBACKS`, else a ValueError naming the choices."""
    if not isinstance(name, str) or name not in FALLBACKS:
        raise ValueError(f"fallback must be one of {list(FALLBACKS)}, got {name!r}")
    return name


def predicted_opponent(scene: Any, config: Any = None) -> np.ndarray:
    """The opponent's strategy in the pool game's selected equilibrium, (6,) strategy units
    (x2, y2, x3, y3 [m], v_c [m/s], tau [s]).

    Args:
        scene: the scene (:class:`gtp_env.model.scene.Scene`, ``info["scene"]``).
        config: the solver settings of the pools (:class:`agents.gtp.config.SolverConfig`;
            None: :data:`POOL_SETTINGS`).
    """
    from agents.gtp.config import SolverConfig
    from agents.gtp.game import Game
    from agents.gtp.pool import pool_strategies
    from agents.gtp.solver import solve

    cfg = SolverConfig(**POOL_SETTINGS) if config is None else config
    game = Game(scene, None)
    pools = {a: np.asarray(pool_strategies(game, a, cfg)) for a in ("ego", "opponent")}
    return solve(scene, cfg, lattice=pools).opponent


def pool_equilibrium_row(scene: Any, rows: np.ndarray, config: Any = None) -> int:
    """The ego's row of ``rows`` with the lowest payoff Q^ego (eq. 15) against
    :func:`predicted_opponent` (the first such row on a tie).

    Args:
        scene: the scene (``info["scene"]``).
        rows: the ego's lattice, (K, 6) strategies in strategy units
            (:func:`gtp_env.envs.lattice.build_lattice`).
        config: the pools' solver settings (None: :data:`POOL_SETTINGS`).

    Returns:
        the row index, in [0, K).
    """
    from gtp_env.model.scene import evaluate

    rows = np.atleast_2d(np.asarray(rows, dtype=np.float64))
    pay, _, _ = evaluate(scene, rows, predicted_opponent(scene, config)[None])
    return int(np.argmin(pay.ego.Q[:, 0]))


def fallback_row(
    name: str, p_unsafe: np.ndarray, scene: Any = None, rows: np.ndarray | None = None
) -> int:
    """The row the fallback ``name`` plays in a scene where the critic refuses every row.

    Args:
        name: one of :data:`FALLBACKS`.
        p_unsafe: the critic's unsafe probability of each row, (K,).
        scene: the scene, for the rules of :data:`SCENE_FALLBACKS`.
        rows: the ego's lattice (K, 6), for the same rules.

    Raises:
        ValueError: an unknown rule, or a scene rule without the scene or the rows.
    """
    name = check_fallback(name)
    if name == MIN_P:
        return int(np.argmin(np.asarray(p_unsafe)))
    if scene is None or rows is None:
        raise ValueError(
            f"the {name!r} fallback needs the scene (info['scene'] of the env) and the "
            "ego's lattice rows"
        )
    if len(rows) != len(p_unsafe):
        raise ValueError(f"{len(rows)} lattice rows for a critic of {len(p_unsafe)} rows")
    return pool_equilibrium_row(scene, rows)
