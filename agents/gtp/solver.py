"""GTP-UDrive solver: a generalized Nash equilibrium of the crossing game (paper eqs. 3-5).

Each player p minimizes its payoff Q^p (eq. 15) over its strategy box, given
the other's strategy (eqs. 3.a, 3.b). A generalized Nash equilibrium (eq. 4)
is a joint strategy where neither can improve alone, i.e. where the
Nikaido-Isoda gap (eq. 5)

    J(s^v, s^o) = [Q^v(s^v, s^o) - min_s Q^v(s, s^o)]_+ + [Q^o(s^v, s^o) - min_s Q^o(s^v, s)]_+

is zero. The paper minimizes J with Particle Swarm Optimization over the joint
strategy space. Two modes:

- ``mode="reference"`` (:mod:`agents.gtp.reference`): the paper taken literally: an
  outer PSO over the joint space minimizes J, each J evaluated with two inner PSOs
  (the ``min`` terms). For validation and as the speed baseline.
- ``mode="fast"`` (default, :mod:`agents.gtp.fast`): the same fixed point, far sooner.
  1. *Pool game* (:mod:`agents.gtp.pool`): both players' strategies on a pool
     (nominal waypoints x a grid of cruise speeds and waits) are rolled out once;
     the payoff bimatrix of the pool gives every pure equilibrium of the pool exactly.
  2. *Selection*: candidates are ranked by a rule that depends on the scene
     alone (lowest J, then the lower sum of both payoffs, then a fixed order),
     never on the seed, so two agents solving the same game independently
     pick the same equilibrium (who yields to whom).
  3. *Refinement*: alternating best responses from the selected pool pair,
     each a batched pattern search over the full 6-D strategy (waypoints
     included, :mod:`agents.gtp.search`), until neither player improves by more
     than ``tol``. A player's first search races three starts through the coarse
     steps; its later ones start from its last best response with fine steps.
  Warm-started (receding horizon), step 1 is skipped and the refinement starts
  from the last equilibrium. Fast mode uses fixed search directions: it is
  deterministic and seed-independent.

Both modes are anytime: with ``budget_ms`` they return their best point when
the budget ends. Strategies are 6-vectors (x2, y2, x3, y3, v_c, tau), see
:mod:`gtp_env.model.strategy`. Both modes evaluate payoffs through one memoized
:class:`~agents.gtp.game.Game` of the scene; the settings are
:class:`~agents.gtp.config.SolverConfig`. This module holds the entry point,
:func:`solve`, and its answer, :class:`Equilibrium`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.gtp.config import SolverConfig
from agents.gtp.decoupling import independent_of_other
from agents.gtp.fast import shift_plans, solve_fast
from agents.gtp.game import Game
from agents.gtp.pool import check_lattice, solve_lattice
from agents.gtp.reference import solve_reference
from gtp_env.config import AGENTS
from gtp_env.model.payoff import payoff_matrix
from gtp_env.model.scene import Scene
from gtp_env.model.strategy import TAU, V_C

__all__ = ["Equilibrium", "SolverConfig", "check_lattice", "solve"]


@dataclass(frozen=True)
class Equilibrium:
    """A solver's answer: a joint strategy, its gap J (eq. 5), payoffs and their terms."""

    ego: np.ndarray
    """Ego strategy (x2, y2, x3, y3, v_c, tau), canonical frame [m, m, m, m, m/s, s]."""
    opponent: np.ndarray
    """Opponent strategy, same layout."""
    J: float
    """Nikaido-Isoda gap of eq. 5 as estimated by the solver's own best-response search
    (a solve of one player alone, ``info["alone"]``: that player's gap)."""
    Q: dict[str, float]
    """Payoff Q^p (eq. 15) of each player."""
    terms: dict[str, dict[str, float]]
    """Every payoff term of each player (see :mod:`gtp_env.model.payoff`)."""
    gaps: dict[str, float]
    """Each player's improvement found by its last best-response search [-] (NaN for the
    player a solve of the other alone did not search)."""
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
    scene: Scene | None = None
    """The scene it was solved from (a warm start shifts its plans from there)."""

    def strategy(self, agent: str) -> np.ndarray:
        """The strategy (6,) of ``agent`` ("ego" or "opponent")."""
        return self.ego if agent == "ego" else self.opponent


