"""The environment's infos, in the two formats of the env argument ``infos``.

``infos="full"`` (default): what agents and tools read, objects and text included:

| key | value | present |
|---|---|---|
| ``agent`` | the agent's name, ``"ego"`` or ``"opponent"`` | always |
| ``scene`` | the structured scene (:class:`gtp_env.model.scene.Scene`), the same object as ``env.scene`` | always |
| ``collision`` | a collision so far (bool) | always |
| ``gtc`` | the gap to collision now [m] (eqs. 7-8) | always |
| ``strategy`` | the 6 strategy values applied at the last step, committed waypoints included (list) | after a step |
| ``payoff_terms`` | every payoff term of the executed prefix (read-only dict, :class:`gtp_env.model.payoff.PayoffTerms`; ``t_min_gtc`` None when the vehicles never share the conflict zone) | every step with ``reward="dense"`` or ``step_payoff=True``, else at the end |
| ``outcome`` | ``"collision"``, ``"cleared"`` or ``"timeout"`` | at the end |
| ``warnings`` | messages, e.g. a clipped action (list of str) | once per episode |
| ``raw_reward`` | the reward before ``reward_transform`` | after a step, with a transform |

``infos="numeric"``: the keys a tensor library stacks (TorchRL's ``PettingZooWrapper``,
BenchMARL): the same keys, shapes and dtypes from ``reset`` on, numbers only, 0 before a
value exists (NaN would break the determinism checks of PettingZoo and Gymnasium, which
compare infos with ``==``):

| key | dtype, shape | value |
|---|---|---|
| ``role`` | int | 0 for the ego, 1 for the opponent (its index in ``possible_agents``) |
| ``collision`` | bool | a collision so far |
| ``gtc`` | float | the gap to collision now [m] |
| ``strategy`` | float64, (6,) | the strategy applied at the last step (zeros before the first) |
| ``has_payoff`` | bool | ``payoff`` holds the terms of the executed prefix (when ``payoff_terms`` would be present) |
| ``payoff`` | float64, (14,) | the payoff terms in the order of :data:`PAYOFF_TERMS` (zeros without ``has_payoff``; booleans as 0/1; ``t_min_gtc`` -1 when the vehicles never share the conflict zone) |
| ``outcome`` | int | the code of :data:`OUTCOMES`: 0 running, 1 collision, 2 cleared, 3 timeout |
| ``clipped`` | bool | this step's action was clipped into ``[-1, 1]`` (every clip, not once per episode) |
| ``raw_reward`` | float | the reward before ``reward_transform`` (0 at the reset) |

In both formats the structured scene stays available as ``env.scene`` and the episode's
warnings as ``env.episode_warnings``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gtp_env.model.payoff import EXECUTED_TERM_NAMES
from gtp_env.model.strategy import STRATEGY_DIM

INFO_FORMATS = ("full", "numeric")
"""Values of the env argument ``infos``."""

OUTCOMES = ("running", "collision", "cleared", "timeout")
"""Names of the numeric ``outcome`` codes, by code."""
OUTCOME_CODES = {name: code for code, name in enumerate(OUTCOMES)}
"""Code of each outcome name."""

PAYOFF_TERMS = EXECUTED_TERM_NAMES
"""The payoff terms of ``info["payoff"]`` (numeric infos), in order: the keys of
:class:`gtp_env.model.payoff.PayoffTerms`."""

NO_INTERACTION_TIME = -1.0
"""``t_min_gtc`` in numeric infos when the vehicles never share the conflict zone [s]."""


def payoff_vector(terms: Any) -> np.ndarray:
    """The float64 vector (14,) of a :class:`~gtp_env.model.payoff.PayoffTerms`
    (order :data:`PAYOFF_TERMS`; zeros for None)."""
    if terms is None:
        return np.zeros(len(PAYOFF_TERMS))
    values = [terms[name] for name in PAYOFF_TERMS]
    if values[12] is None:  # t_min_gtc
        values[12] = NO_INTERACTION_TIME
    return np.array(values, dtype=np.float64)


def numeric_info(
    role: int,
    collision: bool,
    gtc: float,
    strategy: np.ndarray | None,
    terms: Any,
    outcome: str | None,
    clipped: bool,
    raw_reward: float,
) -> dict[str, Any]:
    """One agent's numeric info (module docstring).

    Args:
        role: the agent's index in ``possible_agents``.
        collision: a collision so far.
        gtc: the gap to collision now [m].
        strategy: the strategy (6,) applied at the last step, or None before the first.
        terms: the agent's :class:`~gtp_env.model.payoff.PayoffTerms`, or None.
        outcome: ``"collision"``, ``"cleared"``, ``"timeout"`` or None (running).
        clipped: this step's action was clipped.
        raw_reward: the reward before the transform.
    """
    return {
        "role": int(role),
        "collision": bool(collision),
        "gtc": float(gtc),
        "strategy": np.zeros(STRATEGY_DIM) if strategy is None else np.array(strategy, float),
        "has_payoff": terms is not None,
        "payoff": payoff_vector(terms),
        "outcome": OUTCOME_CODES["running" if outcome is None else outcome],
        "clipped": bool(clipped),
        "raw_reward": float(raw_reward),
    }
