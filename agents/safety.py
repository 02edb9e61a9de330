"""A learned safety critic that shields a discrete policy's choice of lattice row.

Issue 18 (one-shot against ``gtp``). A DQN's row choice is the argmax of its Q-values;
its rare collisions sit in scenes near the switch between "the other car goes first"
and "it yields", where a fast row is best on one side and a collision on the other.
The critic is a small MLP trained apart from the DQN (:mod:`baselines.safety_critic`) on
the env's outcome of every row from many scenes: ``p[k]``, the probability that row
``k`` is *unsafe* (a collision, or a payoff above :data:`UNSAFE_Q`). The shield plays

    argmax_k q[k] - penalty * p[k]  over the rows with  p[k] < threshold,

and, if no row passes, its ``fallback`` (:mod:`agents.fallback`): the row with the
lowest ``p`` (``"min_p"``, the default and the rule of every model saved before the
field), or a model-based rule that reads the scene (``"pool_equilibrium"``), which the
player applies (:class:`agents.sb3_agent.SB3Agent`). Near the switch the critic is
unsure of the fast rows and the shield keeps to the rows safe on both sides. ``penalty``
(0 by default: the policy's own order) makes the policy pay for the critic's doubt among
the rows it lets through, so that a sharp value net (``qnet_gtp``,
:mod:`baselines.table_qnet`) does not pick a row at the edge of the refused ones.

The critic is part of the model: :func:`baselines.safety_critic.attach` stores
:meth:`SafetyCritic.spec` in the saved DQN (its attribute ``safety_critic``), and
:class:`agents.sb3_agent.SB3Agent` applies it when it plays the model. It is pure numpy.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

UNSAFE_Q = 1.0
"""A row whose payoff Q exceeds this is unsafe (a good row's Q is 0.2-0.4; a safety-zone
entry, an off-road path or a collision costs 1-1,000)."""


@dataclass(frozen=True)
class SafetyCritic:
    """``p = sigmoid(MLP(observation))``: per row, the probability it is unsafe.

    Args:
        weights: the layers' weight matrices, ``(in, out)`` each, float32.
        biases: the layers' bias vectors, ``(out,)`` each (ReLU between layers).
        threshold: rows with ``p >= threshold`` are refused.
        info: how it was trained (scenes, label, epochs, seed, ...), for the record.
        penalty: among the rows let through, the policy plays ``argmax q - penalty * p``
            (``q`` in the policy's value units); 0 plays ``argmax q``.
        fallback: what is played where every row is refused, one of
            :data:`agents.fallback.FALLBACKS` (``"min_p"``: the row of lowest ``p``).
    """

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    threshold: float
    info: Mapping[str, Any]
    penalty: float = 0.0
    fallback: str = "min_p"

    def __post_init__(self) -> None:
        if not self.weights or len(self.weights) != len(self.biases):
            raise ValueError(
                f"a safety critic needs as many bias vectors as weight matrices (>= 1), "
                f"got {len(self.weights)} and {len(self.biases)}"
            )
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            if w.ndim != 2 or b.shape != (w.shape[1],):
                raise ValueError(
                    f"layer {i}: weights {w.shape} and bias {b.shape} do not fit "
                    "((in, out) and (out,))"
                )
            if i and w.shape[0] != self.weights[i - 1].shape[1]:
                raise ValueError(
                    f"layer {i} takes {w.shape[0]} inputs, layer {i - 1} gives "
                    f"{self.weights[i - 1].shape[1]}"
                )
        if not 0.0 < self.threshold <= 1.0:
            raise ValueError(f"threshold must be in (0, 1], got {self.threshold!r}")
        object.__setattr__(self, "penalty", check_penalty(self.penalty))  # frozen
        from agents.fallback import check_fallback

        check_fallback(self.fallback)

    @property
    def n_inputs(self) -> int:
        return int(self.weights[0].shape[0])

    @property
    def n_rows(self) -> int:
        return int(self.weights[-1].shape[1])

    def unsafe_probability(self, observations: np.ndarray) -> np.ndarray:
        """``p`` of each row, (N, K) for observations (N, d), (K,) for one (d,)."""
        x = np.asarray(observations, np.float32)
        one = x.ndim == 1
        x = np.atleast_2d(x)
        if x.shape[1] != self.n_inputs:
            raise ValueError(f"the critic takes {self.n_inputs} inputs, got {x.shape[1]}")
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = x @ w + b
            if i < len(self.weights) - 1:
                x = np.maximum(x, 0.0)
        p = 1.0 / (1.0 + np.exp(-np.clip(x, -60.0, 60.0)))
        return p[0] if one else p

    def shield(self, q_values: np.ndarray, observations: np.ndarray) -> np.ndarray | int:
        """The shielded rows for the policy's Q-values (N, K) (or one row for (K,)), with
        the row of lowest ``p`` where every row is refused (a scene-based ``fallback`` is
        the player's to apply there: :meth:`refuses_all`)."""
        p = self.unsafe_probability(observations)
        return shielded_rows(q_values, p, self.threshold, self.penalty)

    def refuses_all(self, p_unsafe: np.ndarray) -> np.ndarray | bool:
        """Whether every row is refused (``p >= threshold``), per scene of ``p`` (N, K), or a
        bool for one scene (K,)."""
        refused = (np.asarray(p_unsafe) >= self.threshold).all(axis=-1)
        return bool(refused) if refused.ndim == 0 else refused

    def spec(self) -> dict[str, Any]:
        """A picklable description (the model attribute ``safety_critic``)."""
        return {
            "weights": [np.asarray(w, np.float32) for w in self.weights],
            "biases": [np.asarray(b, np.float32) for b in self.biases],
            "threshold": float(self.threshold),
            "penalty": float(self.penalty),
            "fallback": self.fallback,
            "info": dict(self.info),
        }

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any] | None) -> SafetyCritic | None:
        """From :meth:`spec` (a model's ``safety_critic``; one saved before ``penalty``
        existed has none: 0, before ``fallback``: ``"min_p"``); None gives None."""
        if spec is None:
            return None
        missing = {"weights", "biases", "threshold"} - set(spec)
        if missing:
            raise ValueError(f"a safety_critic spec needs {sorted(missing)}")
        return cls(
            weights=tuple(np.asarray(w, np.float32) for w in spec["weights"]),
            biases=tuple(np.asarray(b, np.float32) for b in spec["biases"]),
            threshold=float(spec["threshold"]),
            info=dict(spec.get("info", {})),
            penalty=spec.get("penalty", 0.0),
            fallback=spec.get("fallback", "min_p"),
        )


