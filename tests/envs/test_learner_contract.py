"""The env's contract for learners (issue 17): the global state, numeric infos, the reward
transform and the episode length of receding episodes."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gtp_env
from gtp_env.config import ConfigError
from gtp_env.envs.infos import NO_INTERACTION_TIME, OUTCOME_CODES, OUTCOMES, PAYOFF_TERMS
from gtp_env.envs.rewards import (
    LOG_CAPPED_CAP,
    LOG_CAPPED_FLOOR,
    log_capped_payoff,
    log_payoff,
)
from gtp_env.envs.single import ScenarioNominalPolicy
from gtp_env.envs.state import STATE_NAMES, WAYPOINT_SCALE
from gtp_env.geometry.frames import intersection_centre
from gtp_env.model.strategy import agent_bounds, strategy_to_action

AGENTS = ("ego", "opponent")
MODES = ("one_shot", "receding")
S = {name: i for i, name in enumerate(STATE_NAMES)}


def _random_actions(env, rng):
    return {a: rng.uniform(-1.2, 1.2, 6).astype(np.float32) for a in env.agents}


def _lockstep(mode, seed, **kwargs):
    """The same seeded episode with full and numeric infos: yields both steps' infos."""
    full = gtp_env.parallel_env(mode=mode, **kwargs)
    num = gtp_env.parallel_env(mode=mode, infos="numeric", **kwargs)
    (_, fi), (_, ni) = full.reset(seed=seed), num.reset(seed=seed)
    yield full, fi, ni
    rng = np.random.default_rng(seed)
    while full.agents:
        actions = _random_actions(full, rng)
        fo, fr, _, _, fi = full.step(actions)
        no, nr, _, _, ni = num.step(actions)
        assert fr == nr and all(np.array_equal(fo[a], no[a]) for a in AGENTS)
        yield full, fi, ni


# --------------------------------------------------------------------------- state


@pytest.mark.parametrize("mode", MODES)
def test_state_is_both_vehicles_and_the_clock(mode):
    env = gtp_env.parallel_env(mode=mode, step_payoff=True)
    cfg = env.cfg
    cx, cy = intersection_centre(cfg.road.lane_width, cfg.road.R)
    rng = np.random.default_rng(0)
    for seed in range(3):
        env.reset(seed=seed)
        while True:
            state, scene, trajs = env.state(), env.scene, env.trajectories()
            assert state.dtype == np.float32 and env.state_space.contains(state)
            assert state[S["time"]] == pytest.approx(scene.time / cfg.time.episode_duration)
            for a in AGENTS:
                st, tr = scene.vehicle(a), trajs[a]
                assert state[S[f"{a}_v"]] == pytest.approx(st.v / cfg.safety.v_max, abs=1e-6)
                assert state[S[f"{a}_s"]] == pytest.approx(np.clip(st.s / 200, -1, 1), abs=1e-6)
                x, y = np.clip([(tr.x[0, -1] - cx) / 200, (tr.y[0, -1] - cy) / 200], -1, 1)
                assert state[S[f"{a}_x"]] == pytest.approx(x, abs=1e-6)
                assert state[S[f"{a}_y"]] == pytest.approx(y, abs=1e-6)
                assert state[S[f"{a}_cos_theta"]] == pytest.approx(
                    np.cos(tr.theta[0, -1]), abs=1e-6
                )
                committed = st.waypoints is not None
                assert state[S[f"{a}_committed"]] == float(committed)
                wp = np.asarray(st.waypoints if committed else (0.0,) * 4) / WAYPOINT_SCALE
                got = state[[S[f"{a}_{k}"] for k in ("x2", "y2", "x3", "y3")]]
                np.testing.assert_allclose(got, np.clip(wp, -1, 1), atol=1e-6)
            if not env.agents:
                break
            env.step(_random_actions(env, rng))
    # the two vehicles differ: the state is not one agent's observation
    assert state[S["ego_x"]] != state[S["opponent_x"]]


