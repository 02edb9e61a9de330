"""A population of opponents as one agent: a member drawn per episode from the episode's seed.

:class:`MixtureAgent` holds named members (registered agents, e.g. ``nominal``, the
gap-acceptance presets, ``gtp``, ``random``) with weights; each ``reset(seed=s)`` draws
one member with probability proportional to its weight, from ``s`` alone (the same seed,
the same member, in any process), and the episode is played by that member. A reset
without a seed draws from the mixture's own generator, which the last seed restarted (as a
Gymnasium env's reset: an env seeded once replays its episodes). :attr:`MixtureAgent.member`
names the member of the current episode (the training envs put it in
``info["opponent_name"]``, so evaluation can split by opponent).

Registered as ``mixture`` (:mod:`agents.registry`); with no arguments, :data:`DEFAULT_MEMBERS`
in equal weights. The one-shot ``gtp`` member can look its decisions up in a
:class:`~agents.cached.CachedAgent` table (:meth:`MixtureAgent.use_cache`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from agents.cached import CachedAgent

DEFAULT_MEMBERS: tuple[str, ...] = (
    "nominal",
    "gap_acceptance",
    "cautious",
    "aggressive",
    "gtp",
    "random",
)
"""The members of ``mixture`` built by name alone: every fixed opponent of the one-shot
tournament."""

DRAW_SALT = 18
"""Mixed into the episode seed of a draw, so the member is not correlated with the draws
the environment makes from the same seed (issue 18)."""


def _weights(members: Sequence[str] | Mapping[str, Any]) -> dict[str, float]:
    """``members`` as ``{name: weight}`` (a list: equal weights), checked."""
    if isinstance(members, Mapping):
        pairs = list(members.items())
    elif isinstance(members, (list, tuple)):
        pairs = [(m, 1.0) for m in members]
    else:
        raise ValueError(
            f"members must be a list of agent names or a mapping name -> weight, got {members!r}"
        )
    if not pairs:
        raise ValueError("members must name at least one agent, got none")
    names = [str(n) for n, _ in pairs]
    if len(set(names)) != len(names):
        raise ValueError(f"members must be distinct, got {names}")
    weights: dict[str, float] = {}
    for name, w in pairs:
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not np.isfinite(w) or w < 0:
            raise ValueError(
                f"the weight of member {name!r} must be a finite number >= 0, got {w!r}"
            )
        weights[str(name)] = float(w)
    if sum(weights.values()) <= 0:
        raise ValueError(f"the members' weights must not all be 0, got {weights}")
    return weights


class MixtureAgent:
    """Opponents drawn per episode from the episode's seed, with given weights.

    Args:
        members: registered agent names (equal weights) or ``{name: weight}``; weights are
            numbers >= 0, not all 0 (normalized here). A mixture member is not allowed.
        member_kwargs: ``{name: {keyword: value}}``: a member's constructor arguments
            (e.g. ``{"gtp": {"budget_ms": 20}}``).

    Raises:
        ValueError: an unknown or repeated member, a bad weight, kwargs of a non-member.
    """

    def __init__(
        self,
        members: Sequence[str] | Mapping[str, Any] = DEFAULT_MEMBERS,
        member_kwargs: Mapping[str, Mapping[str, Any]] | None = None,
    ) -> None:
        from gtp_env.registry import make_agent, registered_agents

        weights = _weights(members)
        known = [n for n in registered_agents() if n not in ("sb3", "rllib", "mixture")]
        for name in weights:
            if name not in known:
                raise ValueError(f"unknown mixture member {name!r}; expected one of {known}")
        member_kwargs = dict(member_kwargs or {})
        for name in member_kwargs:
            if name not in weights:
                raise ValueError(
                    f"member_kwargs names {name!r}, which is not a member of {list(weights)}"
                )
        self.names: list[str] = list(weights)
        """The members' names, in the order given."""
        total = sum(weights.values())
        self.probabilities = np.array([weights[n] / total for n in self.names])
        """Each member's probability per episode (the weights normalized)."""
        self.agents: dict[str, Any] = {
            n: make_agent(n, **dict(member_kwargs.get(n, {}))) for n in self.names
        }
        self.action_type = "continuous"
        self.member: str | None = None
        """The member of the current episode (None before the first reset)."""
        self._rng = np.random.default_rng()

    def draw(self, seed: int) -> str:
        """The member of the episode of scene seed ``seed`` (a function of the seed alone)."""
        rng = np.random.default_rng([int(seed), DRAW_SALT])
        return self.names[int(rng.choice(len(self.names), p=self.probabilities))]

    def use_cache(self, table: Mapping[str, Any]) -> None:
        """Look the ``gtp`` member's decisions up in ``table`` (one-shot only: exact there,
        :class:`~agents.cached.CachedAgent`)."""
        if "gtp" in self.agents and not isinstance(self.agents["gtp"], CachedAgent):
            self.agents["gtp"] = CachedAgent(self.agents["gtp"], table)

    def reset(self, seed: int | None = None) -> None:
        """Draw this episode's member (:meth:`draw` of ``seed``; None: the own generator,
        restarted by the last seed) and reset it with ``seed``."""
        if seed is not None:
            self.member = self.draw(seed)
            self._rng = np.random.default_rng([int(seed), DRAW_SALT, 1])
        else:
            self.member = self.names[int(self._rng.choice(len(self.names), p=self.probabilities))]
        self.agents[self.member].reset(seed=seed)

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> Any:
        """The current member's action."""
        if self.member is None:
            raise RuntimeError("MixtureAgent.act before reset: no member drawn yet")
        return self.agents[self.member].act(observation, info)
