"""Behaviour of the environments beyond the official checkers.

Whole-episode determinism, observations inside their space (random, extreme
and degenerate play), action validation and clipping, rewards (terminal and
dense), termination, receding-horizon semantics (waypoint locking, waits),
lattices, the single-agent face and its opponents, pickling and subprocesses,
rendering glue.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import multiprocessing
import pickle
import subprocess
import sys
import types
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from hypothesis import given, settings
from hypothesis import strategies as st

import gtp_env
from gtp_env.config import ConfigError
from gtp_env.envs.lattice import WAYPOINT_VARIANTS, build_lattice
from gtp_env.envs.observation import OBS_DIM, OBSERVATION_NAMES
from gtp_env.envs.single import ScenarioNominalPolicy
from gtp_env.model.paths import build_paths
from gtp_env.model.payoff import payoff_matrix
from gtp_env.model.scene import Scene, VehicleState, evaluate, initial_scene, rollout_agent
from gtp_env.model.strategy import agent_bounds, strategy_to_action

AGENTS = ("ego", "opponent")
MODES = ("one_shot", "receding")
IDX = {name: i for i, name in enumerate(OBSERVATION_NAMES)}


def nominal_actions(obs, infos, env):
    return {a: ScenarioNominalPolicy().act(obs[a], infos[a]) for a in env.agents}


def run_episode(env, seed, policy="random", rng=None):
    """Play one episode; return the list of (obs, rewards, terms, truncs, infos) and the actions."""
    rng = rng if rng is not None else np.random.default_rng(seed)
    obs, infos = env.reset(seed=seed)
    out = [(obs, None, None, None, infos)]
    while env.agents:
        if policy == "random":
            actions = {
                a: (
                    int(rng.integers(env.action_space(a).n))
                    if isinstance(env.action_space(a), gymnasium.spaces.Discrete)
                    else rng.uniform(-1, 1, 6).astype(np.float32)
                )
                for a in env.agents
            }
        elif policy == "nominal":
            actions = nominal_actions(obs, infos, env)
        else:
            actions = policy(obs, infos, env)
        obs, rew, term, trunc, infos = env.step(actions)
        out.append((obs, rew, term, trunc, infos))
    return out


def assert_finite_and_inside(env, steps):
    for obs, rew, _, _, infos in steps:
        for a in AGENTS:
            assert obs[a].dtype == np.float32 and obs[a].shape == (OBS_DIM,)
            assert np.all(np.isfinite(obs[a])), obs[a]
            assert env.observation_space(a).contains(obs[a]), obs[a]
            if rew is not None:
                assert isinstance(rew[a], float) and math.isfinite(rew[a])
            for k, v in infos[a].get("payoff_terms", {}).items():
                assert v is None or math.isfinite(v), (k, v)


# --------------------------------------------------------------------------- determinism


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
@pytest.mark.parametrize("reward", ["terminal", "dense"])
def test_whole_episodes_are_deterministic(mode, action_type, reward):
    kw = {"mode": mode, "action_type": action_type, "reward": reward}
    e1, e2 = gtp_env.parallel_env(**kw), gtp_env.parallel_env(**kw)
    for seed in (0, 1):
        r1 = run_episode(e1, seed, rng=np.random.default_rng(100 + seed))
        r2 = run_episode(e2, seed, rng=np.random.default_rng(100 + seed))
        assert len(r1) == len(r2)
        for a, b in zip(r1, r2, strict=True):
            assert data_equivalence(a, b, exact=True)
    # unseeded resets continue the generator identically
    e1.reset(seed=7)
    e2.reset(seed=7)
    for _ in range(3):
        o1, _ = e1.reset()
        o2, _ = e2.reset()
        assert data_equivalence(o1, o2, exact=True)


def test_seeds_change_the_initial_state():
    env = gtp_env.parallel_env()
    o1, _ = env.reset(seed=1)
    o2, _ = env.reset(seed=2)
    assert not np.array_equal(o1["ego"], o2["ego"])


# --------------------------------------------------------------------------- observations


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_observations_inside_space_over_random_episodes(mode, action_type):
    env = gtp_env.parallel_env(mode=mode, action_type=action_type, step_payoff=True)
    for seed in range(25 if mode == "receding" else 60):
        assert_finite_and_inside(env, run_episode(env, seed))


@pytest.mark.parametrize("mode", MODES)
def test_all_64_corner_actions(mode):
    """Every corner of [-1, 1]^6 for the ego, against the mirrored corner for the opponent."""
    env = gtp_env.parallel_env(mode=mode, step_payoff=True)
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=6)), dtype=np.float32)
    for i, c in enumerate(corners):
        fixed = {"ego": c, "opponent": corners[-1 - i]}
        steps = run_episode(env, seed=i, policy=lambda o, inf, e, f=fixed: dict(f))
        assert_finite_and_inside(env, steps)
        assert steps[-1][4]["ego"]["outcome"] in ("collision", "cleared", "timeout")


def test_stopped_vehicles():
    """v_c = 0 for both: they stop, the episode runs to its duration (30 s, not the horizon
    T_h = 12 s), nothing blows up."""
    env = gtp_env.parallel_env(step_payoff=True)
    stop = np.array([0, 0, 0, 0, -1, -1], dtype=np.float32)
    steps = run_episode(env, 3, policy=lambda o, i, e: dict.fromkeys(e.agents, stop))
    assert_finite_and_inside(env, steps)
    obs, _, term, trunc, infos = steps[-1]
    assert trunc == {"ego": True, "opponent": True} and not any(term.values())
    assert infos["ego"]["outcome"] == "timeout"
    assert len(steps) - 1 == 60
    assert env.scene.ego.v == pytest.approx(0.0, abs=1e-9)
    assert env.scene.time == pytest.approx(30.0)
    assert env.trajectories()["ego"].t[-1] == pytest.approx(30.0)
    # the observed clock saturates at T_h; the state's clock runs to the episode duration
    assert obs["ego"][IDX["v"]] == 0.0 and obs["ego"][IDX["time"]] == pytest.approx(1.0)
    assert steps[25][0]["ego"][IDX["time"]] == 1.0 and env.state()[-1] == pytest.approx(1.0)


def test_vehicles_starting_at_the_line_and_inside_the_box():
    env = gtp_env.parallel_env(
        ego={"distance": 0.0, "speed": 0.0}, opponent={"distance": 0.0, "speed": 0.0}
    )
    assert_finite_and_inside(env, run_episode(env, 0))
    for mode in MODES:
        env = gtp_env.parallel_env(mode=mode, step_payoff=True)
        env.reset(seed=0)
        cfg = env.cfg
        wp_e = tuple(float(x) for x in env.scene.nominal("ego")[:4])
        wp_o = tuple(float(x) for x in env.scene.nominal("opponent")[:4])
        scene = Scene(
            config=cfg,
            ego=VehicleState(s=4.0, v=3.0, waypoints=wp_e),
            opponent=VehicleState(s=2.0, v=10.0, waypoints=wp_o),
            time=0.0,
        )
        for seed in range(3):
            obs, infos = env.reset(seed=seed, options={"scene": scene})
            assert obs["ego"][IDX["committed"]] == 1.0 and obs["ego"][IDX["d_zone"]] == 0.0
            steps = [(obs, None, None, None, infos)]
            rng = np.random.default_rng(seed)
            while env.agents:
                out = env.step({a: rng.uniform(-1, 1, 6) for a in env.agents})
                steps.append((out[0], out[1], out[2], out[3], out[4]))
            assert_finite_and_inside(env, steps)


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    actions=st.lists(
        st.lists(st.floats(-1.0, 1.0, width=32), min_size=12, max_size=12),
        min_size=1,
        max_size=24,
    ),
)
def test_observations_inside_space_property(seed, actions):
    env = gtp_env.parallel_env(step_payoff=True)
    obs, infos = env.reset(seed=seed)
    steps = [(obs, None, None, None, infos)]
    for row in itertools.cycle(actions):
        if not env.agents:
            break
        a = np.asarray(row, dtype=np.float32)
        out = env.step({"ego": a[:6], "opponent": a[6:]})
        steps.append(out)
    assert_finite_and_inside(env, steps)


def test_observation_layout_matches_the_scene():
    env = gtp_env.parallel_env(scenario="case1")
    obs, infos = env.reset(seed=0)
    cfg, scene = env.cfg, env.scene
    o = obs["ego"]
    assert o[IDX["v"]] == pytest.approx(13.0 / cfg.safety.v_max)
    assert o[IDX["s"]] == pytest.approx(-80.0 / 200.0)
    assert o[IDX["d_stop"]] == pytest.approx((80.0 - 3.9 / 2) / 200.0, rel=1e-6)
    assert o[IDX["d_zone"]] == pytest.approx((80.0 - 3.9 / 2) / 200.0, rel=1e-6)
    assert o[IDX["sin_theta"]] == pytest.approx(1.0)
    assert o[IDX["committed"]] == 0.0 and o[IDX["time"]] == 0.0
    # the oncoming opponent is straight ahead of the ego, heading the other way
    assert o[IDX["other_dx"]] > 0.5 and abs(o[IDX["other_dy"]]) < 0.05
    assert o[IDX["other_cos"]] == pytest.approx(-1.0)
    # the opponent sees the ego ahead of it too
    assert obs["opponent"][IDX["other_dx"]] > 0.5
    assert infos["ego"]["scene"] is scene and infos["opponent"]["scene"] is scene
    assert scene.ego.s == -80.0 and scene.opponent.s == -110.0


# --------------------------------------------------------------------------- actions


@pytest.mark.parametrize(
    "bad",
    [
        np.full(6, np.nan),
        np.array([0, 0, 0, np.inf, 0, 0]),
        np.zeros(5),
        np.zeros((1, 6)),
        np.zeros(7),
        "go",
        None,
        ["0"] * 6,
        np.ones(6, dtype=bool),
        np.zeros(6, dtype=complex),
        [0, 0, 0, 0, 0, None],
    ],
    ids=[
        "nan",
        "inf",
        "short",
        "2d",
        "long",
        "string",
        "none",
        "digit-strings",
        "bools",
        "complex",
        "object",
    ],
)
def test_bad_continuous_actions_raise(bad):
    env = gtp_env.parallel_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action of 'ego'"):
        env.step({"ego": bad, "opponent": np.zeros(6)})
    # integers are numbers
    env.reset(seed=0)
    env.step({"ego": [0, 0, 0, 0, 1, -1], "opponent": np.zeros(6, dtype=np.int32)})
    env.reset(seed=0)
    # the environment is unharmed: a legal step still works
    env.step({"ego": np.zeros(6), "opponent": np.zeros(6)})


@pytest.mark.parametrize("bad", [36, -1, 2.0, True, np.array([1, 2]), "3"])
def test_bad_discrete_actions_raise(bad):
    env = gtp_env.parallel_env(action_type="discrete")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action of 'opponent'"):
        env.step({"ego": 0, "opponent": bad})
    env.step({"ego": np.int64(3), "opponent": np.array([5])})


def test_unknown_and_missing_agent_keys_raise():
    env = gtp_env.parallel_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="unknown agent key"):
        env.step({"ego": np.zeros(6), "opponent": np.zeros(6), "cyclist": np.zeros(6)})
    with pytest.raises(ValueError, match="missing action"):
        env.step({"ego": np.zeros(6)})
    with pytest.raises(ValueError, match="dict keyed by agent"):
        env.step([np.zeros(6), np.zeros(6)])
    with pytest.raises(ValueError, match="unknown agent"):
        env.action_space("cyclist")


def test_step_outside_an_episode_raises():
    env = gtp_env.parallel_env(mode="one_shot")
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"ego": np.zeros(6), "opponent": np.zeros(6)})
    env.reset(seed=0)
    env.step({"ego": np.zeros(6), "opponent": np.zeros(6)})
    with pytest.raises(RuntimeError, match="episode is over"):
        env.step({"ego": np.zeros(6), "opponent": np.zeros(6)})


def test_out_of_range_actions_are_clipped_and_reported_once():
    env = gtp_env.parallel_env()
    env.reset(seed=0)
    big = np.array([3, -2, 0, 0, 5, -9], dtype=np.float32)
    _, _, _, _, infos = env.step({"ego": big, "opponent": np.zeros(6)})
    assert (
        len(infos["ego"]["warnings"]) == 1 and "clipped to [-1, 1]" in infos["ego"]["warnings"][0]
    )
    assert "warnings" not in infos["opponent"]
    low, high = env.strategy_bounds("ego")
    np.testing.assert_allclose(
        infos["ego"]["strategy"], [high[0], low[1], *(0.5 * (low + high))[2:4], high[4], low[5]]
    )
    _, _, _, _, infos = env.step({"ego": big, "opponent": np.zeros(6)})
    assert "warnings" not in infos["ego"]
    env.reset(seed=0)  # a new episode reports again
    _, _, _, _, infos = env.step({"ego": big, "opponent": np.zeros(6)})
    assert "warnings" in infos["ego"]


def test_constructor_arguments_are_validated():
    with pytest.raises(ValueError, match="mode"):
        gtp_env.parallel_env(mode="static")
    with pytest.raises(ValueError, match="reward"):
        gtp_env.parallel_env(reward="shaped")
    with pytest.raises(ValueError, match="action_type"):
        gtp_env.parallel_env(action_type="multi")
    with pytest.raises(ValueError, match="render_mode"):
        gtp_env.parallel_env(render_mode="ansi")
    with pytest.raises(ValueError, match="max_cycles"):
        gtp_env.parallel_env(max_cycles=0)
    with pytest.raises(ConfigError, match=r"scenario\.time\.dt"):
        gtp_env.parallel_env(time={"dt": -1})
    with pytest.raises(ConfigError, match="not a known key"):
        gtp_env.parallel_env(weather="rain")
    with pytest.raises(ConfigError, match="unknown scenario"):
        gtp_env.parallel_env(scenario="no-such-scenario")


def test_scenario_overrides_and_yaml_path(tmp_path):
    env = gtp_env.parallel_env(
        time={"horizon": 6.0, "episode_duration": 6.0}, ego={"distance": 30.0, "speed": 8.0}
    )
    assert env.cfg.time.horizon == 6.0 and env.cfg.time.episode_duration == 6.0
    steps = run_episode(env, 0, policy=lambda o, i, e: dict.fromkeys(e.agents, np.full(6, -1.0)))
    assert len(steps) - 1 == 12
    path = tmp_path / "mine.yaml"
    path.write_text("name: mine\nego: {distance: 25.0, speed: 7.0}\n")
    env = gtp_env.parallel_env(scenario=str(path))
    env.reset(seed=0)
    assert env.cfg.name == "mine" and env.scene.ego.s == -25.0


# --------------------------------------------------------------------------- rewards


def test_terminal_reward_is_minus_q_of_the_executed_trajectories():
    env = gtp_env.parallel_env()
    for seed in range(6):
        steps = run_episode(env, seed, policy="nominal" if seed % 2 else "random")
        for _, rew, _, _, _ in steps[1:-1]:
            assert rew == {"ego": 0.0, "opponent": 0.0}
        trajs = env.trajectories()
        assert trajs["ego"].t.shape == trajs["opponent"].t.shape
        pay = payoff_matrix(trajs["ego"], trajs["opponent"], env.cfg)
        final_rew, final_infos = steps[-1][1], steps[-1][4]
        for a in AGENTS:
            assert final_rew[a] == -pay.player(a).Q[0, 0]
            assert final_infos[a]["payoff_terms"]["Q"] == pay.player(a).Q[0, 0]


def test_dense_rewards_sum_to_minus_q_and_match_terminal():
    dense, terminal = gtp_env.parallel_env(reward="dense"), gtp_env.parallel_env()
    for seed in range(6):
        policy = "nominal" if seed % 2 else "random"
        sd = run_episode(dense, seed, policy, rng=np.random.default_rng(seed))
        st_ = run_episode(terminal, seed, policy, rng=np.random.default_rng(seed))
        for a in AGENTS:
            total = math.fsum(step[1][a] for step in sd[1:])
            q = sd[-1][4][a]["payoff_terms"]["Q"]
            assert total == pytest.approx(-q, rel=1e-9, abs=1e-9)
            assert st_[-1][1][a] == pytest.approx(-q, rel=1e-12)
            # each dense reward is minus the change of the prefix payoff
            qs = [0.0] + [step[4][a]["payoff_terms"]["Q"] for step in sd[1:]]
            for k, step in enumerate(sd[1:], start=1):
                assert step[1][a] == pytest.approx(-(qs[k] - qs[k - 1]), abs=1e-12)


def test_one_shot_reward_is_the_static_game():
    env = gtp_env.parallel_env(mode="one_shot")
    obs, infos = env.reset(seed=4)
    scene = env.scene
    rng = np.random.default_rng(0)
    actions = {a: rng.uniform(-1, 1, 6) for a in AGENTS}
    _, rew, term, trunc, infos = env.step(actions)
    from gtp_env.model.scene import evaluate
    from gtp_env.model.strategy import action_to_strategy

    s = {a: action_to_strategy(actions[a], *agent_bounds(env.cfg, a)) for a in AGENTS}
    pay, _, _ = evaluate(scene, s["ego"], s["opponent"])
    assert rew["ego"] == -pay.ego.Q[0, 0] and rew["opponent"] == -pay.opponent.Q[0, 0]
    assert term == {"ego": True, "opponent": True} and trunc == {"ego": False, "opponent": False}
    assert env.agents == [] and env.scene.time == pytest.approx(env.cfg.time.horizon)
    assert infos["ego"]["collision"] == bool(pay.collision[0, 0])


def test_infos_are_documented_and_stable():
    env = gtp_env.parallel_env(step_payoff=True)
    obs, infos = env.reset(seed=0)
    terms = {"Q", "f", "penalty", "C", "I_safe", "I_eff", "safety_zone", "lane_boundary",
             "off_road", "curvature_excess", "infeasible", "min_gtc", "t_min_gtc", "collision"}  # fmt: skip
    for a in AGENTS:
        assert infos[a]["agent"] == a and isinstance(infos[a]["scene"], Scene)
        assert set(infos[a]["payoff_terms"]) == terms
        assert {"collision", "gtc"} <= set(infos[a])
    steps = run_episode(env, 0, "nominal")
    for _, _, _, _, infos in steps[1:]:
        for a in AGENTS:
            assert {"agent", "scene", "collision", "gtc", "strategy", "payoff_terms"} <= set(
                infos[a]
            )
            assert set(infos[a]["payoff_terms"]) == terms
    assert steps[-1][4]["ego"]["outcome"] in ("collision", "cleared", "timeout")
    assert all("outcome" not in step[4]["ego"] for step in steps[:-1])
    # terminal mode without step_payoff: payoff terms in the last step only
    env = gtp_env.parallel_env()
    steps = run_episode(env, 0, "nominal")
    assert all("payoff_terms" not in step[4]["ego"] for step in steps[:-1])
    assert set(steps[-1][4]["ego"]["payoff_terms"]) == terms


# --------------------------------------------------------------------------- episode end


def test_nominal_scenario_collides_and_stops_at_impact():
    env = gtp_env.parallel_env(scenario="nominal")
    steps = run_episode(env, 0, "nominal")
    _, _, term, trunc, infos = steps[-1]
    assert term == {"ego": True, "opponent": True} and not any(trunc.values())
    assert infos["ego"]["outcome"] == "collision" and infos["ego"]["collision"]
    assert infos["ego"]["gtc"] == 0.0
    e, o = env.trajectories()["ego"], env.trajectories()["opponent"]
    pay = payoff_matrix(e, o, env.cfg)
    assert pay.collision[0, 0] and pay.t_min_gtc[0, 0] == pytest.approx(e.t[-1])
    # the executed trajectories stop at the first instant of contact
    before = payoff_matrix(
        env._tracks["ego"].trajectory(e.t.shape[0] - 1),
        env._tracks["opponent"].trajectory(e.t.shape[0] - 1),
        env.cfg,
    )
    assert not before.collision[0, 0]
    # the one-shot game sees the collision of the nominal strategies (the receding agent
    # re-plans its cruise speed at each decision, agents/nominal.py: its impact may differ)
    env1 = gtp_env.parallel_env(scenario="nominal", mode="one_shot")
    steps1 = run_episode(env1, 0, "nominal")
    assert steps1[-1][4]["ego"]["outcome"] == "collision"
    scene = initial_scene(env1.cfg, 0)
    pay1, _, _ = evaluate(scene, scene.nominal("ego"), scene.nominal("opponent"))
    assert pay1.collision[0, 0]
    assert steps1[-1][4]["ego"]["payoff_terms"]["t_min_gtc"] == pytest.approx(pay1.t_min_gtc[0, 0])


def test_both_through_terminates_with_cleared():
    env = gtp_env.parallel_env(scenario="default")
    outcomes = set()
    for seed in range(8):
        steps = run_episode(env, seed, "nominal")
        outcome = steps[-1][4]["ego"]["outcome"]
        outcomes.add(outcome)
        if outcome == "cleared":
            assert all(steps[-1][2].values()) and not any(steps[-1][3].values())
            assert all(env._tracks[a].cleared for a in AGENTS)
            obs = steps[-1][0]
            assert obs["ego"][IDX["d_zone"]] < 0 and obs["opponent"][IDX["d_zone"]] < 0
    assert "cleared" in outcomes


def test_max_cycles_truncates():
    env = gtp_env.parallel_env(max_cycles=3)
    steps = run_episode(env, 0)
    assert len(steps) - 1 == 3 and all(steps[-1][3].values())
    assert steps[-1][4]["ego"]["outcome"] == "timeout"


# --------------------------------------------------------------------------- receding semantics


def test_waypoints_lock_once_in_the_curve():
    """After p1 the waypoint part of an action is ignored; before it, it applies."""
    rng = np.random.default_rng(0)

    def wiggle(obs, infos, env):
        acts = {}
        for a in env.agents:
            act = strategy_to_action(infos[a]["scene"].nominal(a), *agent_bounds(env.cfg, a))
            act[:4] = rng.uniform(-1, 1, 4)  # a different path every decision
            acts[a] = act
        return acts

    env = gtp_env.parallel_env(ego={"distance": 12.0, "speed": 8.0})
    steps = run_episode(env, 0, wiggle)
    locked = None
    for obs, _, _, _, infos in steps[1:]:
        scene = infos["ego"]["scene"]
        if locked is None and scene.ego.waypoints is not None:
            locked = scene.ego.waypoints
            assert scene.ego.s >= 0.0 and obs["ego"][IDX["committed"]] == 1.0
            assert tuple(infos["ego"]["strategy"][:4]) == locked  # the path it entered with
        elif locked is not None:
            assert scene.ego.waypoints == locked
            assert tuple(infos["ego"]["strategy"][:4]) == locked
    assert locked is not None


def test_tau_counts_from_the_current_decision():
    env = gtp_env.parallel_env(ego={"distance": 10.0, "speed": 4.0}, opponent={"distance": 150.0})
    env.reset(seed=0)
    low, high = agent_bounds(env.cfg, "ego")

    def act(v_c, tau):
        s = env.scene.nominal("ego")
        s[4], s[5] = v_c, tau
        return strategy_to_action(s, low, high)

    opp = strategy_to_action(env.scene.nominal("opponent"), *agent_bounds(env.cfg, "opponent"))
    for _ in range(8):  # stop at the line and keep waiting 2 s from every decision
        env.step({"ego": act(8.0, 2.0), "opponent": opp})
    assert env.scene.ego.v == 0.0
    assert env.scene.ego.s == pytest.approx(-0.5 * env.cfg.ego.vehicle.length, abs=1.0)
    # a wait shorter than the decision interval, from now: it moves off within this decision
    env.step({"ego": act(8.0, 0.2), "opponent": opp})
    assert env.scene.ego.v > 0.0


def test_receding_chunks_equal_rollout_agent():
    """The environment's compiled, cached-path rollout is scene.rollout_agent, step by step,
    exactly, also while it skips fitting curves far from the line (the opponent starts
    60-130 m out, beyond the speed plan's look-ahead)."""
    env = gtp_env.parallel_env(ego={"distance": 15.0, "speed": 9.0})
    obs, infos = env.reset(seed=5)
    rng = np.random.default_rng(1)
    k = env.decision_steps
    while env.agents:
        scene = env.scene
        actions = {a: rng.uniform(-1, 1, 6) for a in AGENTS}
        n_before = env._tracks["ego"].n
        obs, _, _, _, infos = env.step(actions)
        n_new = env._tracks["ego"].n - n_before
        for a in AGENTS:
            ref = rollout_agent(scene, a, np.asarray(infos[a]["strategy"]), n_steps=k)
            got = env._tracks[a]
            for key in ("s", "v", "x", "y", "theta"):
                np.testing.assert_array_equal(
                    got.column(key, n_before, n_before + n_new), getattr(ref, key)[0, 1 : n_new + 1]
                )


# --------------------------------------------------------------------------- lattice


def test_default_lattice():
    env = gtp_env.parallel_env(action_type="discrete")
    for a in AGENTS:
        lat = env.lattice(a)
        assert lat.shape == (36, 6) and env.action_space(a).n == 36
        low, high = agent_bounds(env.cfg, a)
        assert np.all(lat >= low - 1e-12) and np.all(lat <= high + 1e-12)
        assert sorted(set(lat[:, 4])) == [4.0, 7.0, 10.0, 13.0]
        assert sorted(set(lat[:, 5])) == [0.0, 2.0, 4.0]
        assert len({tuple(r) for r in lat[:, :4]}) == 3
        R = env.cfg.road.R
        np.testing.assert_allclose(lat[0, :4], np.add(env.cfg.box(a).nominal, [0, R, 0, R]))
        with pytest.raises(ValueError):
            lat[0, 0] = 1.0  # read-only
    # product order: waypoint set slowest, tau fastest
    lat = env.lattice("ego")
    assert list(lat[:3, 5]) == [0.0, 2.0, 4.0] and list(lat[:12:3, 4]) == [4.0, 7.0, 10.0, 13.0]


def test_default_waypoint_variants_are_feasible():
    cfg = gtp_env.load_scenario("default")
    for route in ("left", "straight"):
        box = cfg.strategy_boxes[route]
        wp = np.vstack([box.nominal, WAYPOINT_VARIANTS[route]])
        assert np.all(wp >= box.low[:4]) and np.all(wp <= box.high[:4])
        paths = build_paths(
            route, wp + [0, cfg.road.R, 0, cfg.road.R], cfg.road.lane_width, cfg.road.R
        )
        assert paths.feasible.all()
        assert np.all(paths.max_abs_kappa <= cfg.ego.vehicle.kappa_max)


def test_lattice_specs():
    cfg = gtp_env.load_scenario("default")
    lat = build_lattice(cfg, "ego", {"waypoints": "nominal", "v_c": [5, 10], "tau": [0]})
    assert lat.shape == (2, 6)
    np.testing.assert_allclose(lat[0, :4], np.array(cfg.box("ego").nominal) + [0, 80, 0, 80])
    spec = {"ego": {"waypoints": [[0.4, 3.8, -5.0, 5.25]], "v_c": [13.0]}, "opponent": None}
    assert build_lattice(cfg, "ego", spec).shape == (3, 6)
    assert build_lattice(cfg, "opponent", spec).shape == (36, 6)
    env = gtp_env.parallel_env(action_type="discrete", lattice=spec)
    assert env.action_space("ego").n == 3 and env.action_space("opponent").n == 36
    for bad, match in [
        ({"v_c": [20.0]}, r"lattice\.v_c\[0\]"),
        ({"tau": []}, r"lattice\.tau"),
        ({"waypoints": [[9.0, 3.8, -5.0, 5.25]]}, r"lattice\.waypoints\[0\]\.x2"),
        ({"waypoints": "wide"}, r"lattice\.waypoints"),
        ({"speed": [1]}, "unknown keys"),
        ({"ego": {"tau": [-1]}}, r"lattice\.ego\.tau\[0\]"),
        ("dense", "mapping"),
    ]:
        with pytest.raises(ValueError, match=match):
            build_lattice(cfg, "ego", bad)


def test_discrete_action_plays_its_lattice_row():
    env = gtp_env.parallel_env(action_type="discrete", mode="one_shot")
    env.reset(seed=0)
    _, _, _, _, infos = env.step({"ego": 17, "opponent": 4})
    np.testing.assert_array_equal(infos["ego"]["strategy"], env.lattice("ego")[17])
    np.testing.assert_array_equal(infos["opponent"]["strategy"], env.lattice("opponent")[4])


# --------------------------------------------------------------------------- agents, single env


def test_nominal_agent_equals_the_scenario_nominal_policy():
    from agents import NominalAgent
    from gtp_env.registry import make_agent

    assert isinstance(make_agent("nominal"), NominalAgent)
    env = gtp_env.parallel_env()
    obs, infos = env.reset(seed=0)
    agent, ref = NominalAgent(), ScenarioNominalPolicy()
    agent.reset(seed=0)
    while env.agents:
        acts = {}
        for a in env.agents:
            act = agent.act(obs[a], infos[a])
            assert act.dtype == np.float32 and act.shape == (6,) and np.all(np.abs(act) <= 1)
            np.testing.assert_array_equal(act, ref.act(obs[a], infos[a]))
            np.testing.assert_allclose(
                gtp_env.model.strategy.action_to_strategy(act, *agent_bounds(env.cfg, a)),
                infos[a]["scene"].nominal(a),
                atol=1e-5,
            )
            acts[a] = act
        obs, _, _, _, infos = env.step(acts)
    with pytest.raises(ValueError, match="info"):
        agent.act(obs["ego"], {})


@pytest.mark.parametrize("opponent", ["nominal", "registry", "object"])
def test_single_env_opponents_agree(opponent):
    from agents import NominalAgent

    if opponent == "registry":
        from gtp_env.registry import register_agent

        register_agent("nominal_copy_for_test", NominalAgent)
        spec = "nominal_copy_for_test"
    else:
        spec = NominalAgent() if opponent == "object" else "nominal"
    env = gymnasium.make("gtp_env/UnprotectedLeftTurn-v0", opponent=spec)
    ref = gtp_env.parallel_env()
    obs, info = env.reset(seed=3)
    pobs, pinfos = ref.reset(seed=3)
    np.testing.assert_array_equal(obs, pobs["ego"])
    rng = np.random.default_rng(0)
    done = False
    while not done:
        a = rng.uniform(-1, 1, 6).astype(np.float32)
        opp = ScenarioNominalPolicy().act(pobs["opponent"], pinfos["opponent"])
        obs, r, term, trunc, info = env.step(a)
        pobs, prew, pterm, ptrunc, pinfos = ref.step({"ego": a, "opponent": opp})
        np.testing.assert_array_equal(obs, pobs["ego"])
        assert r == prew["ego"] and info["opponent_reward"] == prew["opponent"]
        assert term == pterm["ego"] and trunc == ptrunc["ego"]
        assert info["agent"] == "ego"
        done = term or trunc
    env.close()


def test_single_env_rejects_bad_opponents():
    with pytest.raises(ValueError, match="opponent"):
        gtp_env.UnprotectedLeftTurnEnv(opponent=42)
    with pytest.raises(ValueError, match="unknown agent"):
        gtp_env.UnprotectedLeftTurnEnv(opponent="no-such-agent")


def test_single_env_discrete_and_lattice_access():
    env = gymnasium.make("gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0")
    assert env.action_space == gymnasium.spaces.Discrete(36)
    assert env.unwrapped.lattice().shape == (36, 6)
    env.reset(seed=0)
    obs, r, term, trunc, info = env.step(0)
    assert term and not trunc and info["strategy"] == env.unwrapped.lattice()[0].tolist()


def test_single_env_seeds_its_generator():
    env = gymnasium.make("gtp_env/UnprotectedLeftTurn-v0")
    o1, _ = env.reset(seed=11)
    o2, _ = env.reset(seed=11)
    np.testing.assert_array_equal(o1, o2)
    assert env.unwrapped.np_random is env.unwrapped.par.np_random


# --------------------------------------------------------------------------- pickling, processes


def _episode_signature(env, seed):
    steps = run_episode(env, seed, rng=np.random.default_rng(seed))
    return [(s[0], s[1]) for s in steps]


@pytest.mark.parametrize("mode", MODES)
def test_pickle_round_trip(mode):
    env = gtp_env.parallel_env(mode=mode, action_type="discrete")
    clone = pickle.loads(pickle.dumps(env))
    assert data_equivalence(_episode_signature(env, 1), _episode_signature(clone, 1), exact=True)
    # mid-episode: both continue identically
    env.reset(seed=2)
    if mode == "receding":
        env.step({"ego": 3, "opponent": 7})
    clone = pickle.loads(pickle.dumps(env))
    assert clone.scene == env.scene
    while env.agents:
        a = {"ego": 30, "opponent": 1}
        assert data_equivalence(env.step(a), clone.step(a), exact=True)
    genv = gymnasium.make("gtp_env/UnprotectedLeftTurn-v0")
    genv.reset(seed=0)
    gclone = pickle.loads(pickle.dumps(genv))
    a = np.zeros(6, dtype=np.float32)
    assert data_equivalence(genv.step(a), gclone.step(a), exact=True)


def _make_in_child(env_id: str, seed: int) -> list:
    import gymnasium as gym

    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    env.action_space.seed(seed)
    done = False
    while not done:
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        out.append((obs, r))
        done = term or trunc
    return out


@pytest.mark.parametrize("env_id", ["gtp_env:gtp_env/UnprotectedLeftTurn-v0"])
def test_gymnasium_make_in_a_spawned_process(env_id):
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        child = pool.apply(_make_in_child, (env_id, 4))
    assert data_equivalence(child, _make_in_child(env_id, 4), exact=True)


def test_gymnasium_make_in_a_fresh_interpreter():
    code = (
        "import gymnasium, sys\n"
        "assert 'gtp_env' not in sys.modules\n"
        "env = gymnasium.make('gtp_env:gtp_env/UnprotectedLeftTurn-v0')\n"
        "obs, info = env.reset(seed=0)\n"
        "print(obs.shape, env.action_space)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "(16,)" in res.stdout


# --------------------------------------------------------------------------- rendering


def test_render_contract_with_a_fake_renderer(monkeypatch):
    """The arguments handed to gtp_env.render.frame.render_frame follow the agreed signature."""
    calls = []

    def fake_render_frame(cfg, vehicles, gtc, time, size=(600, 600)):
        calls.append((cfg, vehicles, gtc, time, size))
        return np.zeros((size[1], size[0], 3), dtype=np.uint8)

    monkeypatch.setitem(
        sys.modules, "gtp_env.render.frame", types.SimpleNamespace(render_frame=fake_render_frame)
    )
    env = gtp_env.parallel_env(render_mode="rgb_array", render_size=(320, 240))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 320, 3)
    cfg, vehicles, gtc, time, size = calls[-1]
    assert cfg is env.cfg and size == (320, 240) and time == 0.0 and gtc > 0
    for a in AGENTS:
        v = vehicles[a]
        assert set(v) == {"x", "y", "theta", "v", "path", "trail"}
        assert v["path"] is None and v["trail"].shape == (1, 2)
    env.step({a: np.zeros(6) for a in AGENTS})
    env.render()
    _, vehicles, _, time, _ = calls[-1]
    assert time == pytest.approx(0.5)
    for a in AGENTS:
        assert vehicles[a]["trail"].shape == (11, 2) and vehicles[a]["path"].shape[1] == 2
        np.testing.assert_allclose(vehicles[a]["trail"][-1], [vehicles[a]["x"], vehicles[a]["y"]])
        np.testing.assert_allclose(vehicles[a]["path"][0], vehicles[a]["trail"][-1], atol=1e-9)


def test_render_without_mode_warns_and_returns_none():
    env = gtp_env.parallel_env()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render"):
        assert env.render() is None


def test_rgb_array_frames():
    pytest.importorskip("gtp_env.render.frame")
    for mode in MODES:
        env = gtp_env.parallel_env(mode=mode, render_mode="rgb_array")
        env.reset(seed=0)
        frames = [env.render()]
        while env.agents:
            env.step({a: np.zeros(6) for a in env.agents})
            frames.append(env.render())
        for f in frames:
            assert f.shape == (600, 600, 3) and f.dtype == np.uint8
        assert not np.array_equal(frames[0], frames[-1])
        env.close()
    genv = gymnasium.make("gtp_env/UnprotectedLeftTurn-v0", render_mode="rgb_array")
    genv.reset(seed=0)
    assert genv.render().shape == (600, 600, 3)


def test_human_mode_headless(monkeypatch):
    pytest.importorskip("gtp_env.render.frame")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = gtp_env.parallel_env(mode="one_shot", render_mode="human")
    env.reset(seed=0)
    assert env.render() is None
    env.step({a: np.zeros(6) for a in AGENTS})
    clone = pickle.loads(pickle.dumps(env))  # a pickled window is a closed window
    assert clone._window is None
    env.close()
    env.close()


def test_no_warnings_in_a_plain_episode():
    env = gtp_env.parallel_env(reward="dense")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run_episode(env, 0)


def test_time_grid_overrides_and_a_partial_last_decision():
    """An episode duration that is not a multiple of the decision interval ends with a
    shorter step."""
    env = gtp_env.parallel_env(time={"episode_duration": 6.25, "decision_interval": 0.5})
    stop = np.array([0, 0, 0, 0, -1, -1], dtype=np.float32)
    steps = run_episode(env, 0, policy=lambda o, i, e: dict.fromkeys(e.agents, stop))
    assert len(steps) - 1 == 13 and all(steps[-1][3].values())
    assert env.scene.time == pytest.approx(6.25)
    assert env.trajectories()["ego"].t.shape == (126,)
    env = gtp_env.parallel_env(time={"dt": 0.1, "decision_interval": 1.0})
    assert env.decision_steps == 10 and env.metadata["render_fps"] == 1.0
    assert len(run_episode(env, 0, policy=lambda o, i, e: dict.fromkeys(e.agents, stop))) - 1 == 30


def test_class_metadata_is_never_written():
    before = dict(gtp_env.UnprotectedLeftTurnParallelEnv.metadata)
    gbefore = dict(gtp_env.UnprotectedLeftTurnEnv.metadata)
    env = gtp_env.parallel_env(time={"decision_interval": 0.25})
    genv = gtp_env.UnprotectedLeftTurnEnv(time={"decision_interval": 0.25})
    assert env.metadata["render_fps"] == 4.0 and genv.metadata["render_fps"] == 4.0
    assert gtp_env.UnprotectedLeftTurnParallelEnv.metadata == before
    assert gtp_env.UnprotectedLeftTurnEnv.metadata == gbefore


def test_reset_options_scene_is_validated():
    env = gtp_env.parallel_env()
    env.reset(seed=0)
    scene = env.scene
    with pytest.raises(ValueError, match="Scene"):
        env.reset(options={"scene": "here"})
    other = gtp_env.parallel_env(scenario="case2")
    other.reset(seed=0)
    with pytest.raises(ValueError, match="another scenario"):
        env.reset(options={"scene": other.scene})
    past = Scene(config=env.cfg, ego=VehicleState(s=3.0, v=5.0), opponent=scene.opponent)
    with pytest.raises(ValueError, match="committed"):
        env.reset(options={"scene": past})
    obs, infos = env.reset(options={"scene": scene})
    assert infos["ego"]["scene"] == scene


def test_reset_options_must_be_a_dict():
    env = gtp_env.parallel_env()
    with pytest.raises(ValueError, match=r"options must be a dict .* got \[1\]"):
        env.reset(seed=0, options=[1])


def test_starting_states_are_drawn_from_the_scenario_ranges():
    cfg = gtp_env.load_scenario("default")
    env = gtp_env.parallel_env()
    drawn = {a: [] for a in AGENTS}
    for seed in range(300):
        env.reset(seed=seed)
        for a in AGENTS:
            st = env.scene.vehicle(a)
            drawn[a].append((-st.s, st.v))
    for a in AGENTS:
        d, v = np.array(drawn[a]).T
        p = cfg.player(a)
        assert p.distance.low <= d.min() and d.max() <= p.distance.high
        assert p.speed.low <= v.min() and v.max() <= p.speed.high
        # uniform over the whole range: both ends come within 3% of its width
        for x, r in ((d, p.distance), (v, p.speed)):
            tol = 0.03 * (r.high - r.low)
            assert x.min() - r.low < tol and r.high - x.max() < tol


def test_reset_from_a_scene_restarts_the_clock():
    env = gtp_env.parallel_env()
    env.reset(seed=0)
    late = dataclasses.replace(env.scene, time=3.0)
    obs, _ = env.reset(options={"scene": late})
    assert env.scene.time == 0.0 and obs["ego"][15] == 0.0
    steps = 0
    while env.agents:
        _, _, term, trunc, _ = env.step({a: np.zeros(6, np.float32) for a in AGENTS})
        steps += 1
        if term["ego"]:
            break
    # the whole episode again (30 s = 60 decisions), unless both went through earlier
    assert trunc["ego"] == (steps == 60) and steps <= 60


def test_payoff_terms_are_the_last_steps_of_each_agent():
    import gtp_env

    par = gtp_env.parallel_env(mode="one_shot")
    assert par.payoff_terms("ego") is None  # before any payoff
    obs, infos = par.reset(seed=4)
    nominal = {a: par.action_space(a).sample() * 0 for a in par.agents}
    _, _, _, _, infos = par.step(nominal)
    for agent in ("ego", "opponent"):
        assert par.payoff_terms(agent)["Q"] == infos[agent]["payoff_terms"]["Q"]
    with pytest.raises(ValueError, match="unknown agent 'x'"):
        par.payoff_terms("x")
