"""The human-driver models of agents/human.py: gap acceptance (and its presets) and random."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gtp_env
from agents.human import PRESETS, GapAcceptanceAgent, RandomAgent
from gtp_env.config import load_scenario
from gtp_env.model.scene import Scene, VehicleState
from gtp_env.model.strategy import TAU, V_C, action_to_strategy, agent_bounds
from gtp_env.registry import make_agent

CFG = load_scenario("default")
LENGTH = CFG.ego.vehicle.length
LANE = CFG.road.lane_width
DT = CFG.time.dt
V_EGO, S_OPP, V_OPP = 3.0, -10.0, 10.0
"""The ego creeps up at 3 m/s (slow enough that it keeps its speed into the turn); the
oncoming car is 10 m before its stop line at 10 m/s and crosses the zone first."""


@pytest.fixture(scope="module")
def env():
    e = gtp_env.parallel_env()
    yield e
    e.close()


def _scene(s_ego: float, v_ego: float, s_opp: float, v_opp: float) -> Scene:
    return Scene(config=CFG, ego=VehicleState(s_ego, v_ego), opponent=VehicleState(s_opp, v_opp))


def _ego_before(gap: float) -> float:
    """Ego arc length so that it enters the zone about ``gap`` s after the oncoming car clears it."""
    t_clear = (2 * LANE + 0.5 * LENGTH - S_OPP) / V_OPP
    return -0.5 * LENGTH - V_EGO * (gap + t_clear)


def _expected_gap(s_ego: float) -> float:
    """The gap computed by hand on the rollout's time grid (both at constant speed).

    The ego's front corners reach the conflict zone (the square 2 lane widths wide past
    the stop line) when its centre is half a length before the line, still on its straight
    approach; the oncoming car, driving straight, is in it until its rear is past the far
    side: centre at 2 lane widths + half a length.
    """
    t = np.arange(int(round(CFG.time.horizon / DT)) + 1) * DT
    ego_in = t[s_ego + V_EGO * t >= -0.5 * LENGTH][0]
    s_o = S_OPP + V_OPP * t
    opp_last = t[(s_o >= -0.5 * LENGTH) & (s_o <= 2 * LANE + 0.5 * LENGTH)][-1]
    return float(ego_in - opp_last)


def _decide(agent, scene: Scene, env=None, role: str = "ego") -> np.ndarray:
    """One decision of a fresh ``agent`` as ``role`` in ``scene``; the strategy (6,) it asks for."""
    if env is not None:
        obs, infos = env.reset(options={"scene": scene})
        observation, info = obs[role], infos[role]
    else:
        observation, info = np.zeros(16, dtype=np.float32), {"agent": role, "scene": scene}
    agent.reset(seed=0)
    action = agent.act(observation, info)
    assert action.shape == (6,) and np.all(np.abs(action) <= 1.0)
    return action_to_strategy(action, *agent_bounds(CFG, role))


def _goes(strategy: np.ndarray, speed: float) -> bool:
    """Go on at ``speed`` without a stop, or yield (wait 1 s at the line, same cruise speed)."""
    assert strategy[V_C] == pytest.approx(speed, abs=1e-5)
    if strategy[TAU] == pytest.approx(0.0, abs=1e-5):
        return True
    assert strategy[TAU] == pytest.approx(1.0, abs=1e-5)  # the default wait
    return False


# --------------------------------------------------------------------------- #
# Gap acceptance
# --------------------------------------------------------------------------- #


def test_presets_are_the_documented_thresholds():
    assert PRESETS == {"cautious": 4.0, "normal": 2.5, "aggressive": 1.2}
    assert make_agent("gap_acceptance").threshold == 2.5
    assert make_agent("cautious").threshold == 4.0
    assert make_agent("aggressive").threshold == 1.2


@pytest.mark.parametrize("gap", [0.9, 1.5, 2.2, 2.8, 3.0, 3.7, 4.3])
def test_presets_go_when_the_gap_reaches_their_threshold(env, gap):
    """Each preset, on both sides of each threshold (the measured gap is within 0.05 s of ``gap``)."""
    scene = _scene(_ego_before(gap), V_EGO, S_OPP, V_OPP)
    expected = _expected_gap(scene.ego.s)
    assert expected == pytest.approx(gap, abs=DT + 1e-9)
    for name, threshold in (("aggressive", 1.2), ("gap_acceptance", 2.5), ("cautious", 4.0)):
        agent = make_agent(name)
        strategy = _decide(agent, scene, env)
        assert agent.last_gap == pytest.approx(expected, abs=1e-9)
        assert _goes(strategy, V_EGO) == (expected >= threshold), (name, expected)


def test_three_second_gap():
    """The README's example: a 3 s gap is enough for the normal and aggressive drivers only."""
    scene = _scene(_ego_before(3.0), V_EGO, S_OPP, V_OPP)
    assert not _goes(_decide(GapAcceptanceAgent("cautious"), scene), V_EGO)
    assert _goes(_decide(GapAcceptanceAgent("normal"), scene), V_EGO)
    assert _goes(_decide(GapAcceptanceAgent("aggressive"), scene), V_EGO)


