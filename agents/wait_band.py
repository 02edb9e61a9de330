"""A no-wait band on the wait action: an RL baseline's documented action wrapper.

Issue 18 item 7. A strategy's wait ``tau`` [s] stops the car at its line whenever it is
above 0 (DESIGN.md section 5), so "do not stop" is the face ``tau = 0`` of the strategy
box, the normalized action -1 exactly. PPO's Gaussian actions are clipped to the box, so
every sample at or below -1 is that face and PPO explores it. SAC's are squashed by a
tanh, which reaches -1 only where float32 rounds it there: its samples never do, so every
decision of a SAC policy plans a wait at the line and it never learns what not stopping
would give (the one-shot SAC models stop in every held-out scene, models/README.md).

With a band of share ``w`` the wait action ``a`` in ``[-1, 1]`` is played as

    a' = -1                                     for a <= e = -1 + 2 w,
    a' = -1 + 2 (a - e) / (1 - e)               above,

so the lowest share ``w`` of the action's range is the no-wait face and the rest covers
the waits ``(0, tau_max]`` as before. The other five dimensions are played as they are.

The band is part of the model: :mod:`baselines.train` stores its share in the saved
model (the attribute ``no_wait_band``), and :class:`agents.sb3_agent.SB3Agent` applies it
when it plays the model, so a tournament or a held-out evaluation plays the policy as it
was trained.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gtp_env.model.strategy import STRATEGY_DIM, TAU


def check_band(band: Any, name: str = "no_wait_band") -> float:
    """``band`` as a share in (0, 1).

    Raises:
        ValueError: not a real number strictly between 0 and 1 (naming ``name``).
    """
    if isinstance(band, bool) or not isinstance(band, int | float) or not math.isfinite(band):
        raise ValueError(f"{name} must be a share in (0, 1), got {band!r}")
    if not 0.0 < float(band) < 1.0:
        raise ValueError(f"{name} must be a share in (0, 1), got {band!r}")
    return float(band)


def apply_band(actions: Any, band: float) -> np.ndarray:
    """The played actions (..., 6) float32 of the policy's ``actions`` (..., 6): the wait
    column mapped by the band of share ``band`` (module docstring), the others as they
    are, every column clipped to [-1, 1].

    Raises:
        ValueError: the last axis is not the six strategy dimensions, or a bad ``band``.
    """
    band = check_band(band)
    a = np.clip(np.asarray(actions, dtype=np.float32), -1.0, 1.0)
    if a.ndim == 0 or a.shape[-1] != STRATEGY_DIM:
        raise ValueError(
            f"actions must have {STRATEGY_DIM} numbers on the last axis (x2, y2, x3, y3, v_c, "
            f"tau), got shape {a.shape}"
        )
    edge = -1.0 + 2.0 * band
    tau = a[..., TAU]
    out = a.copy()
    out[..., TAU] = np.where(tau <= edge, -1.0, -1.0 + 2.0 * (tau - edge) / (1.0 - edge))
    return np.clip(out, -1.0, 1.0).astype(np.float32)
