"""A small registry of agent factories, filled through a package entry point.

The environment needs an agent by name (``opponent="gtp"``) but never imports the
packages above it (imports run one way: gtp_env <- agents <- baselines). A package
that provides agents declares, in its ``pyproject.toml``::

    [project.entry-points."gtp_env.agents"]
    agents = "agents.registry:register_agents"

and :func:`make_agent` calls every such hook once, on first use; the hook calls
:func:`register_agent` for each of its agents (as Gymnasium's ``gymnasium.envs``
entry points do for environments).
"""

from __future__ import annotations

from collections.abc import Callable
from importlib.metadata import entry_points
from typing import Any

ENTRY_POINT_GROUP = "gtp_env.agents"
"""Entry-point group whose hooks register agents."""

_FACTORIES: dict[str, Callable[..., Any]] = {}
_loaded = False


def register_agent(name: str, factory: Callable[..., Any]) -> None:
    """Register ``factory(**kwargs) -> agent`` under ``name`` (idempotent)."""
    _FACTORIES[name] = factory


def registered_agents() -> list[str]:
    """Names :func:`make_agent` accepts."""
    _load()
    return sorted(_FACTORIES)


def make_agent(name: str, **kwargs: Any) -> Any:
    """Build a registered agent by name.

    Raises:
        ValueError: unknown name (the message lists the known ones).
    """
    _load()
    if name not in _FACTORIES:
        raise ValueError(f"unknown agent {name!r}; expected one of {sorted(_FACTORIES)}")
    return _FACTORIES[name](**kwargs)


def _load() -> None:
    """Call every ``gtp_env.agents`` entry-point hook, once per process."""
    global _loaded
    if _loaded:
        return
    _loaded = True
    for hook in entry_points(group=ENTRY_POINT_GROUP):
        hook.load()()
