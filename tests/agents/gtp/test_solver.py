"""The GTP-UDrive solver: the paper's scenarios, certified equilibria, determinism, budgets."""

from __future__ import annotations

import numpy as np
import pytest

from agents import GTPAgent, equilibrium_gap, solve
from agents.gtp.lattice_game import bimatrix, mixed_equilibria, pure_equilibria
from agents.gtp.solver import SolverConfig
from gtp_env.config import load_scenario
from gtp_env.envs.lattice import build_lattice
from gtp_env.model.metrics import episode_summary
from gtp_env.model.scene import Scene, VehicleState, evaluate, initial_scene
from gtp_env.model.strategy import TAU, V_C, WAYPOINTS


def _played(name: str):
    cfg = load_scenario(name)
    scene = initial_scene(cfg, 0)
    eq = solve(scene)
    pay, ego, opp = evaluate(scene, eq.ego, eq.opponent)
    return scene, eq, episode_summary(ego, opp, pay, cfg)


@pytest.fixture(scope="module")
def case1():
    return _played("case1")


@pytest.fixture(scope="module")
def case2():
    return _played("case2")


def test_nominal_strategies_collide():
    scene = initial_scene(load_scenario("nominal"), 0)
    pay, ego, opp = evaluate(scene, scene.nominal("ego"), scene.nominal("opponent"))
    summary = episode_summary(ego, opp, pay, scene.config)
    assert summary["collision"] and summary["t_collision"] is not None


def test_case1_both_cross_without_stopping_or_collision(case1):
    scene, eq, s = case1
    assert not s["collision"]
    assert s["stops"] == {"ego": [], "opponent": []}
    assert s["conflict_zone"]["ego"] and s["conflict_zone"]["opponent"]  # both cross
    moved = np.abs(eq.ego[WAYPOINTS] - scene.nominal("ego")[WAYPOINTS]).max()
    assert moved > 0.05, "the ego's waypoints are adjusted from the nominal ones"


def test_case2_ego_yields_at_the_line(case2):
    _, eq, s = case2
    assert not s["collision"]
    (t1, t2), *_ = s["stops"]["ego"]
    assert t2 - t1 >= 1.0  # a real stop (paper: 2.85 s to 5.76 s)
    ego_zone, opp_zone = s["conflict_zone"]["ego"], s["conflict_zone"]["opponent"]
    assert opp_zone[0] < ego_zone[0], "the opponent reaches the conflict zone first"
    assert ego_zone[0] >= opp_zone[1], "the ego enters only after the opponent has cleared"
    assert s["stops"]["opponent"] == []


@pytest.mark.parametrize("which", ["case1", "case2"])
def test_paper_equilibria_are_certified(which, case1, case2):
    scene, eq, _ = case1 if which == "case1" else case2
    assert eq.J <= 1e-3
    cert = equilibrium_gap(scene, eq.ego, eq.opponent, budget=1024)
    assert cert.J <= 1e-3, cert.gaps


def test_certificate_sees_a_non_equilibrium():
    """The nominal pair is no equilibrium: both gain a lot by deviating."""
    scene = initial_scene(load_scenario("nominal"), 0)
    cert = equilibrium_gap(scene, scene.nominal("ego"), scene.nominal("opponent"), budget=256)
    assert cert.gaps["ego"] > 100 and cert.gaps["opponent"] > 100


def test_deterministic_and_seed_independent():
    scene = initial_scene(load_scenario("default"), 3)
    a, b, c = solve(scene, seed=0), solve(scene, seed=0), solve(scene, seed=99)
    np.testing.assert_array_equal(a.ego, b.ego)
    np.testing.assert_array_equal(a.opponent, b.opponent)
    # two agents with different seeds pick the same equilibrium (who yields to whom)
    np.testing.assert_array_equal(a.ego, c.ego)
    assert a.label == c.label


def test_reference_mode_is_seeded():
    scene = initial_scene(load_scenario("case2"), 0)
    kw = dict(mode="reference", swarm=4, iters=2, inner_swarm=4, inner_iters=2)
    a, b = solve(scene, seed=1, **kw), solve(scene, seed=1, **kw)
    np.testing.assert_array_equal(a.ego, b.ego)
    assert np.isfinite(a.J) and a.mode == "reference"


