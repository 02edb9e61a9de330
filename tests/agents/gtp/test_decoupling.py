"""The game come apart: a player through the conflict zone whose payoff no other strategy
changes (agents.gtp.decoupling), and the solves of that player alone."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import gtp_env  # noqa: F401 (registers the envs)
from agents import GTPAgent, equilibrium_gap, solve
from agents.gtp.decoupling import ZoneRegion, independent_of_other, longest_polyline, reach
from gtp_env.config import load_scenario
from gtp_env.model.payoff import payoff_matrix
from gtp_env.model.scene import Scene, VehicleState, rollout_agent
from gtp_env.model.strategy import TAU, WAYPOINTS, agent_bounds

CFG = load_scenario("default")
NOMINAL = {a: tuple(float(v) for v in Scene(CFG, VehicleState(-50.0, 10.0), VehicleState(-50.0, 10.0)).nominal(a)[WAYPOINTS]) for a in ("ego", "opponent")}  # fmt: skip


def _scene(opp_s: float, ego_s: float = -3.0, ego_v: float = 2.0) -> Scene:
    """The opponent on its nominal path at arc length ``opp_s`` [m] (committed), the ego
    ``-ego_s`` m before its line at ``ego_v`` m/s, its waypoints free."""
    return Scene(
        CFG,
        VehicleState(ego_s, ego_v),
        VehicleState(opp_s, 11.0, waypoints=NOMINAL["opponent"]),
        time=6.0,
    )


def _depends(scene: Scene, agent: str, n: int = 48, seed: int = 0) -> bool:
    """Whether ``agent``'s Q differs between random strategies of the other (n x n, a third
    without a wait), exactly."""
    rng = np.random.default_rng(seed)
    cfg = scene.config
    strategies = {}
    for a in ("ego", "opponent"):
        low, high = agent_bounds(cfg, a)
        s = rng.uniform(low, high, (n, 6))
        s[::3, TAU] = 0.0
        strategies[a] = s
    pay = payoff_matrix(
        rollout_agent(scene, "ego", strategies["ego"]),
        rollout_agent(scene, "opponent", strategies["opponent"]),
        cfg,
    )
    if agent == "opponent":
        return bool(np.any(pay.opponent.Q != pay.opponent.Q[:1, :]))
    return bool(np.any(pay.ego.Q != pay.ego.Q[:, :1]))


def test_a_player_far_down_its_exit_no_longer_depends_on_the_other():
    """The opponent 40 m down its exit, the ego waiting at its line with free waypoints:
    the test says apart, and no ego strategy changes any opponent payoff."""
    scene = _scene(opp_s=40.0)
    assert independent_of_other(scene, "opponent")
    assert not _depends(scene, "opponent")
    assert not independent_of_other(scene, "ego")  # the ego is not through


def test_a_player_in_or_just_out_of_the_box_is_not_apart():
    """In its curve, or out of the box but within reach of a curve of the ego's, the
    opponent is not apart; a player with free waypoints never is."""
    for opp_s in (3.0, 9.0, 12.0):
        assert not independent_of_other(_scene(opp_s), "opponent"), opp_s
    free = Scene(CFG, VehicleState(-3.0, 2.0), VehicleState(-30.0, 11.0))
    assert not independent_of_other(free, "opponent")
    with pytest.raises(ValueError, match="agent must be"):
        independent_of_other(free, "pedestrian")


def test_a_real_dependence_is_never_called_apart():
    """Where the ego's strategies do change the opponent's payoff (the opponent just out of
    the box, the ego able to reach it), the test must say not apart."""
    found = 0
    for opp_s in np.arange(6.0, 30.0, 1.0):
        scene = _scene(float(opp_s), ego_s=-1.0, ego_v=8.0)
        if _depends(scene, "opponent", n=32):
            found += 1
            assert not independent_of_other(scene, "opponent"), opp_s
    assert found  # the sweep does cover dependent states


def test_the_reach_of_free_waypoints_bounds_every_sampled_curve():
    """Every box vertex of the ego's rollouts of random strategies lies in a polygon of
    :func:`reach` or within its curve bound (|p - p1| + dist(p, P3) <= length + r)."""
    scene = Scene(CFG, VehicleState(-2.0, 6.0), VehicleState(-60.0, 11.0))
    polygons, curves = reach(scene, "ego")
    ((p1, p3_box, length),) = curves
    assert length == pytest.approx(3.0 * longest_polyline(CFG, "ego"))
    rng = np.random.default_rng(4)
    low, high = agent_bounds(CFG, "ego")
    tr = rollout_agent(scene, "ego", rng.uniform(low, high, (256, 6)))
    pts = np.stack([tr.xc.ravel(), tr.yc.ravel()], axis=1)
    lo, hi = p3_box.min(axis=0), p3_box.max(axis=0)
    to_box = np.linalg.norm(np.maximum(np.maximum(lo - pts, pts - hi), 0.0), axis=1)
    in_curve = np.linalg.norm(pts - p1, axis=1) + to_box <= length + 1e-9

    def inside(poly: np.ndarray, p: np.ndarray) -> np.ndarray:
        edges = np.roll(poly, -1, axis=0) - poly
        rel = p[:, None, :] - poly[None, :, :]
        return np.all(
            edges[None, :, 0] * rel[:, :, 1] - edges[None, :, 1] * rel[:, :, 0] >= -1e-9, axis=1
        )

    in_poly = np.zeros(len(pts), dtype=bool)
    for poly in polygons:
        in_poly |= inside(poly, pts)
    assert np.all(in_poly | in_curve)


def test_the_half_strip_distance():
    region = ZoneRegion(0.0, 0.0, 0.0, rear=2.0, half_width=1.0)  # heading +x
    assert region.point_distance(np.array([5.0, 0.5])) == 0.0
    assert region.point_distance(np.array([-5.0, 0.0])) == pytest.approx(3.0)
    assert region.point_distance(np.array([-5.0, 5.0])) == pytest.approx(5.0)


def _play_until_apart(seed: int = 0):
    """A random ego against the gtp opponent until the opponent solves alone: the scene,
    its warm start and that solve."""
    env = gymnasium.make("gtp_env/UnprotectedLeftTurn-v0", opponent="gtp")
    opponent = env.unwrapped.opponent
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    episode = 0
    for _ in range(400):
        before = opponent.last_equilibrium
        _, _, term, trunc, info = env.step(rng.uniform(-1, 1, 6).astype(np.float32))
        if term or trunc:
            episode += 1
            env.reset(seed=seed + episode)
            continue
        eq = opponent.last_equilibrium
        if eq.info.get("alone") == "opponent" and before is not None:
            return eq.scene, before, eq
    raise AssertionError("the opponent never solved alone in 400 steps")


def test_the_opponent_alone_plays_a_certified_best_response():
    """In play, once apart, the gtp opponent solves alone: the ego's gap is NaN, J is the
    opponent's, and its answer is a best response by the independent certificate."""
    scene, warm, eq = _play_until_apart()
    assert eq.info["apart"] == ["opponent"]
    assert np.isnan(eq.gaps["ego"]) and eq.J == eq.gaps["opponent"] <= 2e-4
    assert equilibrium_gap(scene, eq.ego, eq.opponent).gaps["opponent"] <= 1e-3
    with pytest.raises(ValueError, match="player must be"):
        solve(scene, warm_start=warm, player="both")
    with pytest.raises(ValueError, match="apart must be"):
        solve(scene, warm_start=warm, player="opponent", apart="yes")


