"""A small registry of agent factories, filled by :mod:`agents`.

The environment needs an agent by name (``opponent="gtp"``) without importing
:mod:`agents` at module level (imports run one way: gtp_env <- agents <-
baselines). :func:`make_agent` imports :mod:`agents` lazily, which registers
its agents, then builds the one asked for.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

_FACTORIES: dict[str, Callable[..., Any]] = {}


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
    try:
        importlib.import_module("agents")
    except ImportError:  # pragma: no cover - the agents package is part of the distribution
        pass