class _Ticks:
    """A fake ``time.perf_counter``: 0 s at its first reading, one second more at each next."""

    def __init__(self) -> None:
        self.readings = 0

    def __call__(self) -> float:
        self.readings += 1
        return float(self.readings - 1)


@pytest.mark.parametrize(
    ("mode", "kw"),
    [("fast", {}), ("reference", dict(swarm=4, iters=2, inner_swarm=4, inner_iters=2))],
)
def test_time_budget_is_respected(monkeypatch, mode, kw):
    """On a clock that moves one second per reading, a budget of 5 s runs out at the
    solver's fifth deadline check: the solve stops early (fewer evaluations than the full
    solve), says so, and still answers a finite strategy inside each player's box. A budget
    that never runs out changes nothing."""
    from agents.gtp import solver as gtp_solver
    from gtp_env.model.strategy import agent_bounds

    scene = initial_scene(load_scenario("default"), 5)
    full = solve(scene, mode=mode, **kw)
    assert not full.info["budget_hit"]
    monkeypatch.setattr(gtp_solver.time, "perf_counter", _Ticks())
    eq = solve(scene, mode=mode, budget_ms=5_000.0, **kw)
    assert eq.info["budget_hit"]
    assert eq.evaluations < full.evaluations
    for agent in ("ego", "opponent"):
        low, high = agent_bounds(scene.config, agent)
        s = eq.strategy(agent)
        assert np.all(np.isfinite(s)) and np.all((low <= s) & (s <= high)), (agent, s)
    roomy = solve(scene, mode=mode, budget_ms=1e9, **kw)  # 10^6 checks: never runs out
    assert not roomy.info["budget_hit"]
    np.testing.assert_array_equal(roomy.ego, full.ego)
    np.testing.assert_array_equal(roomy.opponent, full.opponent)


@pytest.mark.parametrize(
    ("ego", "opp"),
    [
        (VehicleState(s=3.0, v=0.0, waypoints=(0.4, 83.8, -5.0, 85.25)), VehicleState(-30.0, 13.0)),
        (
            VehicleState(s=-2.45, v=0.0),
            VehicleState(s=1.0, v=8.0, waypoints=(1.75, 83.5, 1.75, 87.0)),
        ),
        (VehicleState(s=40.0, v=10.0, waypoints=(0.4, 83.8, -5.0, 85.25)), VehicleState(-5.0, 0.0)),
        (
            VehicleState(s=-150.0, v=13.0),
            VehicleState(s=60.0, v=13.0, waypoints=(1.75, 83.5, 1.75, 87.0)),
        ),
    ],
)
def test_no_nan_for_odd_scenes(ego, opp):
    """Vehicles in the intersection, stopped, or past it: a finite answer, never NaN."""
    scene = Scene(config=load_scenario("default"), ego=ego, opponent=opp, time=2.0)
    eq = solve(scene, budget_ms=400)
    assert np.all(np.isfinite(eq.ego)) and np.all(np.isfinite(eq.opponent))
    assert np.isfinite(eq.J) and all(np.isfinite(v) for v in eq.Q.values())
    if ego.waypoints is not None:
        np.testing.assert_allclose(eq.ego[WAYPOINTS], ego.waypoints)  # committed waypoints kept


@pytest.mark.parametrize("seed", range(6))
def test_lattice_solver_lands_on_a_pure_equilibrium(seed):
    """Restricted to the discrete lattice, the solver returns a pure equilibrium of the exactly
    enumerated bimatrix game whenever one exists."""
    cfg = load_scenario("default")
    scene = initial_scene(cfg, seed)
    lat = {a: build_lattice(cfg, a) for a in ("ego", "opponent")}
    A, B = bimatrix(scene, lat["ego"], lat["opponent"])
    pure = pure_equilibria(A, B)
    eq = solve(scene, lattice=lat)
    i = int(np.argmin(np.abs(lat["ego"] - eq.ego).sum(axis=1)))
    j = int(np.argmin(np.abs(lat["opponent"] - eq.opponent).sum(axis=1)))
    if pure:
        assert (i, j) in pure and eq.J <= 1e-12
    else:
        assert eq.J > 0
        assert mixed_equilibria(A, B, limit=1)  # Nash: a mixed one exists


