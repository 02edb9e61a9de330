"""The GTP-UDrive player: the equilibrium solver (eqs. 3-5), the agent that plays its
part of the equilibrium, the J certificate, and exact equilibria of lattice games.

- :mod:`~agents.gtp.solver`: :func:`solve` (fast mode and the paper's nested PSO);
- :mod:`~agents.gtp.agent`: :class:`GTPAgent`;
- :mod:`~agents.gtp.certificate`: :func:`equilibrium_gap`, an independent check of J;
- :mod:`~agents.gtp.lattice_game`: bimatrix games on strategy lattices.
"""

from __future__ import annotations

from agents.gtp.agent import GTPAgent
from agents.gtp.certificate import Certificate, equilibrium_gap
from agents.gtp.solver import Equilibrium, SolverConfig, solve

__all__ = ["Certificate", "Equilibrium", "GTPAgent", "SolverConfig", "equilibrium_gap", "solve"]
