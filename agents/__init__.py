"""Agents that play the GTP-UDrive game, all with one interface (:mod:`agents.base`).

The agents are found by name (``opponent="<name>"``) through the package's
``gtp_env.agents`` entry point, :func:`agents.registry.register_agents`, which holds
the one list of names; importing this package registers nothing.

Rooms: :mod:`agents.base` (the interface), :mod:`agents.registry` (the names),
:mod:`agents.resolve` (name, alias or model file -> agent), :mod:`agents.cached`
(one-shot decisions computed once per scene), :mod:`agents.nominal`,
:mod:`agents.human` (gap acceptance, random), :mod:`agents.sb3_agent` (trained
stable-baselines3 models), :mod:`agents.rllib_agent` (RLlib checkpoints),
:mod:`agents.gtp` (the GTP-UDrive solver and agent) and :mod:`agents.highway` (the
bridge to highway-env's intersection; needs the ``highway`` extra, so it is not imported
here).
"""

from __future__ import annotations

from agents.base import Agent
from agents.gtp.agent import GTPAgent
from agents.gtp.certificate import Certificate, equilibrium_gap
from agents.gtp.solver import Equilibrium, SolverConfig, solve
from agents.human import GapAcceptanceAgent, RandomAgent
from agents.nominal import NominalAgent
from agents.rllib_agent import RLlibAgent
from agents.sb3_agent import SB3Agent

__all__ = [
    "Agent",
    "Certificate",
    "Equilibrium",
    "GTPAgent",
    "GapAcceptanceAgent",
    "NominalAgent",
    "RLlibAgent",
    "RandomAgent",
    "SB3Agent",
    "SolverConfig",
    "equilibrium_gap",
    "solve",
]
