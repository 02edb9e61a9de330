"""The agents this package provides, by name: the one list.

:func:`register_agents` is the package's ``gtp_env.agents`` entry point
(``pyproject.toml``), so ``gtp_env`` finds these agents by name
(``opponent="gtp"``, :func:`gtp_env.registry.make_agent`) without naming this package.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

from agents.gtp.agent import GTPAgent
from agents.human import GapAcceptanceAgent, RandomAgent
from agents.mixture import MixtureAgent
from agents.nominal import NominalAgent
from agents.rllib_agent import RLlibAgent
from agents.sb3_agent import SB3Agent
from gtp_env.registry import register_agent

AGENTS: dict[str, Callable[..., Any]] = {
    "nominal": NominalAgent,
    "gtp": GTPAgent,
    "gap_acceptance": GapAcceptanceAgent,
    "cautious": partial(GapAcceptanceAgent, preset="cautious"),
    "aggressive": partial(GapAcceptanceAgent, preset="aggressive"),
    "random": RandomAgent,
    "mixture": MixtureAgent,  # a member per episode (agents.mixture; default: all of the above)
    "sb3": SB3Agent,  # needs path=: a model file the user trusts
    "rllib": RLlibAgent,  # needs checkpoint=: a checkpoint folder the user trusts
}
"""Agent name -> factory(**kwargs) -> agent."""

BY_NAME_ALONE = tuple(name for name in AGENTS if name not in ("sb3", "rllib"))
"""Agents buildable from their name alone (``sb3`` needs a model file, ``rllib`` a
checkpoint folder)."""


def register_agents() -> None:
    """Register every agent of :data:`AGENTS` in :mod:`gtp_env.registry`."""
    for name, factory in AGENTS.items():
        register_agent(name, factory)