def test_pure_equilibria_enumeration_matches_nashpy_on_a_small_game():
    A = np.array([[1.0, 3.0], [0.0, 2.0]])  # costs: row 1 dominates
    B = np.array([[1.0, 0.0], [2.0, 1.0]])  # column 1 dominates
    assert pure_equilibria(A, B) == [(1, 1)]
    (x, y), *_ = mixed_equilibria(A, B)
    np.testing.assert_allclose(x, [0, 1])
    np.testing.assert_allclose(y, [0, 1])


def test_gtp_agent_plays_its_part_and_warm_starts():
    """Receding horizon: each agent plays its own part of the equilibrium it solved (both
    solve the same game, so they agree on it); from the second decision on it re-solves
    warm-started from its previous equilibrium, and each warm-started answer is certified
    an equilibrium of the scene it was solved from, not the previous plan left as it was."""
    import gtp_env
    from gtp_env.model.strategy import action_to_strategy, agent_bounds

    env = gtp_env.parallel_env("case2", mode="receding")
    obs, infos = env.reset(seed=0)
    agents = {a: GTPAgent() for a in env.possible_agents}
    for a in agents.values():
        a.reset(seed=0)
    for decision in range(4):
        scene = infos["ego"]["scene"]
        assert scene.time == pytest.approx(0.5 * decision)
        actions = {a: agents[a].act(obs[a], infos[a]) for a in env.agents}
        eqs = {a: agents[a].last_equilibrium for a in env.agents}
        for a in env.agents:
            assert env.action_space(a).contains(actions[a])
            low, high = agent_bounds(scene.config, a)
            played = action_to_strategy(actions[a].astype(float), low, high)
            np.testing.assert_allclose(played, eqs[a].strategy(a), atol=1e-4)
            if decision == 0:  # nothing to start from: a cold solve
                assert not {"warm", "warm_fallback"} & set(eqs[a].info), eqs[a].info
            else:  # warm-started, and the warm refinement's answer kept (no cold fallback)
                assert eqs[a].info.get("warm") is True, (decision, a, eqs[a].info)
        eq = eqs["ego"]
        np.testing.assert_array_equal(eqs["opponent"].ego, eq.ego)
        np.testing.assert_array_equal(eqs["opponent"].opponent, eq.opponent)
        if decision > 0:
            cert = equilibrium_gap(scene, eq.ego, eq.opponent)
            assert cert.J <= 1e-3, (decision, cert.gaps)
        obs, _, _, _, infos = env.step(actions)


@pytest.mark.parametrize("seed", [0, 1])
def test_gtp_agent_on_a_lattice_plays_the_nearest_row(seed):
    """``GTPAgent(lattice=...)`` returns the index of the lattice row nearest to its
    equilibrium strategy, distances in normalized action units (each field over its box):
    on the environment's own lattice, and on rows where the nearest in strategy units
    (metres, m/s, s) is another."""
    import gtp_env
    from gtp_env.model.strategy import agent_bounds

    env = gtp_env.parallel_env(action_type="discrete", mode="one_shot")
    obs, infos = env.reset(seed=seed)

    def nearest(rows, s, low, high):
        return int(np.argmin(np.sum(((rows - s) / (high - low)) ** 2, axis=1)))

    for a in env.agents:
        low, high = agent_bounds(infos[a]["scene"].config, a)
        lat = env.lattice(a)
        agent = GTPAgent(lattice=lat)
        k = agent.act(obs[a], infos[a])
        assert isinstance(k, int) and env.action_space(a).contains(k)
        assert k == nearest(lat, agent.last_equilibrium.strategy(a), low, high)
    # rows 1 and 2 each move one field of the equilibrium strategy: the wait by 1 s (1/6
    # of its box), the cruise speed by 1.5 m/s (1.5/13): 2 is nearer in action units, 1 in
    # strategy units
    low, high = agent_bounds(infos["ego"]["scene"].config, "ego")
    solver = GTPAgent()
    solver.act(obs["ego"], infos["ego"])
    s = solver.last_equilibrium.ego
    wait, slower = s.copy(), s.copy()
    wait[TAU] += 1.0 if s[TAU] + 1.0 <= high[TAU] else -1.0
    slower[V_C] += -1.5 if s[V_C] - 1.5 >= low[V_C] else 1.5
    rows = np.stack([low, wait, slower])
    assert nearest(rows, s, low, high) == 2
    assert int(np.argmin(np.linalg.norm(rows - s, axis=1))) == 1
    agent = GTPAgent(lattice=rows)
    assert agent.act(obs["ego"], infos["ego"]) == 2
    np.testing.assert_array_equal(agent.last_equilibrium.ego, s)