def test_threshold_is_inclusive():
    scene = _scene(_ego_before(2.0), V_EGO, S_OPP, V_OPP)
    probe = GapAcceptanceAgent()
    _decide(probe, scene)
    gap = probe.last_gap
    assert math.isfinite(gap) and gap > 1.0
    assert _goes(_decide(GapAcceptanceAgent(threshold=gap), scene), V_EGO)
    assert not _goes(_decide(GapAcceptanceAgent(threshold=gap + 1e-6), scene), V_EGO)


@pytest.mark.parametrize(
    "s_opp, v_opp",
    [(-200.0, 0.0), (20.0, 10.0)],
    ids=["opponent-far-at-rest", "opponent-already-through"],
)
def test_everyone_goes_without_a_conflict(s_opp, v_opp):
    scene = _scene(-30.0, 8.0, s_opp, v_opp)
    for preset in PRESETS:
        agent = GapAcceptanceAgent(preset)
        assert _goes(_decide(agent, scene), 8.0)
        assert agent.last_gap == np.inf


def test_gap_is_the_same_from_either_side():
    scene = _scene(_ego_before(2.0), V_EGO, S_OPP, V_OPP)
    seen = {}
    for role in ("ego", "opponent"):
        agent = GapAcceptanceAgent()
        _decide(agent, scene, role=role)
        seen[role] = agent.last_gap
    assert seen["opponent"] == pytest.approx(seen["ego"], abs=1e-9)
    assert seen["ego"] == pytest.approx(_expected_gap(scene.ego.s), abs=1e-9)


def test_brakes_when_too_late_to_stop_at_the_line():
    # 10 m/s, 5 m before the line: 12.5 m to stop at 4 m/s^2; the oncoming car is there too
    strategy = _decide(GapAcceptanceAgent("aggressive"), _scene(-5.0, 10.0, S_OPP, V_OPP))
    assert strategy[V_C] == pytest.approx(0.0, abs=1e-6)  # cruise speed 0: brake
    assert strategy[TAU] == pytest.approx(0.0, abs=1e-6)  # no stop at the line asked


def test_goes_on_once_past_the_line():
    # centre 1 m before the line: the front is over it; the gap is negative (overlap)
    agent = GapAcceptanceAgent("cautious")
    strategy = _decide(agent, _scene(-1.0, 5.0, -5.0, V_OPP))
    assert agent.last_gap < 0.0
    assert _goes(strategy, 5.0)


def test_cruise_speed_is_the_first_decisions_until_reset():
    agent = GapAcceptanceAgent()
    far = (-200.0, 0.0)
    agent.reset(seed=0)
    for v in (8.0, 5.0):  # the second decision keeps the first speed
        action = agent.act(np.zeros(16), {"agent": "ego", "scene": _scene(-30.0, v, *far)})
        assert action_to_strategy(action, *agent_bounds(CFG, "ego"))[V_C] == pytest.approx(8.0)
    assert _goes(_decide(agent, _scene(-30.0, 5.0, *far)), 5.0)  # reset forgets it
    fixed = GapAcceptanceAgent(desired_speed=11.0)
    assert _goes(_decide(fixed, _scene(-30.0, 5.0, *far)), 11.0)


def test_bad_presets_and_thresholds_are_refused():
    with pytest.raises(ValueError, match="unknown preset"):
        GapAcceptanceAgent("reckless")
    with pytest.raises(ValueError, match="non-negative"):
        GapAcceptanceAgent(threshold=-1.0)


# --------------------------------------------------------------------------- #
# Random
# --------------------------------------------------------------------------- #


def _draws(agent: RandomAgent, seed: int, n: int) -> list:
    agent.reset(seed=seed)
    return [agent.act(np.zeros(16, dtype=np.float32), {}) for _ in range(n)]


def test_random_continuous_actions_are_seeded_and_fill_the_box(env):
    space = env.action_space("ego")
    agent = make_agent("random")
    first = np.array(_draws(agent, 3, 200))
    assert all(space.contains(a) for a in first)
    assert np.array_equal(np.array(_draws(agent, 3, 200)), first)  # reset(seed) replays
    assert np.array_equal(np.array(_draws(RandomAgent(), 3, 200)), first)  # any instance
    assert not np.array_equal(np.array(_draws(agent, 4, 200)), first)
    # an unseeded reset continues the draws (an env seeded once replays its episodes)
    agent.reset(seed=3)
    agent.act(np.zeros(16, dtype=np.float32), {})
    agent.reset()
    assert np.array_equal(agent.act(np.zeros(16, dtype=np.float32), {}), first[1])
    # uniform over the whole box, in every dimension
    assert np.all(first.min(axis=0) < -0.9) and np.all(first.max(axis=0) > 0.9)


def test_random_discrete_actions_are_seeded_and_cover_the_lattice():
    e = gtp_env.parallel_env(action_type="discrete")
    try:
        space = e.action_space("ego")
        agent = RandomAgent(n_actions=int(space.n))
        first = _draws(agent, 3, 500)
        assert all(isinstance(a, int) and space.contains(a) for a in first)
        assert set(first) == set(range(int(space.n)))
        assert _draws(agent, 3, 500) == first
        assert _draws(RandomAgent(n_actions=int(space.n)), 4, 500) != first
    finally:
        e.close()
