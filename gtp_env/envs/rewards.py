"""Reward transforms for learners: the env argument ``reward_transform``.

The reward is ``-Q`` (eq. 15), and ``Q`` has a long tail: the penalty
``lambda max(C, 0)`` (lambda = 1e3) reaches 1e4 for an infeasible path (C = 10),
while the differences that matter between good strategies are a few hundredths
(``I_safe``, ``I_eff``). Random Gaussian policies see returns down to -1e4, which
swamps value functions. ``reward_transform="log1p"`` maps each reward ``r`` to
``sign(r) log(1 + |r|)``: ``-log(1 + Q)`` for a terminal or one-shot reward, a monotone
map of the payoff, so with a fixed opponent the optimal (deterministic) policy of the
one-shot game (a contextual bandit) and of the terminal-reward receding game is
unchanged. Dense rewards (differences of Q) are mapped one by one, so their sum is no
longer ``-log(1 + Q)``. The stable-baselines3 baselines apply the same function
(:class:`baselines.wrappers.LogPayoff`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

REWARD_TRANSFORMS = (None, "log1p")
"""Values of the env argument ``reward_transform`` (``"none"`` is read as None)."""


def log_payoff(reward: float) -> float:
    """``sign(r) log(1 + |r|)``: ``-log(1 + Q)`` for a reward ``r = -Q <= 0``."""
    return float(np.sign(reward) * np.log1p(abs(reward)))


def check_reward_transform(value: Any) -> str | None:
    """``value`` as an entry of :data:`REWARD_TRANSFORMS`, or a ValueError naming it."""
    if value is None or value == "none":
        return None
    if value == "log1p":
        return value
    raise ValueError(f"reward_transform must be None, 'none' or 'log1p', got {value!r}")
