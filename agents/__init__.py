"""Agents that play the GTP-UDrive game, all with one interface (:mod:`agents.base`).

Importing this package registers every agent by name in :mod:`gtp_env.registry`,
so environments can take ``opponent="<name>"``. One line per agent below.
"""

from __future__ import annotations

from functools import partial

from agents.base import Agent
from agents.certificate import Certificate, equilibrium_gap
from agents.gtp_agent import GTPAgent
from agents.gtp_solver import Equilibrium, SolverConfig, solve
from agents.human import GapAcceptanceAgent, RandomAgent
from agents.nominal import NominalAgent
from agents.sb3_agent import SB3Agent
from gtp_env.registry import register_agent

register_agent("nominal", NominalAgent)
register_agent("gtp", GTPAgent)
register_agent("gap_acceptance", GapAcceptanceAgent)
register_agent("cautious", partial(GapAcceptanceAgent, preset="cautious"))
register_agent("aggressive", partial(GapAcceptanceAgent, preset="aggressive"))
register_agent("random", RandomAgent)
register_agent("sb3", SB3Agent)  # needs path=: a model file the user trusts

__all__ = [
    "Agent",
    "Certificate",
    "Equilibrium",
    "GTPAgent",
    "GapAcceptanceAgent",
    "NominalAgent",
    "RandomAgent",
    "SB3Agent",
    "SolverConfig",
    "equilibrium_gap",
    "solve",
]