def test_state_before_reset_raises():
    env = gtp_env.parallel_env()
    with pytest.raises(RuntimeError, match="reset"):
        env.state()
    with pytest.raises(RuntimeError, match="reset"):
        _ = env.scene


def test_scene_is_in_full_infos_and_the_structured_state():
    env = gtp_env.parallel_env()
    _, infos = env.reset(seed=0)
    assert infos["ego"]["scene"] is env.scene is infos["opponent"]["scene"]
    assert "state" not in infos["ego"]
    gym = gtp_env.UnprotectedLeftTurnEnv()
    _, info = gym.reset(seed=0)
    assert info["scene"] is gym.scene and gym.state().shape == gym.par.state_space.shape


# --------------------------------------------------------------------------- numeric infos


@pytest.mark.parametrize("kwargs", [{}, {"step_payoff": True}, {"reward": "dense"}])
@pytest.mark.parametrize("mode", MODES)
def test_numeric_infos_have_fixed_keys_and_carry_the_full_values(mode, kwargs):
    for seed in range(4):
        first = None
        for _, fi, ni in _lockstep(mode, seed, **kwargs):
            for a in AGENTS:
                f, n = fi[a], ni[a]
                layout = {k: (type(v), np.shape(v)) for k, v in n.items()}
                first = first or layout
                assert layout == first  # the same keys, types and shapes from reset on
                assert n["role"] == AGENTS.index(a)
                assert n["collision"] == f["collision"] and n["gtc"] == f["gtc"]
                expected = np.asarray(f.get("strategy", np.zeros(6)))
                np.testing.assert_array_equal(n["strategy"], expected)
                assert n["has_payoff"] == ("payoff_terms" in f)
                if "payoff_terms" in f:
                    terms = f["payoff_terms"]
                    for i, name in enumerate(PAYOFF_TERMS):
                        value = terms[name]
                        value = NO_INTERACTION_TIME if value is None else float(value)
                        assert n["payoff"][i] == value, name
                else:
                    assert not n["payoff"].any()
                assert OUTCOMES[n["outcome"]] == f.get("outcome", "running")
                assert all(np.isfinite(np.asarray(v, float)).all() for v in n.values())


def test_outcome_codes_name_every_outcome():
    assert OUTCOMES == ("running", "collision", "cleared", "timeout")
    assert {OUTCOMES[c]: c for c in range(len(OUTCOMES))} == OUTCOME_CODES


def test_numeric_clipped_flag_is_every_clip_and_warnings_stay_available():
    env = gtp_env.parallel_env(infos="numeric")
    env.reset(seed=0)
    big = np.full(6, 1.5, np.float32)
    for _ in range(3):
        _, _, _, _, infos = env.step({"ego": big, "opponent": np.zeros(6, np.float32)})
        assert infos["ego"]["clipped"] and not infos["opponent"]["clipped"]
    warnings = env.episode_warnings
    assert len(warnings["ego"]) == 1 and "clipped" in warnings["ego"][0]
    assert warnings["opponent"] == []
    env.reset(seed=1)
    assert env.episode_warnings == {"ego": [], "opponent": []}


def test_numeric_infos_in_the_gymnasium_env_keep_the_opponent_model_based():
    """The ego's info is numeric; the opponent policy (the scene's nominal) still reads
    the full info, and the transitions are those of the full-info env."""
    a = gtp_env.UnprotectedLeftTurnEnv(infos="numeric")
    b = gtp_env.UnprotectedLeftTurnEnv()
    (oa, ia), (ob, _) = a.reset(seed=3), b.reset(seed=3)
    assert set(ia) == {*gtp_env.parallel_env(infos="numeric").reset(seed=0)[1]["ego"]}
    done = False
    while not done:
        action = np.zeros(6, np.float32)
        oa, ra, ta, tra, ia = a.step(action)
        ob, rb, tb, trb, ib = b.step(action)
        assert (
            np.array_equal(oa, ob) and ra == rb and ia["opponent_reward"] == ib["opponent_reward"]
        )
        done = ta or tra
    assert OUTCOMES[ia["outcome"]] == ib["outcome"]
    with pytest.raises(ValueError, match="infos must be one of"):
        gtp_env.UnprotectedLeftTurnEnv(infos="tensors")