def test_bad_solver_settings_raise():
    with pytest.raises(ValueError, match="mode must be"):
        solve(initial_scene(load_scenario("default"), 0), mode="exact")
    with pytest.raises(ValueError, match="budget_ms must be positive"):
        solve(initial_scene(load_scenario("default"), 0), budget_ms=-5)
    for field, value in (("search_starts", 4), ("later_starts", 0)):
        with pytest.raises(ValueError, match=f"{field} must be 1, 2 or 3, got {value}"):
            SolverConfig(**{field: value})
    with pytest.raises(ValueError, match=r"race_step must be in \[0, search_step = 1.0\], got 2"):
        SolverConfig(race_step=2.0)
    with pytest.raises(ValueError, match=r"later_step must be in \(0, search_step = 1.0\]"):
        SolverConfig(later_step=0.0)
    with pytest.raises(ValueError, match="search_min_step must be in"):
        SolverConfig(search_min_step=0.0)


def _committed_scene():
    """A scene in which both vehicles are in their curves, their waypoints committed."""
    import dataclasses

    from gtp_env.model.scene import VehicleState

    scene = initial_scene(load_scenario("default"), 3)
    states = {
        a: VehicleState(s=3.0, v=5.0, waypoints=tuple(scene.nominal(a)[:4].tolist()))
        for a in ("ego", "opponent")
    }
    return dataclasses.replace(scene, **states)


@pytest.mark.parametrize("agent", ["ego", "opponent"])
@pytest.mark.parametrize("committed", [False, True], ids=["free", "committed"])
def test_memoized_payoffs_equal_fresh_evaluations(agent, committed):
    """The solver's payoff memo returns what a fresh evaluation returns, for either
    player, free or committed waypoints, repeated strategies, duplicates inside one
    batch, and another trajectory of the other player."""
    from agents.gtp.game import OTHER, Game
    from gtp_env.model.strategy import action_to_strategy, agent_bounds

    cfg = load_scenario("default")
    scene = _committed_scene() if committed else initial_scene(cfg, 3)
    rng = np.random.default_rng(0)
    low, high = agent_bounds(cfg, agent)
    batch = action_to_strategy(rng.uniform(-1, 1, (12, 6)), low, high)
    batch = np.concatenate([batch, batch[:4]])  # duplicates inside the batch
    game = Game(scene, None)
    other = OTHER[agent]
    waiting = scene.nominal(other)
    waiting[TAU] = 2.0
    waiting[V_C] *= 0.5  # another trajectory in the curve too
    others = [scene.nominal(other), waiting]
    for so in others + others:  # the second pass is served from the memo
        q = game.payoffs_against(agent, batch, game.rollout(other, so))
        pair = (batch, so[None]) if agent == "ego" else (so[None], batch)
        fresh = evaluate(scene, *pair)[0]
        want = fresh.ego.Q[:, 0] if agent == "ego" else fresh.opponent.Q[0, :]
        np.testing.assert_array_equal(q, want)
    assert game.evaluations == 4 * len(batch)
    # one memo per trajectory of the other player, one entry per distinct strategy
    assert sorted(len(t[0]) for t in game._against.values()) == [12, 12]


