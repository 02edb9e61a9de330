"""Warm re-solves (receding horizon): the shift, the check, the store of fitted paths."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from agents import equilibrium_gap, solve
from agents.gtp.game import Game, PathStore
from agents.gtp.search import best_deviation
from gtp_env.config import load_scenario
from gtp_env.model.paths import build_paths
from gtp_env.model.rollout import stop_position
from gtp_env.model.scene import Scene, VehicleState, initial_scene, rollout_agent
from gtp_env.model.strategy import TAU, V_C, WAYPOINTS

CFG = load_scenario("default")


def _advance(scene: Scene, se: np.ndarray, so: np.ndarray, seconds: float) -> Scene:
    """The scene after both play their strategies for ``seconds`` (as the env executes)."""
    k = int(round(seconds / CFG.time.dt))
    states = {}
    for agent, s in (("ego", se), ("opponent", so)):
        tr = rollout_agent(scene, agent, s, n_steps=k)
        wp = tuple(float(v) for v in s[WAYPOINTS]) if tr.s[0, -1] >= 0 else None
        wp = wp or scene.vehicle(agent).waypoints
        states[agent] = VehicleState(s=float(tr.s[0, -1]), v=float(tr.v[0, -1]), waypoints=wp)
    return Scene(config=CFG, time=scene.time + k * CFG.time.dt, **states)


def test_the_shift_takes_the_wait_served_off():
    """A car waiting at its line for the whole interval has 0.5 s less to wait; one that
    arrives during it, the part after its arrival; one that never stops, all of it; and
    without the scene it was solved from (an Equilibrium from elsewhere), nothing moves."""
    from agents.gtp.fast import shift_plans

    s_stop = stop_position(CFG.ego.vehicle)
    at_line = Scene(CFG, VehicleState(s_stop, 0.0), VehicleState(-90.0, 13.0), 3.0)
    se, so = at_line.nominal("ego"), at_line.nominal("opponent")
    se[TAU] = 2.0
    after = _advance(at_line, se, so, 0.5)
    new_e, new_o = shift_plans(at_line, after, se, so)
    # at rest from the first step on: the plan creeps to its stop and waits; the steps at
    # rest after arrival are the wait served
    tr = rollout_agent(at_line, "ego", se, n_steps=10)
    served = np.count_nonzero((tr.v[0, 1:] == 0) & (tr.v[0, :-1] == 0)) * CFG.time.dt
    assert 0.0 < served <= 0.5
    assert new_e[TAU] == pytest.approx(2.0 - served)
    np.testing.assert_array_equal(new_o, so)  # no wait planned: unchanged
    far = initial_scene(CFG, 0)
    se_far = far.nominal("ego")
    se_far[TAU] = 1.0  # a stop still 60 m ahead: nothing served yet
    assert shift_plans(far, _advance(far, se_far, so, 0.5), se_far, so)[0][TAU] == 1.0
    np.testing.assert_array_equal(shift_plans(None, after, se, so)[0], se)


def test_a_warm_solve_from_a_held_equilibrium_returns_it():
    """Warm-started at its own answer on the same scene, a solve checks both players and
    keeps the pair ("held"); its certified J is the cold one's."""
    scene = initial_scene(CFG, 3)
    cold = solve(scene)
    warm = solve(scene, warm_start=cold)
    assert warm.info.get("held") is True, warm.info
    np.testing.assert_array_equal(warm.ego, cold.ego)
    np.testing.assert_array_equal(warm.opponent, cold.opponent)
    assert warm.J <= 2e-4 and warm.evaluations < cold.evaluations


def test_a_warm_solve_moves_a_player_that_gains():
    """Warm-started at a pair where the ego cruises 2 m/s slower than its best response,
    the check sees the gain and the search takes it: certified again."""
    scene = initial_scene(CFG, 3)
    cold = solve(scene)
    slow = cold.ego.copy()
    slow[V_C] = max(slow[V_C] - 2.0, 0.0)
    start = type(cold)(**{**cold.__dict__, "ego": slow})
    warm = solve(scene, warm_start=start)
    assert not warm.info.get("held")
    assert equilibrium_gap(scene, warm.ego, warm.opponent).J <= 1e-3


