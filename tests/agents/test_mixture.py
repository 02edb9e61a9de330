"""The mixture opponent (issue 18 item 5): a member per episode, drawn from the episode's seed."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from agents.mixture import DEFAULT_MEMBERS, MixtureAgent
from gtp_env.registry import make_agent

N_DRAWS = 6000


def test_the_same_seed_draws_the_same_member_in_any_instance():
    a, b = MixtureAgent(), MixtureAgent()
    seeds = range(200)
    assert [a.draw(s) for s in seeds] == [b.draw(s) for s in reversed(seeds)][::-1]
    for s in (3, 17, 3):
        a.reset(seed=s)
        assert a.member == b.draw(s)
    assert len({a.draw(s) for s in seeds}) == len(DEFAULT_MEMBERS)  # the seed matters


def test_resets_without_a_seed_replay_after_the_same_seed():
    a, b = MixtureAgent(), MixtureAgent()
    runs = []
    for agent in (a, b):
        agent.reset(seed=5)
        names = [agent.member]
        for _ in range(50):
            agent.reset()
            names.append(agent.member)
        runs.append(names)
    assert runs[0] == runs[1] and len(set(runs[0])) > 1


@pytest.mark.parametrize(
    "members",
    [
        list(DEFAULT_MEMBERS),
        {"nominal": 3, "cautious": 1, "random": 0},
        {"gtp": 0.5, "aggressive": 1.5},
    ],
)
def test_every_member_is_drawn_with_its_frequency(members):
    """6,000 seeds; each count within 6 binomial standard deviations of N p (a correct
    sampler is outside with probability < 1e-8 per member), a zero weight never."""
    mix = MixtureAgent(members)
    counts = Counter(mix.draw(s) for s in range(N_DRAWS))
    for name, p in zip(mix.names, mix.probabilities, strict=True):
        if p == 0:
            assert counts[name] == 0
            continue
        sd = np.sqrt(N_DRAWS * p * (1 - p))
        assert abs(counts[name] - N_DRAWS * p) <= 6 * sd, (name, counts[name], N_DRAWS * p)


def test_the_episode_is_played_by_the_drawn_member():
    import gtp_env

    par = gtp_env.parallel_env(mode="one_shot")
    mix = MixtureAgent(["nominal", "cautious", "random"])
    for seed in range(6):
        obs, infos = par.reset(seed=seed)
        mix.reset(seed=seed)
        own = make_agent(mix.member)
        own.reset(seed=seed)
        want = own.act(obs["opponent"], infos["opponent"])
        got = mix.act(obs["opponent"], infos["opponent"])
        np.testing.assert_array_equal(np.asarray(got), np.asarray(want))


def test_registered_as_mixture_with_the_default_members():
    mix = make_agent("mixture")
    assert isinstance(mix, MixtureAgent) and mix.names == list(DEFAULT_MEMBERS)
    np.testing.assert_allclose(mix.probabilities, 1 / len(DEFAULT_MEMBERS))


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"members": ["nominal", "speedy"]}, "unknown mixture member 'speedy'; expected one of"),
        ({"members": ["nominal", "mixture"]}, "unknown mixture member 'mixture'"),
        ({"members": ["nominal", "nominal"]}, "members must be distinct"),
        ({"members": []}, "at least one agent"),
        ({"members": "nominal"}, "a list of agent names or a mapping"),
        ({"members": {"nominal": -1}}, "weight of member 'nominal' must be a finite number >= 0"),
        ({"members": {"nominal": "x"}}, "got 'x'"),
        ({"members": {"nominal": float("nan")}}, "got nan"),
        ({"members": {"nominal": 0, "gtp": 0}}, "must not all be 0"),
        ({"members": ["nominal"], "member_kwargs": {"gtp": {}}}, "'gtp', which is not a member"),
    ],
)
def test_bad_members_or_weights_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        MixtureAgent(**kwargs)


def test_act_before_reset_is_an_error():
    with pytest.raises(RuntimeError, match="before reset"):
        MixtureAgent(["nominal"]).act(np.zeros(1), {})
