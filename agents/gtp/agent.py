"""The GTP-UDrive agent: solves the game from the scene and plays its own part.

It models the other driver as a rational player with the same payoff form
(the paper's symmetry), finds a generalized Nash equilibrium with
:func:`agents.gtp.solver.solve` and plays its own strategy of it. In the
receding-horizon environment it re-solves at every decision, warm-started from
its previous equilibrium. Its last :class:`~agents.gtp.solver.Equilibrium` is
kept in ``agent.last_equilibrium`` for inspection.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.base import role_and_scene
from agents.gtp.solver import Equilibrium, SolverConfig, check_lattice, solve
from gtp_env.model.strategy import agent_bounds, strategy_to_action


class GTPAgent:
    """Equilibrium-seeking agent with the shared ``reset`` / ``act`` interface.

    Args:
        mode: solver mode, ``"fast"`` (default) or ``"reference"``.
        budget_ms: time budget of each solve [ms] (None: run to convergence).
        warm_start: re-solve from the previous equilibrium when the episode goes on.
        lattice: for discrete environments, the (K, 6) strategies of this agent's
            lattice: the agent then returns the index of the lattice strategy
            nearest to its equilibrium strategy (normalized distance).
        **solver: further :class:`~agents.gtp.solver.SolverConfig` fields.
    """

    def __init__(
        self,
        mode: str = "fast",
        budget_ms: float | None = None,
        warm_start: bool = True,
        lattice: np.ndarray | None = None,
        **solver: Any,
    ) -> None:
        self.config = SolverConfig(mode=mode, budget_ms=budget_ms, **solver)
        self.warm_start = warm_start
        self.lattice = None
        if lattice is not None:  # the same check as a solve's lattice (one agent's part)
            self.lattice = check_lattice({"ego": lattice, "opponent": lattice})["ego"]
        self.last_equilibrium: Equilibrium | None = None
        self._last_time: float | None = None

    def reset(self, seed: int | None = None) -> None:
        """Forget the previous episode (the solver is deterministic; ``seed`` seeds
        the reference mode's PSO)."""
        self.last_equilibrium = None
        self._last_time = None
        if seed is not None:
            self.config = SolverConfig(**{**self.config.__dict__, "seed": int(seed)})

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> Any:
        """Solve the game of ``info["scene"]`` and return this agent's part as an action."""
        agent, scene = role_and_scene(info)
        warm = None
        if (
            self.warm_start
            and self.last_equilibrium is not None
            and self._last_time is not None
            and scene.time > self._last_time
        ):
            warm = self.last_equilibrium
        eq = solve(scene, self.config, warm_start=warm, player=agent)
        self.last_equilibrium, self._last_time = eq, scene.time
        low, high = agent_bounds(scene.config, agent)
        action = strategy_to_action(eq.strategy(agent), low, high)
        if self.lattice is not None:
            lat = strategy_to_action(self.lattice, low, high)
            return int(np.argmin(np.linalg.norm(lat - action[None, :], axis=1)))
        return np.clip(action, -1.0, 1.0).astype(np.float32)
