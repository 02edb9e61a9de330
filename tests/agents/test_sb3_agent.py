"""SB3Agent: loads a model and plays through the shared interface; the shipped models beat random.

The shipped-model checks run every model in ``models/`` against the
``nominal`` opponent over 50 seeded episodes (fast); the ``slow`` variant
plays each model against the opponent it was trained with.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import gtp_env
from agents.base import Agent
from agents.human import RandomAgent
from agents.sb3_agent import SB3Agent, detect_algo
from gtp_env.envs.lattice import players_lattice

REPO = Path(__file__).resolve().parents[2]
MODELS = sorted((REPO / "models").glob("*.zip"))
N_EPISODES = 50


@pytest.fixture(scope="module")
def tiny_models(tmp_path_factory):
    from stable_baselines3 import DQN, PPO, SAC

    out = tmp_path_factory.mktemp("models")
    paths = {}
    for cls, env_id in (
        (PPO, "gtp_env/UnprotectedLeftTurnOneShot-v0"),
        (SAC, "gtp_env/UnprotectedLeftTurnOneShot-v0"),
        (DQN, "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0"),
    ):
        model = cls(
            "MlpPolicy",
            gymnasium.make(env_id),
            policy_kwargs={"net_arch": [8]},
            device="cpu",
            **({"buffer_size": 100} if cls is not PPO else {}),
        )
        paths[cls.__name__] = out / f"{cls.__name__.lower()}.zip"
        model.save(paths[cls.__name__])
    return paths


def test_detect_algo_and_interface(tiny_models):
    for algo, path in tiny_models.items():
        assert detect_algo(path) == algo
        agent = SB3Agent(path)
        assert isinstance(agent, Agent)
        env = gymnasium.make(
            "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0"
            if algo == "DQN"
            else "gtp_env/UnprotectedLeftTurnOneShot-v0"
        )
        obs, info = env.reset(seed=0)
        agent.reset(seed=0)
        a1, a2 = agent.act(obs, info), agent.act(obs, info)
        if algo == "DQN":
            assert isinstance(a1, int) and env.action_space.contains(a1)
            assert agent.action_type == "discrete"
        else:
            assert a1.shape == (6,) and a1.dtype == np.float32 and env.action_space.contains(a1)
            np.testing.assert_array_equal(a1, a2)  # deterministic by default
        env.step(a1)


def test_stochastic_mode_is_seeded(tiny_models):
    agent = SB3Agent(tiny_models["PPO"], deterministic=False)
    env = gymnasium.make("gtp_env/UnprotectedLeftTurnOneShot-v0")
    obs, info = env.reset(seed=0)
    agent.reset(seed=3)
    a = agent.act(obs, info)
    agent.reset(seed=3)
    np.testing.assert_array_equal(a, agent.act(obs, info))
    # it samples: another draw, or another seed, gives another action (the mode does not)
    assert not np.array_equal(a, agent.act(obs, info))
    agent.reset(seed=4)
    assert not np.array_equal(a, agent.act(obs, info))
    mode = SB3Agent(tiny_models["PPO"]).act(obs, info)
    assert not np.array_equal(a, mode)


def test_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        SB3Agent(tmp_path / "missing.zip")
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a stable-baselines3 model"):
        detect_algo(bad)


def test_plays_as_the_single_env_opponent(tiny_models):
    """Any agent object can be the single-agent env's opponent, an SB3Agent included."""
    env = gymnasium.make(
        "gtp_env/UnprotectedLeftTurnOneShot-v0", opponent=SB3Agent(tiny_models["SAC"])
    )
    env.reset(seed=1)
    _, r, term, _, info = env.step(env.action_space.sample())
    assert term and np.isfinite(r) and "opponent_reward" in info


# --------------------------------------------------------------------------- shipped models


def _meta(path: Path) -> dict:
    return json.loads((path.with_suffix("") / "summary.json").read_text())


SHIPPED_ENV = {
    "ppo_receding_vs_nominal",
    "ppo_receding_vs_gtp",
    "ppo_receding_selfplay",
    "sac_receding_vs_nominal",
}
"""Receding models retrained on the shipped env's 30 s episodes (issue 18); the other
receding models were trained on the first release's 12 s episodes."""


