"""The policy interface every agent shares (GTP-UDrive, heuristics, loaded RL models).

An agent is any object with::

    reset(seed: int | None = None) -> None
    act(observation: np.ndarray, info: dict) -> action

``info`` is the agent's own entry of the environment's infos: it holds
``info["agent"]`` (``"ego"`` or ``"opponent"``, the role it plays) and
``info["scene"]`` (a :class:`gtp_env.model.scene.Scene`, for model-based agents) in the
environment's default ``infos="full"`` format.
The action is what the environment's action space holds: the normalized
strategy in ``[-1, 1]^6`` for continuous environments, an ``int`` for the
discrete lattice. Evaluation code never special-cases an agent.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Agent(Protocol):
    """Structural type of an agent."""

    def reset(self, seed: int | None = None) -> None: ...

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> Any: ...


def role_and_scene(info: dict[str, Any]):
    """The (agent name, Scene) an agent needs from ``info``, with a clear error when missing."""
    try:
        return info["agent"], info["scene"]
    except (KeyError, TypeError) as err:
        raise ValueError(
            "model-based agents need info['agent'] and info['scene'] from a gtp_env "
            "environment with infos='full' (the default; info['state'] was renamed "
            f"info['scene']); got info keys {sorted(info) if isinstance(info, dict) else info!r}"
        ) from err
