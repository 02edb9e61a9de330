"""Reference mode (the paper's nested PSO): its settings, its trace, and that it converges."""

from __future__ import annotations

import numpy as np
import pytest

from agents import equilibrium_gap, solve
from agents.gtp.config import SolverConfig
from agents.gtp.game import Game
from agents.gtp.reference import pso
from gtp_env.config import load_scenario
from gtp_env.model.scene import initial_scene
from gtp_env.model.strategy import TAU, agent_bounds

SMALL = dict(mode="reference", swarm=4, iters=3, inner_swarm=6, inner_iters=4, seed_rounds=1)
"""A reference solve small enough for the default test run."""


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("inertia_end", -0.1, "inertia_end must be a finite number >= 0"),
        ("velocity_clamp", 0.0, "velocity_clamp must be > 0"),
        ("patience", 0, "patience"),
        ("inner_patience", 1.5, "inner_patience"),
        ("target_J", float("nan"), "target_J must be a finite number >= 0"),
        ("seed_rounds", -1, "seed_rounds"),
        ("no_wait_share", 1.5, "no_wait_share must be in [0, 1]"),
    ],
)
def test_bad_reference_settings_are_refused(field, value, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        SolverConfig(**{field: value})


def test_pso_minimizes_a_bowl_and_reaches_the_faces():
    """The PSO alone, on a quadratic bowl whose minimum lies on the face x_0 = -1 of the
    cube: it gets there to within 1e-3 (clipped particles sit on the face exactly), and
    the random generator makes it reproducible."""
    scene = initial_scene(load_scenario("default"), 0)
    game = Game(scene, None)
    centre = np.array([-1.0, 0.3, -0.2, 0.5])

    def bowl(x, above):
        return ((x - centre) ** 2).sum(axis=1)

    cfg = SolverConfig(inertia=0.9, inertia_end=0.4)
    runs = [pso(bowl, 4, 16, 60, np.random.default_rng(3), cfg, game) for _ in range(2)]
    (best, value, iterations), again = runs
    np.testing.assert_array_equal(best, again[0])
    assert value < 1e-6 and iterations == 60
    assert best[0] == -1.0


def test_pso_stops_at_its_target_and_its_patience():
    scene = initial_scene(load_scenario("default"), 0)
    game = Game(scene, None)

    def flat(x, above):
        return np.ones(len(x))

    cfg = SolverConfig()
    _, _, it = pso(flat, 3, 4, 50, np.random.default_rng(0), cfg, game, patience=5)
    assert it == 5
    _, _, it = pso(flat, 3, 4, 50, np.random.default_rng(0), cfg, game, target=1.0)
    assert it == 0


def test_no_wait_share_puts_initial_particles_on_the_face_tau_0():
    scene = initial_scene(load_scenario("default"), 0)
    game = Game(scene, None)
    seen = []

    def record(x, above):
        seen.append(x.copy())
        return np.zeros(len(x))

    for share, low, high in ((0.0, 0, 0), (0.5, 60, 140), (1.0, 200, 200)):
        seen.clear()
        cfg = SolverConfig(no_wait_share=share)
        pso(record, 6, 200, 0, np.random.default_rng(1), cfg, game, no_wait=(TAU,))
        assert low <= int((seen[0][:, TAU] == -1.0).sum()) <= high, share


def test_the_trace_records_every_outer_iteration_inside_the_boxes():
    scene = initial_scene(load_scenario("case2"), 0)
    eq = solve(scene, target_J=0.0, patience=None, **SMALL)
    trace = eq.info["trace"]
    assert len(trace) == eq.iterations + 1  # the seeded swarm's best, then each iteration
    t = [e["t"] for e in trace]
    assert t == sorted(t) and t[-1] <= eq.wall_time
    for agent in ("ego", "opponent"):
        low, high = agent_bounds(scene.config, agent)
        s = np.array([e[agent] for e in trace])
        assert np.all(s >= low - 1e-9) and np.all(s <= high + 1e-9)
    assert eq.J == pytest.approx(sum(eq.gaps.values()))
    # the J returned is the last estimate of the returned pair (the trace's last entry)
    np.testing.assert_allclose(trace[-1]["ego"], eq.ego)
    assert trace[-1]["J"] == pytest.approx(eq.J)


def test_the_global_best_scored_again_only_looks_worse():
    """Regression (issue 20): the first literal version kept the lowest J any single
    inner search reported, and the outer swarm converged on inner searches that had
    missed the best response (J 0.27 by its own estimate, 0.52 certified on case 1). Now
    every outer iteration scores the global best again and keeps the larger gap, so the
    trace's J of one pair never falls when it is scored again."""
    scene = initial_scene(load_scenario("default"), 1)
    eq = solve(scene, target_J=0.0, patience=None, **SMALL)
    by_pair: dict[bytes, list[float]] = {}
    for e in eq.info["trace"]:
        key = np.array(e["ego"] + e["opponent"]).tobytes()
        by_pair.setdefault(key, []).append(e["J"])
    for values in by_pair.values():
        assert values == sorted(values)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["case1", "case2"])
def test_reference_mode_converges_on_the_paper_cases(name):
    """Issue 20: with its default settings, the paper's nested PSO reaches a certified
    J <= 1e-3 on the paper's scenes (it stopped at 0.52 and 0.41 before)."""
    scene = initial_scene(load_scenario(name), 0)
    eq = solve(scene, mode="reference", seed=0)
    cert = equilibrium_gap(scene, eq.ego, eq.opponent)
    assert cert.J <= 1e-3, (cert.J, cert.gaps, eq.J)
    assert not eq.info["budget_hit"]