def test_game_rollouts_of_one_strategy_are_kept():
    """The solver rolls a strategy out once per solve: a repeat is the same trajectory,
    equal to a fresh rollout field by field; batches are rolled out each time."""
    from dataclasses import fields

    from agents.gtp.game import Game
    from gtp_env.model.scene import rollout_agent

    scene = initial_scene(load_scenario("default"), 2)
    game = Game(scene, None)
    s = scene.nominal("ego")
    first = game.rollout("ego", s)
    assert game.rollout("ego", s.copy()) is first
    assert game.rollout("opponent", scene.nominal("opponent")) is not first
    fresh = rollout_agent(scene, "ego", s[None])
    for f in fields(fresh):
        if isinstance(getattr(fresh, f.name), np.ndarray):
            np.testing.assert_array_equal(getattr(first, f.name), getattr(fresh, f.name))
    pair = np.stack([s, s])
    assert game.rollout("ego", pair) is not game.rollout("ego", pair)


def test_pruned_payoffs_keep_the_search_exact():
    """Given the payoff each row must beat, a row whose lower bound reaches it may get the
    bound instead of Q: every answer is Q, or a value in [threshold, Q]; duplicates with
    different thresholds, a bound reused from an earlier call, and a threshold the bound
    misses all give what the search needs. Exactly the rows that improve get their Q."""
    from agents.gtp.game import Game
    from agents.gtp.search import MOVES, STEP_SCALE
    from gtp_env.model.strategy import agent_bounds

    cfg = load_scenario("default")
    scene = initial_scene(cfg, 5)
    rng = np.random.default_rng(2)
    low, high = agent_bounds(cfg, "ego")
    eq = solve(scene)
    batch = np.clip(eq.ego + 0.5 * STEP_SCALE * MOVES["left"], low, high)  # a search's moves
    batch = np.concatenate([batch, batch[:6]])  # duplicates, each with its own threshold
    other_s = eq.opponent
    exact = evaluate(scene, batch, other_s[None])[0].ego.Q[:, 0]
    game = Game(scene, None)
    other = game.rollout("opponent", other_s)
    pruned_any = False
    for quantile in (0.2, 0.6, 0.05):  # the later calls reuse the bounds of the first
        above = np.quantile(exact, quantile) + rng.uniform(-0.05, 0.05, len(batch))
        q = game.payoffs_against("ego", batch, other, above)
        exact_rows = q == exact
        assert np.all(exact_rows | ((q >= above) & (q <= exact)))
        assert np.all(exact_rows[exact < above])  # every row that could improve is exact
        pruned_any |= not exact_rows.all()
    assert pruned_any
    # without thresholds: Q for every row (the bounds are never served as payoffs)
    np.testing.assert_array_equal(game.payoffs_against("ego", batch, other), exact)


@pytest.mark.parametrize("agent", ["ego", "opponent"])
def test_certificate_search_prunes_without_changing_its_answer(agent):
    """The certificate's best-response search skips strategies its lower bound rules out;
    its answer, payoff and evaluation count are those of the search computing every Q."""
    from agents.gtp.certificate import best_response_search

    cfg = load_scenario("default")
    for seed in (1, 4):
        scene = initial_scene(cfg, seed)
        eq = solve(scene)
        other = eq.opponent if agent == "ego" else eq.ego
        mine = eq.ego if agent == "ego" else eq.opponent
        kw = dict(budget=512, seed=seed, include=mine[None, :])
        fast = best_response_search(scene, agent, other, **kw)
        full = best_response_search(scene, agent, other, prune=False, **kw)
        np.testing.assert_array_equal(fast[0], full[0])
        assert fast[1:] == full[1:]


def test_a_reference_solve_cut_by_its_budget_does_not_claim_an_equilibrium(monkeypatch):
    """The deadline stops the inner best-response searches at their start, where each
    player's gap reads 0: J is unknown (inf), not 0, unless a particle was fully scored."""
    from agents.gtp import solver as gtp_solver

    scene = initial_scene(load_scenario("default"), 5)
    monkeypatch.setattr(gtp_solver.time, "perf_counter", _Ticks())
    eq = solve(
        scene, mode="reference", budget_ms=1_000.0, swarm=4, iters=2, inner_swarm=4, inner_iters=2
    )
    assert eq.info["budget_hit"]
    cert = equilibrium_gap(scene, eq.ego, eq.opponent)
    assert eq.J == np.inf or eq.J >= 0.5 * cert.J, (eq.J, cert.J)
