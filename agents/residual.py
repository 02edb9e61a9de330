"""Residual actions around the nominal strategy: an RL baseline's documented action wrapper.

Issue 18 item 7. A policy trained with a residual action does not pick the normalized
strategy ``(x2, y2, x3, y3, v_c, tau)`` itself: it picks a correction ``r`` in
``[-1, 1]^6`` around an *anchor* strategy, and the env plays

    a = clip(anchor(scene) + scale * r, -1, 1)

where ``anchor(scene)`` is the normalized action of the scene's nominal strategy
(lane centre, cruise at the current speed, no wait: ``Scene.nominal``) and ``scale``
the per-dimension reach of the correction (in units of the normalized action). With
``r = 0`` the policy drives the nominal strategy; a small waypoint scale keeps its
exploration inside the narrow band of feasible paths, which is where a plain policy
loses its way (it settles on "stop at the line").

The wrapper is part of the model: :mod:`baselines.train` stores :meth:`ResidualAction.spec`
in the saved model (its attribute ``action_residual``), and
:class:`agents.sb3_agent.SB3Agent` applies it when it plays the model, so a tournament or
a held-out evaluation plays the policy as it was trained.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from gtp_env.model.strategy import STRATEGY_DIM

ANCHORS = ("nominal",)
"""The anchor strategies a residual can be taken around."""


@dataclass(frozen=True)
class ResidualAction:
    """``a = clip(anchor + scale * clip(r, -1, 1), -1, 1)`` (normalized actions).

    Args:
        scale: the correction's reach per action dimension (``x2, y2, x3, y3, v_c, tau``),
            six numbers in ``(0, 2]`` (units of the normalized action).
        anchor: the anchor strategy, one of :data:`ANCHORS`.
    """

    scale: tuple[float, ...]
    anchor: str = "nominal"

    def __post_init__(self) -> None:
        if self.anchor not in ANCHORS:
            raise ValueError(f"residual anchor must be one of {list(ANCHORS)}, got {self.anchor!r}")
        scale = np.asarray(self.scale, dtype=float)
        if scale.shape != (STRATEGY_DIM,) or not np.all((scale > 0) & (scale <= 2)):
            raise ValueError(
                f"residual scale must be {STRATEGY_DIM} numbers in (0, 2] (x2, y2, x3, y3, "
                f"v_c, tau), got {list(self.scale)!r}"
            )
        object.__setattr__(self, "scale", tuple(float(s) for s in scale))
        object.__setattr__(self, "_scale", scale.astype(np.float32))
        from gtp_env.envs.single import ScenarioNominalPolicy

        object.__setattr__(self, "_nominal", ScenarioNominalPolicy())

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any] | None) -> ResidualAction | None:
        """From a config entry or a model's ``action_residual`` (``{"anchor": ..., "scale":
        [...]}``); None for None."""
        if spec is None:
            return None
        if not isinstance(spec, Mapping) or set(spec) - {"anchor", "scale"} or "scale" not in spec:
            raise ValueError(
                f"action_residual must be a mapping with 'scale' (6 numbers) and optionally "
                f"'anchor' ({list(ANCHORS)}), got {spec!r}"
            )
        return cls(scale=tuple(spec["scale"]), anchor=spec.get("anchor", "nominal"))

    def spec(self) -> dict[str, Any]:
        """The JSON-able form (:meth:`from_spec` reads it back)."""
        return {"anchor": self.anchor, "scale": list(self.scale)}

    def anchor_action(self, info: Mapping[str, Any]) -> np.ndarray:
        """The anchor's normalized action (6,) float32 for ``info["agent"]`` in
        ``info["scene"]``."""
        return self._nominal.act(None, info)

    def apply(self, residual: Any, info: Mapping[str, Any]) -> np.ndarray:
        """The env action (6,) float32 of the correction ``residual`` in the agent's scene.

        Raises:
            ValueError: ``residual`` is not six numbers.
        """
        r = np.asarray(residual, dtype=np.float32).reshape(-1)
        if r.shape != (STRATEGY_DIM,):
            raise ValueError(f"a residual action has {STRATEGY_DIM} numbers, got shape {r.shape}")
        a = self.anchor_action(info) + self._scale * np.clip(r, -1.0, 1.0)
        return np.clip(a, -1.0, 1.0).astype(np.float32)