def test_bad_env_arguments_are_named():
    with pytest.raises(ValueError, match=r"infos must be one of \('full', 'numeric'\), got 'flat'"):
        gtp_env.parallel_env(infos="flat")
    with pytest.raises(
        ValueError, match="reward_transform must be None, 'none', 'log1p' or 'log_capped'"
    ):
        gtp_env.parallel_env(reward_transform="clip")
    with pytest.raises(ValueError, match="'log_capped' maps payoffs, not the differences"):
        gtp_env.parallel_env(mode="receding", reward="dense", reward_transform="log_capped")


# --------------------------------------------------------------------------- reward transform


def _transformed_rewards(mode, transform, reward="terminal", episodes=6, rng_seed=0):
    """``(raw reward, transformed reward, info)`` of each agent's every step: the same random
    actions in an env without and one with ``reward_transform=transform``."""
    raw = gtp_env.parallel_env(mode=mode, reward=reward)
    out = gtp_env.parallel_env(mode=mode, reward=reward, reward_transform=transform)
    rng = np.random.default_rng(rng_seed)
    for seed in range(episodes):
        raw.reset(seed=seed)
        out.reset(seed=seed)
        while raw.agents:
            actions = _random_actions(raw, rng)
            _, r_raw, _, _, _ = raw.step(actions)
            _, r_out, _, _, infos = out.step(actions)
            for a in AGENTS:
                yield r_raw[a], r_out[a], infos[a]


@pytest.mark.parametrize("reward", ["terminal", "dense"])
@pytest.mark.parametrize("mode", MODES)
def test_log1p_reward_transform(mode, reward):
    worst = 0.0
    for r_raw, r_log, info in _transformed_rewards(mode, "log1p", reward):
        assert r_log == log_payoff(r_raw)
        assert r_log == pytest.approx(math.copysign(math.log1p(abs(r_raw)), r_raw))
        assert info["raw_reward"] == r_raw
        worst = min(worst, r_log)
    assert -math.log1p(2.0e4) < worst < 0.0


@pytest.mark.parametrize("mode", MODES)
def test_log_capped_reward_transform_keeps_the_order_of_payoffs_below_the_cap(mode):
    """The DQN's transform: monotone in Q, the cap for every payoff above it, and the
    differences between good strategies wider than log1p's."""
    pairs = []
    for r_raw, r_cap, info in _transformed_rewards(mode, "log_capped", episodes=8, rng_seed=1):
        assert info["raw_reward"] == r_raw
        q = -r_raw
        assert r_cap == pytest.approx(-math.log1p(min(q, LOG_CAPPED_CAP) / LOG_CAPPED_FLOOR))
        pairs.append((q, r_cap))
    pairs.sort()
    assert all(
        b[1] <= a[1] for a, b in zip(pairs, pairs[1:], strict=False)
    )  # higher Q, lower reward
    floor = -math.log1p(LOG_CAPPED_CAP / LOG_CAPPED_FLOOR)
    assert all(r == pytest.approx(floor) for q, r in pairs if q >= LOG_CAPPED_CAP)
    # 0.20 against 0.22: about 5.5 times log1p's difference
    wide = log_capped_payoff(-0.20) - log_capped_payoff(-0.22)
    assert wide > 5 * (log_payoff(-0.20) - log_payoff(-0.22))
    with pytest.raises(ValueError, match="maps payoff rewards -Q <= 0, got 0.5"):
        log_capped_payoff(0.5)


