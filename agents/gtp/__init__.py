"""The GTP-UDrive player: the equilibrium solver (eqs. 3-5), the agent that plays its
part of the equilibrium, the J certificate, and exact equilibria of lattice games.

- :mod:`~agents.gtp.solver`: :func:`solve` and its answer :class:`Equilibrium`, the entry
  point of both modes;
- :mod:`~agents.gtp.config`: :class:`SolverConfig`, the solver's settings;
- :mod:`~agents.gtp.game`: the memoized payoff evaluations of one scene;
- :mod:`~agents.gtp.pool`: the pool game and the lattice game (eq. 5 on a bimatrix);
- :mod:`~agents.gtp.search`: a player's best response (eqs. 3.a, 3.b), a pattern search;
- :mod:`~agents.gtp.fast`: fast mode (pool game, then alternating best responses);
- :mod:`~agents.gtp.reference`: reference mode, the paper's nested PSO;
- :mod:`~agents.gtp.agent`: :class:`GTPAgent`;
- :mod:`~agents.gtp.certificate`: :func:`equilibrium_gap`, an independent check of J;
- :mod:`~agents.gtp.lattice_game`: bimatrix games on strategy lattices, enumerated (a
  cross-check of the solver's lattice mode).
"""

from __future__ import annotations

from agents.gtp.agent import GTPAgent
from agents.gtp.certificate import Certificate, equilibrium_gap
from agents.gtp.solver import Equilibrium, SolverConfig, solve

__all__ = ["Certificate", "Equilibrium", "GTPAgent", "SolverConfig", "equilibrium_gap", "solve"]
