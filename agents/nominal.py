"""The nominal agent: lane-centre waypoints, cruise at the current speed, never stop.

What the paper's nominal case drives ("crossing without running GTP-UDrive"):
at every decision it plays ``Scene.nominal(agent)``, the route's configured
lane-centre waypoints (or the waypoints it is already committed to), the
cruise speed equal to its *current* speed (clipped into the strategy box) and
no wait at the stop line. Deterministic; it needs ``info["agent"]`` and
``info["scene"]`` from a :mod:`gtp_env` environment.

Note: in receding mode "current speed" means the speed at each decision, so a
vehicle that slowed down for the curve's lateral-acceleration cap keeps the
lower speed afterwards.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.base import role_and_scene
from gtp_env.model.strategy import agent_bounds, strategy_to_action


class NominalAgent:
    """Plays the scene's nominal strategy, as a normalized continuous action (6,) float32."""

    def reset(self, seed: int | None = None) -> None:
        """Nothing to reset: the agent is deterministic."""

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The normalized action of ``info["scene"].nominal(info["agent"])``."""
        agent, scene = role_and_scene(info)
        low, high = agent_bounds(scene.config, agent)
        action = strategy_to_action(scene.nominal(agent), low, high)
        return np.clip(action, -1.0, 1.0).astype(np.float32)