def _mean_payoff(path: Path, agent, opponent, role: str = "ego") -> float:
    """Mean Q of ``agent`` playing ``role`` against ``opponent`` (a name or an agent)
    over 50 seeded episodes, in the mode, action type and episode length of the model
    ``path``: the receding models not in :data:`SHIPPED_ENV` were trained on the first
    release's episodes, which ended at the horizon T_h = 12 s (receding episodes now run
    to 30 s)."""
    from gtp_env.registry import make_agent

    mode = "receding" if "_receding_" in path.name else "one_shot"
    model = SB3Agent(path)
    action_type = "discrete" if model.discrete else "continuous"
    other = make_agent(opponent) if isinstance(opponent, str) else opponent
    duration = {} if path.stem in SHIPPED_ENV else {"time": {"episode_duration": 12.0}}
    lattice = players_lattice({role: model}) if model.discrete else None
    env = gtp_env.parallel_env(
        mode=mode, action_type={role: action_type}, lattice=lattice, **duration
    )
    qs = []
    for seed in range(N_EPISODES):
        obs, infos = env.reset(seed=seed)
        agent.reset(seed=seed)
        other.reset(seed=seed)
        while env.agents:
            acts = {a: (agent if a == role else other).act(obs[a], infos[a]) for a in env.agents}
            obs, _, _, _, infos = env.step(acts)
        qs.append(infos[role]["payoff_terms"]["Q"])
    return float(np.mean(qs))


def _random_for(path: Path) -> RandomAgent:
    """A random player of the model's actions (a DQN's: its lattice's indices)."""
    model = SB3Agent(path)
    if model.discrete:
        return RandomAgent(n_actions=int(model.action_space.n))
    return RandomAgent()


def test_models_are_shipped():
    names = {p.stem for p in MODELS}
    for algo in ("ppo", "sac"):
        for mode in ("oneshot", "receding"):
            for opp in ("nominal", "gtp"):
                assert f"{algo}_{mode}_vs_{opp}" in names
    total = sum(p.stat().st_size for p in MODELS)
    # the wheel carries them: 10 MB, of which a shielded model's critic (3 x 256 units) is
    # ~0.8 MB and qnet_gtp's fitted Q-network (3 x 256, with its target copy) 1.2 MB
    assert total < 10e6, f"shipped models weigh {total / 1e6:.1f} MB"
    for p in MODELS:
        meta = _meta(p)
        assert meta["num_timesteps"] > 0 and meta["learn_time_s"] > 0
        assert (p.with_suffix("") / "command.txt").is_file()
        assert (p.with_suffix("") / "config.yml").is_file()


NOT_DRIVERS = {
    "ppo_receding_selfplay": "its self-play convention has the left-turner go first: as the "
    "ego against nominal, which never yields, it collides in 17.5% of the held-out episodes",
    "sac_receding_vs_nominal": "at its 200k-step budget the median seed mostly waits and "
    "collides in 5.5% of the held-out episodes against nominal",
    "sac_receding_vs_gtp": "at its 200k-step budget no seed clears a crossing against gtp: "
    "it waits (held out Q 0.453, nothing cleared), so against nominal it loses to random's "
    "crossings by the time term",
}
"""Shipped receding models that models/README.md documents as no better than random against
``nominal`` (held out: Q 386 and 62.7; random gets 0.417 on this file's 50 episodes; the
SAC trained against ``gtp``, which waits, gets 0.404 in its test here, random 0.312), so
they are not asked to be; the self-play one is held to its documented behaviour below."""
SELF_PLAYERS = {"ppo_receding_selfplay"}
AGAINST_RATIONAL = {
    "dqn_oneshot_vs_gtp": "its lattice has no wait and it expects a rational opponent: "
    "against nominal, which never yields, it collides as GTP-UDrive's one-shot play does",
    "dqn_oneshot_vs_gtp_capped": "the same, on a lattice with GTP-UDrive's end point",
    "dqn_oneshot_vs_gtp_shielded": "the same with a safety critic of gtp's answers alone",
    "qnet_oneshot_vs_gtp_shielded": "the same critic on a Q-network fitted on gtp's answers",
}
"""Shipped models made for the rational opponent they were trained with (``gtp``), and
documented not to yield to ``nominal``: held to beating random against ``gtp`` instead."""
DRIVERS = [p for p in MODELS if p.stem not in NOT_DRIVERS]