def test_the_check_finds_a_gain_and_its_scale():
    """best_deviation: no gain at a certified equilibrium; a gain, found among the moves
    of the right scale, at a pair a half-step move away from it."""
    scene = initial_scene(CFG, 1)
    eq = solve(scene)
    game = Game(scene, None)
    other = game.rollout("opponent", eq.opponent)
    best, q, q0, step = best_deviation(game, "ego", eq.ego, other, step=1 / 32, tol=2e-4)
    assert q0 - q <= 2e-4
    off = eq.ego.copy()
    off[V_C] = max(off[V_C] - 1.5, 0.0)
    best, q, q0, step = best_deviation(game, "ego", off, other, step=1 / 32, tol=2e-4)
    assert q0 - q > 2e-4 and best[V_C] > off[V_C]
    assert step is None or step in (1 / 32, 1 / 8, 1 / 2)


def test_two_agents_agree_whatever_the_store_holds():
    """Fast mode's answer does not depend on which paths are fitted already: a warm and a
    cold solve with the process's store emptied first return the same pairs as with it
    full (the poll order depends on the search alone)."""
    from agents.gtp import game as game_module

    scene = initial_scene(CFG, 6)
    first = solve(scene)
    nxt = _advance(scene, first.ego, first.opponent, 0.5)
    warm = solve(nxt, warm_start=first)
    saved = dict(game_module._STORES)
    try:
        game_module._STORES.clear()
        again = solve(scene)
        game_module._STORES.clear()
        warm_again = solve(nxt, warm_start=again)
    finally:
        game_module._STORES.clear()
        game_module._STORES.update(saved)
    np.testing.assert_array_equal(again.ego, first.ego)
    np.testing.assert_array_equal(warm_again.ego, warm.ego)
    np.testing.assert_array_equal(warm_again.opponent, warm.opponent)


@pytest.mark.parametrize(
    "route, nominal",
    [("left", (0.4, 3.8, -5.0, 5.25)), ("straight", (1.75, 3.5, 1.75, 7.0)),
     ("right", (2.5, 0.75, 5.0, 1.75))],
)  # fmt: skip
def test_the_path_store_returns_the_fits_of_build_paths(route, nominal):
    """Stored paths are build_paths' field by field, on every route, for new rows, stored
    rows, duplicates in one batch, and after the store filled up and started over; a
    batch larger than the store is refused."""
    rng = np.random.default_rng(0)
    store = PathStore(route, CFG.road.lane_width, CFG.road.R, capacity=8)
    base = np.array(nominal) + np.array([0.0, CFG.road.R, 0.0, CFG.road.R])
    rows = base + rng.uniform(-0.2, 0.2, (12, 4))
    batches = (rows[:6], rows[3:9], np.concatenate([rows[:2], rows[:2]]), rows[6:12])
    for batch in batches:  # the second and the fourth overflow the store: it starts over
        got = store.paths(batch)
        want = build_paths(route, batch, CFG.road.lane_width, CFG.road.R)
        for f in fields(want):
            np.testing.assert_array_equal(getattr(got, f.name), getattr(want, f.name), f.name)
        np.testing.assert_array_equal(got.packed, want.packed)
        assert store.known(batch).all()
        assert store.count[0] == len(store.index) <= 8
    assert not store.known(rows[:3]).any()  # forgotten when it started over
    assert not store.known(base[None] + 1.0).any()
    with pytest.raises(ValueError, match="more distinct waypoint rows"):
        store.paths(rows[:9])


