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

``reward_transform="log_capped"`` (**[choice: log-capped-reward]**) maps a payoff reward
``r = -Q`` to ``-log(1 + min(Q, Q_cap) / Q_floor)`` (:data:`LOG_CAPPED_CAP` = 5,
:data:`LOG_CAPPED_FLOOR` = 0.01). Between good strategies (Q about 0.2) it spreads the
differences about 5.5 times wider than ``log1p``, and every payoff above the cap (a
collision's or an infeasible path's penalty, Q of hundreds) reads as the cap. Monotone
(non-decreasing), so the optimal deterministic policy of a contextual bandit is unchanged
whenever the best strategy's Q is under the cap; the one-shot DQN against ``gtp`` learns
its best-response rows with it (issue 18, docs/rl.md). It maps payoffs, not differences:
a dense receding reward is refused.
"""

from __future__ import annotations

from typing import Any

import numpy as np

REWARD_TRANSFORMS = (None, "log1p", "log_capped")
"""Values of the env argument ``reward_transform`` (``"none"`` is read as None)."""
LOG_CAPPED_CAP = 5.0
"""``log_capped``: payoffs above this Q [-] read as it (a collision's penalty is hundreds)."""
LOG_CAPPED_FLOOR = 0.01
"""``log_capped``: the Q scale [-] below which differences are compressed (good strategies
have Q about 0.2)."""


def log_payoff(reward: float) -> float:
    """``sign(r) log(1 + |r|)``: ``-log(1 + Q)`` for a reward ``r = -Q <= 0``."""
    return float(np.sign(reward) * np.log1p(abs(reward)))


def log_capped_payoff(reward: float) -> float:
    """``-log(1 + min(Q, cap) / floor)`` of a payoff reward ``r = -Q <= 0``.

    Raises:
        ValueError: ``reward > 0`` (not a payoff: a dense reward's difference).
    """
    if reward > 0.0:
        raise ValueError(
            f"reward_transform 'log_capped' maps payoff rewards -Q <= 0, got {reward!r}"
        )
    return -float(np.log1p(min(-reward, LOG_CAPPED_CAP) / LOG_CAPPED_FLOOR))


def transform_reward(transform: str | None, reward: float) -> float:
    """``reward`` under ``transform`` (an entry of :data:`REWARD_TRANSFORMS`)."""
    if transform is None:
        return reward
    if transform == "log1p":
        return log_payoff(reward)
    return log_capped_payoff(reward)


def check_reward_transform(value: Any, reward: str | None = None) -> str | None:
    """``value`` as an entry of :data:`REWARD_TRANSFORMS`, or a ValueError naming it.

    ``reward``: the env's reward type, when known; ``"dense"`` refuses ``log_capped``.
    """
    if value is None or value == "none":
        return None
    if value == "log_capped" and reward == "dense":
        raise ValueError(
            "reward_transform 'log_capped' maps payoffs, not the differences of a dense "
            "reward: use reward='terminal' or reward_transform 'log1p'"
        )
    if value in REWARD_TRANSFORMS:
        return value
    raise ValueError(
        f"reward_transform must be None, 'none', 'log1p' or 'log_capped', got {value!r}"
    )
