"""Training against a population of opponents (issue 18 item 5): the ``mixture`` opponent.

``gtp-udrive train --algo ppo --env oneshot --opponent mixture`` trains one policy
against :class:`agents.mixture.MixtureAgent`: a member (``nominal``, ``gap_acceptance``,
``cautious``, ``aggressive``, ``gtp``, ``random`` by default) drawn per episode from the
episode's scene seed. The config's ``opponent_kwargs`` choose the members and weights
(``{members: {nominal: 1, gtp: 2, ...}, member_kwargs: {gtp: {...}}}``,
``configs/baselines/ppo.yml``). This module holds the trainer's side of it:

- :func:`cached_member`: which member's one-shot decisions the trainer pre-solves on the
  scene pool (the ``gtp`` member, as for ``--opponent gtp``);
- :class:`OpponentName`: ``info["opponent_name"]``, the member of the episode, on a
  single env (:class:`~baselines.flat_vec_env.FlatVecEnv` sets it itself).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium

MIXTURE = "mixture"
"""The registered name of the mixture opponent (:data:`agents.registry.AGENTS`)."""

CACHED_MEMBER = "gtp"
"""The member whose one-shot decisions are solved once per scene and looked up."""


def members_of(opponent_kwargs: Mapping[str, Any]) -> list[str]:
    """The member names of a mixture's ``opponent_kwargs`` (default: all of them)."""
    from agents.mixture import DEFAULT_MEMBERS

    members = opponent_kwargs.get("members", DEFAULT_MEMBERS)
    return [str(m) for m in (members.keys() if isinstance(members, Mapping) else members)]


def cached_member(opponent: str, opponent_kwargs: Mapping[str, Any]) -> tuple[str, dict] | None:
    """``(agent name, its kwargs)`` whose one-shot decisions a run pre-solves on its scene
    pool, or None: ``gtp`` itself, or the ``gtp`` member of a mixture, without a time budget
    (a budget makes the decision depend on the machine: not exact, not cached)."""
    if opponent == CACHED_MEMBER:
        kwargs = dict(opponent_kwargs)
    elif opponent == MIXTURE and CACHED_MEMBER in members_of(opponent_kwargs):
        kwargs = dict(dict(opponent_kwargs.get("member_kwargs") or {}).get(CACHED_MEMBER, {}))
    else:
        return None
    return None if kwargs.get("budget_ms") is not None else (CACHED_MEMBER, kwargs)


class OpponentName(gymnasium.Wrapper):
    """Adds ``info["opponent_name"]``, the mixture member of the episode, to every step's
    and reset's info (a no-op for an opponent without a ``member``)."""

    def _name(self) -> str | None:
        return getattr(self.env.unwrapped.opponent, "member", None)

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        if self._name() is not None:
            info["opponent_name"] = self._name()
        return obs, info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self._name() is not None:
            info["opponent_name"] = self._name()
        return obs, reward, terminated, truncated, info