def test_a_stale_check_refines_in_full_only_after_a_cold_solve():
    """A check gain above warm_stale ends refine_warm with infinite gaps (a full refinement
    follows) when asked to (the first re-solve after a cold solve); otherwise that player
    searches from the check's best row and the pair comes back verified (finite gaps)."""
    from agents.gtp.config import SolverConfig
    from agents.gtp.fast import refine_warm
    from agents.gtp.pool import pool_strategies

    scene = initial_scene(CFG, 3)
    cold = solve(scene)
    slow = cold.ego.copy()
    slow[V_C] = max(slow[V_C] - 3.0, 0.0)  # a gain of about 0.02
    cfg = SolverConfig(warm_stale=0.01)
    game = Game(scene, None)
    pools = {a: pool_strategies(game, a, cfg) for a in ("ego", "opponent")}
    gain = best_deviation(
        game, "ego", slow, game.rollout("opponent", cold.opponent), step=1 / 32, tol=2e-4
    )
    assert gain[2] - gain[1] > cfg.warm_stale
    *_, gaps, _, moved = refine_warm(game, cfg, slow, cold.opponent, pools, stale_in_full=True)
    assert moved and all(np.isinf(g) for g in gaps.values())
    se, so, gaps, _, moved = refine_warm(
        Game(scene, None), cfg, slow, cold.opponent, pools, stale_in_full=False
    )
    assert moved and np.isfinite(sum(gaps.values())) and sum(gaps.values()) <= cfg.tol
    assert se[V_C] > slow[V_C]


def test_a_search_reports_whether_it_converged():
    """local_best_response's report: False when its iterations run out while a move still
    gains, True when no move at its smallest step does."""
    from agents.gtp.search import local_best_response

    scene = initial_scene(CFG, 3)
    eq = solve(scene)
    game = Game(scene, None)
    other = game.rollout("opponent", eq.opponent)
    off = eq.ego.copy()
    off[V_C] = max(off[V_C] - 2.0, 0.0)
    kw = dict(step=1 / 32, n_starts=1, explore=False, cheap_first=True, shrink=4.0)
    short: dict = {}
    local_best_response(game, "ego", off, other, iters=1, report=short, **kw)
    assert short == {"converged": False}
    full: dict = {}
    x, q, _ = local_best_response(game, "ego", eq.ego, other, iters=50, report=full, **kw)
    assert full == {"converged": True}


def test_a_warm_search_cut_short_is_checked_again():
    """A warm re-solve whose searches are cut to one iteration does not claim a gap it did
    not measure: its answer is checked again, and the J it returns is what the checks
    found (certified within the solver's tol where it says so)."""
    scene = initial_scene(CFG, 3)
    cold = solve(scene)
    slow = cold.ego.copy()
    slow[V_C] = max(slow[V_C] - 0.5, 0.0)
    start = type(cold)(**{**cold.__dict__, "ego": slow})
    warm = solve(scene, warm_start=start, warm_iters=1)
    assert not warm.info.get("held")
    if warm.J <= 2e-4:
        assert equilibrium_gap(scene, warm.ego, warm.opponent).J <= 1e-3


def test_warm_min_step_trades_evaluations_for_precision():
    """``warm_min_step``: the search_min_step it defaults to gives the default's answers;
    a coarser one spends fewer evaluations over an episode of warm re-solves (the finest
    polls skipped); a value outside (0, search_step] is refused, naming it."""
    import gtp_env
    from agents import GTPAgent, SolverConfig

    def episode(**solver):
        env = gtp_env.parallel_env(mode="receding")
        players = {a: GTPAgent(**solver) for a in env.possible_agents}
        obs, infos = env.reset(seed=3)
        answers, evaluations = [], 0
        while env.agents and len(answers) < 16:
            actions = {a: players[a].act(obs[a], infos[a]) for a in env.agents}
            eq = players["ego"].last_equilibrium
            answers.append(np.concatenate([eq.ego, eq.opponent]))
            evaluations += eq.evaluations if eq.info.get("warm") else 0
            obs, _, _, _, infos = env.step(actions)
        return np.array(answers), evaluations

    default, n_default = episode()
    same, n_same = episode(warm_min_step=SolverConfig.search_min_step)
    np.testing.assert_array_equal(same, default)
    assert n_same == n_default
    _, n_coarse = episode(warm_min_step=0.04)
    assert n_coarse < n_default
    for bad in (0.0, -1.0, 2.0, float("nan"), "0.04"):
        with pytest.raises(ValueError, match="warm_min_step"):
            SolverConfig(warm_min_step=bad)
