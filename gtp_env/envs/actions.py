"""Validation of the actions an environment receives, and their map to strategies.

Continuous action: the normalized strategy in ``[-1, 1]^6`` (DESIGN.md
section 3), mapped onto the agent's strategy box with
:func:`gtp_env.model.strategy.action_to_strategy` (the same formula). Discrete action: an index into
the agent's lattice (:mod:`gtp_env.envs.lattice`).

Errors are :class:`ValueError` with the agent's name and what was expected:
NaN or infinite entries, a wrong shape, a non-integer or out-of-range index.
A finite continuous action outside ``[-1, 1]`` is clipped (and reported once
per episode by the environment).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from gtp_env.config import AGENTS
from gtp_env.model.strategy import STRATEGY_DIM, STRATEGY_FIELDS

ACTION_TYPES = ("continuous", "discrete")


def action_types_of(action_type: str | Mapping[str, str]) -> dict[str, str]:
    """``{agent: "continuous" | "discrete"}`` of the env argument ``action_type`` (one type
    for both agents, or a dict per agent, missing agents continuous), or a ValueError."""
    if isinstance(action_type, str):
        types = dict.fromkeys(AGENTS, action_type)
    elif isinstance(action_type, Mapping):
        unknown = set(action_type) - set(AGENTS)
        if unknown:
            raise ValueError(f"action_type: unknown agents {sorted(unknown)}; expected {AGENTS}")
        types = {a: action_type.get(a, "continuous") for a in AGENTS}
    else:
        raise ValueError(f"action_type must be a str or a dict per agent, got {action_type!r}")
    for a, kind in types.items():
        if kind not in ACTION_TYPES:
            raise ValueError(f"action_type of {a!r} must be one of {ACTION_TYPES}, got {kind!r}")
    return types


def clipped_warning(agent: str, action: Any) -> str:
    """The warning of ``agent``'s ``action`` clipped into ``[-1, 1]``."""
    return f"action of {agent!r} {np.asarray(action).tolist()} clipped to [-1, 1] (reported once per episode)"


def continuous_strategy(
    action: Any, agent: str, low: np.ndarray, high: np.ndarray
) -> tuple[np.ndarray, bool]:
    """Map a continuous action of ``agent`` onto its strategy box.

    Args:
        action: array-like of shape (6,): normalized (x2, y2, x3, y3, v_c, tau).
        agent: the agent's name (for messages).
        low, high: the agent's strategy box (strategy units), shape (6,) each (arrays or
            lists of floats).

    Returns:
        ``(strategy (6,) float64, clipped)`` where ``clipped`` tells whether the
        action had to be clipped into ``[-1, 1]``.

    Raises:
        ValueError: not numeric, wrong shape, NaN or infinite entries.
    """
    try:
        a = action if isinstance(action, np.ndarray) else np.asarray(action)
    except (TypeError, ValueError) as err:  # e.g. ragged nesting
        raise ValueError(
            f"action of {agent!r} must be a numeric array of shape ({STRATEGY_DIM},), got {action!r}"
        ) from err
    if a.dtype.kind != "f":
        # integers are numbers; strings, bools, complex numbers and objects (None) are not
        if a.dtype.kind not in "iu":
            raise ValueError(
                f"action of {agent!r} must be a real numeric array of shape ({STRATEGY_DIM},), "
                f"got {action!r} (dtype {a.dtype})"
            )
        a = a.astype(np.float64)
    if a.shape != (STRATEGY_DIM,):
        raise ValueError(
            f"action of {agent!r} must have shape ({STRATEGY_DIM},) "
            f"[x2, y2, x3, y3, v_c, tau] in [-1, 1], got shape {a.shape}"
        )
    # six numbers: plain Python is cheaper than numpy here (this runs at every step)
    values = a.tolist()
    if not math.isfinite(sum(values)):  # some entry is NaN or infinite (or they overflow)
        for j, v in enumerate(values):
            if not math.isfinite(v):
                raise ValueError(
                    f"action of {agent!r} must be finite, got {v} at index {j} "
                    f"({STRATEGY_FIELDS[j]})"
                )
    clipped = max(values) > 1.0 or min(values) < -1.0
    if clipped:
        values = [min(max(v, -1.0), 1.0) for v in values]
    # gtp_env.model.strategy.action_to_strategy, then clipped into the box (round-off)
    strategy = []
    for v, lo, hi in zip(values, _floats(low), _floats(high)):  # noqa: B905 (6 each)
        x = lo + 0.5 * (v + 1.0) * (hi - lo)
        # min(max(x, lo), hi) as conditionals, half the cost of the builtins' calls; the
        # same value, as they keep x on ties (so a -0.0 stays -0.0)
        x = lo if lo > x else x
        strategy.append(hi if hi < x else x)
    return np.array(strategy), clipped


def _floats(values: Any) -> list[float]:
    return values.tolist() if isinstance(values, np.ndarray) else values


def discrete_index(action: Any, agent: str, n: int) -> int:
    """Validate a discrete action of ``agent``: an integer in ``[0, n)``.

    Python ints, numpy integers and one-element integer arrays are accepted.

    Raises:
        ValueError: not an integer, or out of range.
    """
    if isinstance(action, bool | np.bool_):
        raise ValueError(f"action of {agent!r} must be an integer in [0, {n}), got {action!r}")
    a = np.asarray(action)
    if a.size != 1 or a.dtype.kind not in "iu":
        raise ValueError(
            f"action of {agent!r} must be an integer in [0, {n}) (an index into its lattice), "
            f"got {action!r}"
        )
    k = int(a.reshape(()))
    if not 0 <= k < n:
        raise ValueError(f"action of {agent!r} must be an integer in [0, {n}), got {k}")
    return k