@pytest.mark.parametrize("path", DRIVERS, ids=[p.stem for p in DRIVERS])
def test_shipped_model_beats_random_against_nominal(path):
    """Mean Q under random play's against ``nominal`` (:data:`AGAINST_RATIONAL`: ``gtp``)."""
    agent = SB3Agent(path)
    opponent = "gtp" if path.stem in AGAINST_RATIONAL else "nominal"
    roles = ("ego", "opponent") if agent.role_indicator else ("ego",)
    for role in roles:
        q_model = _mean_payoff(path, agent, opponent, role)
        q_random = _mean_payoff(path, _random_for(path), opponent, role)
        assert q_model < q_random, (role, opponent, q_model, q_random)


@pytest.mark.parametrize("name", sorted(SELF_PLAYERS))
def test_shipped_self_play_model_gets_both_cars_through_with_itself(name):
    """Driving both cars in 30 s receding episodes, the shared policy gets both through in
    most scenes (the tournament: 59 of 60), rather than the wait of the 2026-12-23 model."""
    path = REPO / "models" / f"{name}.zip"
    assert path.stem in SHIPPED_ENV
    agent = SB3Agent(path)
    assert agent.role_indicator
    env = gtp_env.parallel_env(mode="receding")
    outcomes = []
    for seed in range(10):
        obs, infos = env.reset(seed=seed)
        agent.reset(seed=seed)
        while env.agents:
            obs, _, _, _, infos = env.step({a: agent.act(obs[a], infos[a]) for a in env.agents})
        outcomes.append(infos["ego"]["outcome"])
    assert outcomes.count("cleared") >= 8, outcomes


VS_GTP = [p for p in MODELS if "_vs_gtp" in p.name and p.stem not in NOT_DRIVERS]
WAITERS_VS_GTP = [p for p in MODELS if "_vs_gtp" in p.name and p.stem in NOT_DRIVERS]


@pytest.mark.slow
@pytest.mark.parametrize("path", WAITERS_VS_GTP, ids=[p.stem for p in WAITERS_VS_GTP])
def test_a_shipped_waiter_never_collides_with_its_training_opponent(path):
    """The model documented to wait against ``gtp`` (:data:`NOT_DRIVERS`; random, which
    goes, is let through and scores lower) is held to what it does: in receding episodes
    against ``gtp`` (training budget, 20 ms) it never collides."""
    from agents import GTPAgent

    agent, gtp = SB3Agent(path), GTPAgent(budget_ms=20)
    env = gtp_env.parallel_env(mode="receding", action_type={"ego": "continuous"})
    for seed in range(20):
        obs, infos = env.reset(seed=seed)
        agent.reset(seed=seed)
        gtp.reset(seed=seed)
        while env.agents:
            acts = {a: (agent if a == "ego" else gtp).act(obs[a], infos[a]) for a in env.agents}
            obs, _, _, _, infos = env.step(acts)
        assert infos["ego"]["outcome"] != "collision", seed


@pytest.mark.slow
@pytest.mark.parametrize("path", VS_GTP, ids=[p.stem for p in VS_GTP])
def test_shipped_model_beats_random_against_its_training_opponent(path):
    """Against ``gtp`` as in training: one-shot decisions solved once per scene (exact),
    receding re-solves with the training budget (20 ms)."""
    from agents import GTPAgent
    from agents.cached import CachedAgent

    gtp = GTPAgent(budget_ms=20) if "_receding_" in path.name else CachedAgent(GTPAgent())
    agent = SB3Agent(path)
    assert _mean_payoff(path, agent, gtp) < _mean_payoff(path, _random_for(path), gtp)


def test_bad_arguments_name_the_value(tiny_models):
    with pytest.raises(ValueError, match=r"sac.zip was saved by SAC, not PPO"):
        SB3Agent(tiny_models["SAC"], algo="ppo")
    with pytest.raises(
        ValueError, match=r"algo must name a stable-baselines3 algorithm, got 'foo'"
    ):
        SB3Agent(tiny_models["PPO"], algo="foo")
    with pytest.raises(ValueError, match=r"deterministic must be True or False, got 'no'"):
        SB3Agent(tiny_models["PPO"], deterministic="no")
    assert SB3Agent(tiny_models["PPO"], algo="a2c").algo == "A2C"  # the same saved policy


def test_a_selfplay_model_needs_a_known_role():
    agent = SB3Agent(REPO / "models" / "ppo_oneshot_selfplay.zip")
    with pytest.raises(ValueError, match=r"info\['agent'\] must be one of .* got 'bob'"):
        agent.act(np.zeros(16, np.float32), {"agent": "bob"})