def _label(terms: dict[str, dict[str, float]], se: np.ndarray, so: np.ndarray) -> str:
    """Who yields in the pair ``se``, ``so`` (see :attr:`Equilibrium.label`)."""
    if terms["ego"]["min_gtc"] >= 100.0:
        return "no conflict"
    # the player whose plan is slower (relative to its box) yields
    return "ego yields" if se[V_C] - 2.0 * se[TAU] < so[V_C] - 2.0 * so[TAU] else "opponent yields"


def solve(
    scene: Scene,
    config: SolverConfig | None = None,
    warm_start: Equilibrium | None = None,
    lattice: dict[str, np.ndarray] | None = None,
    player: str | None = None,
    **overrides: Any,
) -> Equilibrium:
    """Find a generalized Nash equilibrium of the game played from ``scene``.

    Args:
        scene: both vehicles' states and the scenario (``env.scene``).
        config: solver settings (defaults: :class:`SolverConfig`).
        warm_start: the previous equilibrium (receding horizon): fast mode starts there.
        lattice: ``{"ego": (K, 6), "opponent": (L, 6)}`` strategies: solve the finite
            game on them only (the pool game, exact, no refinement); ``J`` is then the
            lattice gap.
        player: the player who will play the answer ("ego" or "opponent"), or None.
            With ``apart`` (the default) in a warm fast solve, when that player's payoff
            provably no longer depends on the other's strategy
            (:func:`agents.gtp.decoupling.independent_of_other`, ``info["apart"]``), only
            that player is solved: ``info["alone"]`` names it, the other keeps its
            shifted strategy with a NaN gap, and ``J`` is the player's own gap.
        **overrides: fields of :class:`SolverConfig` to change, e.g. ``budget_ms=30``.

    Returns:
        The :class:`Equilibrium`.
    """
    # -- the inputs ----------------------------------------------------------------
    if not isinstance(scene, Scene):
        raise ValueError(
            "scene must be a gtp_env.model.scene.Scene (env.scene or infos[agent]['scene'];"
            f" env.state() is the flat array), got {scene!r}"
        )
    if config is not None and not isinstance(config, SolverConfig):
        raise ValueError(f"config must be a SolverConfig or None, got {config!r}")
    if warm_start is not None and not isinstance(warm_start, Equilibrium):
        raise ValueError(
            f"warm_start must be an Equilibrium (a previous solve) or None, got {warm_start!r}"
        )
    unknown = sorted(set(overrides) - {f.name for f in dataclasses.fields(SolverConfig)})
    if unknown:
        raise ValueError(f"unknown solver setting(s) {unknown}; see agents.SolverConfig")
    if overrides or config is None:
        cfg = SolverConfig(**{**(config.__dict__ if config else {}), **overrides})
    else:  # validated when it was made (frozen): no copy per re-solve
        cfg = config
    if lattice is not None:
        lattice = check_lattice(lattice)
    if player is not None and player not in AGENTS:
        raise ValueError(f"player must be one of {AGENTS} or None, got {player!r}")
    # -- the solve: the lattice game, the paper's nested PSO, or fast mode --------
    t0 = time.perf_counter()
    deadline = None if cfg.budget_ms is None else t0 + cfg.budget_ms / 1e3
    game = Game(scene, deadline)
    if lattice is not None:
        raw = solve_lattice(game, cfg, lattice)
    elif cfg.mode == "reference":
        raw = solve_reference(game, cfg)
    else:
        warm = None
        if warm_start is not None:
            warm = shift_plans(warm_start.scene, scene, warm_start.ego, warm_start.opponent)
        # a stale check refines in full only on the first re-solve after a cold solve
        after_cold = warm_start is not None and not warm_start.info.get("warm")
        apart: tuple[str, ...] = ()
        if warm is not None and cfg.apart:
            apart = tuple(a for a in AGENTS if independent_of_other(scene, a))
        raw = solve_fast(game, cfg, warm, after_cold, apart, player)
    # -- the answer: both payoffs (eq. 15) and their terms at the pair -------------
    se, so = raw["ego"], raw["opponent"]
    pay = payoff_matrix(game.rollout("ego", se), game.rollout("opponent", so), scene.config)
    terms = {a: pay.terms(a, 0, 0) for a in AGENTS}
    return Equilibrium(
        ego=se,
        opponent=so,
        J=raw["J"],
        Q={a: terms[a]["Q"] for a in AGENTS},
        terms=terms,
        gaps=raw["gaps"],
        iterations=raw["iterations"],
        evaluations=game.evaluations,
        wall_time=time.perf_counter() - t0,
        mode=cfg.mode,
        label=_label(terms, se, so),
        info={**raw.get("info", {}), "budget_hit": game.out_of_time()},
        scene=scene,
    )