def test_the_baselines_transform_is_the_envs():
    from baselines.wrappers import log_payoff as baselines_log_payoff

    assert baselines_log_payoff is log_payoff


# --------------------------------------------------------------------------- episode length


def _wait_then_go(t_go):
    """Ego: stop (v_c = 0) until ``t_go`` [s], then go at 10 m/s on its nominal waypoints;
    the opponent drives its nominal strategy."""

    def act(env, obs, infos):
        scene = infos["ego"]["scene"]
        low, high = agent_bounds(env.cfg, "ego")
        v_c = 10.0 if scene.time >= t_go else 0.0
        ego = strategy_to_action(np.r_[scene.nominal("ego")[:4], v_c, 0.0], low, high)
        opp = ScenarioNominalPolicy().act(obs["opponent"], infos["opponent"])
        return {"ego": np.clip(ego, -1, 1).astype(np.float32), "opponent": opp}

    return act


def test_a_car_that_yields_finishes_after_the_horizon():
    """Regression (issue 17): receding episodes were truncated at the game's horizon
    T_h = 12 s, so a car that waited could not finish; now they run to the episode duration
    while each decision's game still looks T_h ahead."""
    env = gtp_env.parallel_env(scenario="case2")
    policy = _wait_then_go(8.0)
    obs, infos = env.reset(seed=0)
    while env.agents:
        obs, _, term, trunc, infos = env.step(policy(env, obs, infos))
    assert infos["ego"]["outcome"] == "cleared" and term["ego"] and not trunc["ego"]
    t_end = env.scene.time
    assert env.cfg.time.horizon < t_end < env.cfg.time.episode_duration
    # the same play in the episodes of the first release ends at T_h, not cleared
    old = gtp_env.parallel_env(scenario="case2", time={"episode_duration": 12.0})
    obs, infos = old.reset(seed=0)
    while old.agents:
        obs, _, term, trunc, infos = old.step(policy(old, obs, infos))
    assert infos["ego"]["outcome"] == "timeout" and trunc["ego"]
    assert old.scene.time == pytest.approx(12.0)


def test_max_cycles_still_truncates_first():
    env = gtp_env.parallel_env(max_cycles=30)
    env.reset(seed=0)
    stop = np.array([0, 0, 0, 0, -1, -1], np.float32)
    n = 0
    while env.agents:
        _, _, _, trunc, _ = env.step(dict.fromkeys(AGENTS, stop))
        n += 1
    assert n == 30 and trunc["ego"] and env.scene.time == pytest.approx(15.0)


def test_one_shot_episodes_still_cover_the_horizon():
    env = gtp_env.parallel_env(mode="one_shot", time={"episode_duration": 60.0})
    env.reset(seed=0)
    env.step(dict.fromkeys(AGENTS, np.zeros(6, np.float32)))
    assert env.scene.time == pytest.approx(12.0)
    assert env.trajectories()["ego"].t[-1] == pytest.approx(12.0)


@pytest.mark.parametrize(
    ("time", "message"),
    [
        ({"episode_duration": 0.0}, "scenario.time.episode_duration must be a positive number [s]"),
        ({"episode_duration": -3}, "scenario.time.episode_duration must be a positive number [s]"),
        ({"episode_duration": "30"}, "scenario.time.episode_duration must be a positive number"),
        ({"episode_duration": 30.01}, "episode_duration = 30.01 must be a multiple of dt = 0.05"),
        ({"episode_duration": 1e6}, "more than 100000 steps"),
    ],
)
def test_episode_duration_is_validated(time, message):
    with pytest.raises(ConfigError) as err:
        gtp_env.load_scenario("default", time=time)
    assert message in str(err.value)


def test_episode_duration_default_and_override():
    cfg = gtp_env.load_scenario("default")
    assert cfg.time.episode_duration == 30.0 and cfg.time.episode_steps == 600
    env = gtp_env.parallel_env(time={"episode_duration": 20.0})
    assert env.episode_steps == 400