def test_both_agents_agree_on_the_answer_of_the_player_apart():
    """The ego's agent, which solves both players, finds the opponent's answer of the
    opponent's own solve alone, to the last bit, and an equilibrium of both (certified);
    without ``apart`` the solve is the one of both players checked in turn."""
    scene, warm, alone = _play_until_apart(seed=1)
    cfg = GTPAgent().config
    both = solve(scene, cfg, warm_start=warm, player="ego")
    assert "alone" not in both.info and both.info["apart"] == ["opponent"]
    np.testing.assert_array_equal(both.opponent, alone.opponent)
    assert np.isfinite(both.gaps["ego"]) and both.J <= 4e-4
    assert equilibrium_gap(scene, both.ego, both.opponent).J <= 1e-3
    again = solve(scene, cfg, warm_start=warm, player="opponent")
    np.testing.assert_array_equal(again.opponent, alone.opponent)  # deterministic
    off = solve(scene, cfg, warm_start=warm, player="opponent", apart=False)
    assert "apart" not in off.info and np.isfinite(off.gaps["ego"])


def _advance(scene: Scene, strategies: dict[str, np.ndarray], k: int) -> Scene:
    """The scene after both play their strategies for ``k`` steps (committed once in the
    curve, as the env executes)."""
    states = {}
    for agent, s in strategies.items():
        tr = rollout_agent(scene, agent, s[None], n_steps=k)
        wp = tuple(float(v) for v in s[WAYPOINTS]) if tr.s[0, -1] >= 0 else None
        wp = scene.vehicle(agent).waypoints or wp
        states[agent] = VehicleState(s=float(tr.s[0, -1]), v=float(tr.v[0, -1]), waypoints=wp)
    return Scene(config=scene.config, time=scene.time + k * scene.config.time.dt, **states)


@pytest.mark.parametrize(
    "overrides",
    [
        {"ego": {"route": "straight"}, "opponent": {"route": "left"}},
        {"ego": {"route": "right"}, "opponent": {"approach": "east"}},
    ],
    ids=["straight-vs-left", "right-vs-east"],
)
def test_other_routes_and_approaches_are_never_called_apart_wrongly(overrides):
    """On other routes and approaches (one car fast, the other waiting at its line, 300
    states after 1-11.5 s), every state called apart is apart by the exact probe."""
    from gtp_env.model.scene import initial_scene

    cfg = load_scenario("default", **overrides)
    rng = np.random.default_rng(0)
    apart = 0
    for _ in range(300):
        scene = initial_scene(cfg, int(rng.integers(1 << 30)))
        fast = "ego" if rng.random() < 0.5 else "opponent"
        strategies = {}
        for agent in ("ego", "opponent"):
            low, high = agent_bounds(cfg, agent)
            s = rng.uniform(low, high)
            s[TAU] = 0.0 if agent == fast else rng.uniform(3.0, high[TAU])
            if agent == fast:
                s[4] = high[4] * rng.uniform(0.7, 1.0)  # v_c
            strategies[agent] = s
        state = _advance(scene, strategies, int(rng.integers(20, 230)))
        for agent in ("ego", "opponent"):
            if independent_of_other(state, agent):
                apart += 1
                assert not _depends(state, agent, n=20, seed=apart), (agent, state)
    assert apart  # the sweep reaches states apart