def check_penalty(penalty: Any) -> float:
    """``penalty`` as a float >= 0, or a ValueError naming it."""
    try:
        value = float(penalty)
    except (TypeError, ValueError):
        raise ValueError(f"penalty must be a number >= 0, got {penalty!r}") from None
    if not (np.isfinite(value) and value >= 0.0):
        raise ValueError(f"penalty must be a number >= 0, got {penalty!r}")
    return value


def shielded_rows(
    q_values: np.ndarray, p_unsafe: np.ndarray, threshold: float, penalty: float = 0.0
) -> np.ndarray | int:
    """``argmax q - penalty * p`` over the rows with ``p < threshold``; where none passes,
    ``argmin p``.

    Args:
        q_values: the policy's value of each row, (N, K) or (K,).
        p_unsafe: the critic's probability that each row is unsafe, same shape.
        threshold: in (0, 1].
        penalty: >= 0, in the units of ``q_values`` per unit of ``p``.

    Returns:
        the chosen row index per scene, (N,) int, or an int for (K,) inputs.
    """
    q = np.asarray(q_values, np.float64)
    p = np.asarray(p_unsafe, np.float64)
    if q.shape != p.shape:
        raise ValueError(f"q_values {q.shape} and p_unsafe {p.shape} differ in shape")
    one = q.ndim == 1
    q, p = np.atleast_2d(q), np.atleast_2d(p)
    allowed = p < threshold
    score = q - check_penalty(penalty) * p if penalty else q
    rows = np.where(
        allowed.any(axis=1),
        np.where(allowed, score, -np.inf).argmax(axis=1),
        p.argmin(axis=1),
    )
    return int(rows[0]) if one else rows


def unsafe_rows(
    q: np.ndarray, collision: np.ndarray | None = None, opponent_zone: np.ndarray | None = None
) -> np.ndarray:
    """The critic's label per (scene, row): ``Q > UNSAFE_Q`` or a collision, and with
    ``opponent_zone`` (the other car's safety-zone penalty, eq. 15), also a crossing that
    enters the other car's safety zone (unsafe for either car; the other car's own
    infeasible paths do not count)."""
    unsafe = np.asarray(q) > UNSAFE_Q
    if collision is not None:
        unsafe = unsafe | np.asarray(collision, bool)
    if opponent_zone is not None:
        unsafe = unsafe | (np.asarray(opponent_zone) > 0.0)
    return unsafe
