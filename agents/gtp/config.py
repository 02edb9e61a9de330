"""Settings of the GTP-UDrive solver (:func:`agents.gtp.solver.solve`), validated.

:class:`SolverConfig` is a frozen dataclass, one docstring per field with its unit.
Why the fast mode's defaults are what they are (the measurements behind them) is in
the README's solver section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gtp_env.checks import check_int

_COUNT_FIELDS = (
    "pool_speeds",
    "max_rounds",
    "max_candidates",
    "search_iters",
    "warm_iters",
    "swarm",
    "iters",
    "inner_swarm",
    "inner_iters",
)
"""Fields of :class:`SolverConfig` that count something (integers >= 1)."""
_REAL_FIELDS = (
    "tol",
    "warm_stale",
    "search_step",
    "warm_step",
    "inertia",
    "inertia_end",
    "c_personal",
    "c_social",
    "velocity_clamp",
    "target_J",
    "no_wait_share",
)
"""Fields of :class:`SolverConfig` that are finite numbers >= 0."""


def _is_real(x: Any) -> bool:
    return isinstance(x, int | float | np.integer | np.floating) and not isinstance(x, bool)


@dataclass(frozen=True)
class SolverConfig:
    """Settings of :func:`~agents.gtp.solver.solve`: both modes, then fast, then reference."""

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
    """Step factor at which a local search stops (5 mm in waypoints, 1 cm/s in v_c) [-]."""
    search_starts: int = 3
    """Starts a player's first best-response search of a cold solve runs side by side: the
    best candidate that does not stop, the best that stops, and the best on other waypoints
    than those two (1-3)."""
    race_step: float = 0.25
    """Step factor below which a search follows its best start only [-]. The starts race
    through the coarse steps, the winner alone goes down to ``search_min_step``."""
    later_starts: int = 1
    """Starts of a player's later searches in the same refinement, which begin at its own
    best response of the round before (1-3)."""
    later_step: float = 0.03125
    """Initial step factor of those later searches, cold or warm (at least
    ``search_min_step``) [-]: they start at a converged search's answer, so only fine
    moves (and the candidates' basin hops) remain."""
    warm_step: float = 0.5
    """Initial step factor when warm-started (receding horizon) [-]."""
    warm_iters: int = 8
    """Iterations of each local search when warm-started."""
    warm_shrink: float = 4.0
    """Factor a warm-started search divides its step by when no move gains [-] (> 1; cold
    searches halve it): a warm search starts at the step of the check's winning move, near
    the last equilibrium, and each failed poll of a left turn fits 32 new paths."""
    warm_stale: float = 0.05
    """Gain of a warm check above which the last equilibrium counts as stale [-]: the warm
    start is then refined in full (every player searches), not from its best local move."""
    warm_min_step: float | None = None
    """Step factor at which a warm-started local search stops [-] (None:
    ``search_min_step``). A coarser stop trades the equilibrium's precision for speed,
    e.g. for an opponent to train against: at 0.04 (no polls at 1/32 of the unit step)
    warm re-solves in play took 0.69x the default's CPU time and certified J <= 1e-3 on
    89% of them against 98.5% (held-out seeds; docs/solver.md). Cold solves and the full
    refinement after a stale check keep ``search_min_step``."""
    apart: bool = True
    """Whether a warm re-solve uses a game come apart: a player whose payoff provably no
    longer depends on the other's strategy (it is through the conflict zone and out of
    reach, :mod:`agents.gtp.decoupling`) answers on its own first, is not checked again
    when the other moves, and, when it is the player who will play the answer
    (``solve(player=...)``, as :class:`~agents.gtp.agent.GTPAgent` asks), is the only one
    solved. False: both players, always (:func:`~agents.gtp.fast.refine_warm`)."""
    # reference mode (the paper's nested PSO, agents.gtp.reference; the paper gives no
    # settings: these are [choice: reference-pso-settings], see docs/solver.md)
    swarm: int = 12
    """Particles of the outer PSO (joint strategies)."""
    iters: int = 30
    """Iterations of the outer PSO (at most)."""
    inner_swarm: int = 24
    """Particles of each inner best-response PSO."""
    inner_iters: int = 50
    """Iterations of each inner PSO (at most)."""
    inertia: float = 0.9
    """PSO inertia weight at the first iteration [-]."""
    inertia_end: float = 0.4
    """PSO inertia weight at the last iteration; it falls linearly in between [-]."""
    c_personal: float = 1.49
    """PSO cognitive coefficient [-]."""
    c_social: float = 1.49
    """PSO social coefficient [-]."""
    velocity_clamp: float = 0.5
    """Largest velocity component of a particle, on the normalized cube [-1, 1] [-]."""
    patience: int | None = 8
    """Outer iterations without a better global best after which the outer PSO stops
    (None: run all ``iters``)."""
    inner_patience: int | None = None
    """The same for each inner PSO (None: run all ``inner_iters``)."""
    target_J: float = 2e-4
    """The outer PSO stops once its global best, scored again, has J at most this [-]."""
    seed_rounds: int = 2
    """Rounds of alternating best responses (opponent, then ego, each by an inner PSO)
    from the nominal pair whose pairs start the outer swarm, beside the nominal pair
    (0: the nominal pair alone)."""
    no_wait_share: float = 0.5
    """Share of the random initial particles (outer and inner) that do not wait, tau = 0
    [-]: the strategies that do not stop are the box's face tau = 0, which uniform draws
    never hit."""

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
        if not (
            isinstance(waits, tuple | list)
            and waits
            and all(_is_real(w) and math.isfinite(w) and w >= 0 for w in waits)
        ):
            raise ValueError(
                f"pool_waits must be a non-empty list of waits >= 0 [s], got {waits!r}"
            )
        if not (_is_real(self.warm_shrink) and 1 < self.warm_shrink < math.inf):
            raise ValueError(f"warm_shrink must be a finite number > 1, got {self.warm_shrink!r}")
        check_int("seed_rounds", self.seed_rounds, 0)
        if not isinstance(self.apart, bool | np.bool_):
            raise ValueError(f"apart must be True or False, got {self.apart!r}")
        if not self.no_wait_share <= 1:
            raise ValueError(f"no_wait_share must be in [0, 1], got {self.no_wait_share!r}")
        for name in ("patience", "inner_patience"):
            if getattr(self, name) is not None:
                check_int(name, getattr(self, name), 1)
        if not self.velocity_clamp > 0:
            raise ValueError(
                f"velocity_clamp must be > 0 (a step on the cube [-1, 1]), got "
                f"{self.velocity_clamp!r}"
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
        if self.warm_min_step is not None and not (
            _is_real(self.warm_min_step) and 0 < self.warm_min_step <= self.search_step
        ):
            raise ValueError(
                f"warm_min_step must be None or in (0, search_step = {self.search_step}], "
                f"got {self.warm_min_step!r}"
            )
        if not 0 < self.search_min_step <= self.search_step:
            raise ValueError(
                f"search_min_step must be in (0, search_step = {self.search_step}], got "
                f"{self.search_min_step!r}"
            )
