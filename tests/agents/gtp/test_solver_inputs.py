"""Bad arguments of the solver, the GTP agent and the certificate are ValueErrors that name
the argument and what was expected (not numpy or attribute errors from deep inside)."""

from __future__ import annotations

import numpy as np
import pytest

import gtp_env
from agents import GTPAgent, SolverConfig, equilibrium_gap, solve
from agents.gtp.certificate import best_response_search
from gtp_env import initial_scene, load_scenario


@pytest.fixture(scope="module")
def scene():
    return initial_scene(load_scenario("default"), 0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"budget_ms": "10"}, r"budget_ms must be positive \[ms\] or None, got '10'"),
        ({"max_candidates": 0}, r"max_candidates must be an integer >= 1, got 0"),
        ({"pool_speeds": 0}, r"pool_speeds must be an integer >= 1, got 0"),
        ({"search_iters": -1}, r"search_iters must be an integer >= 1, got -1"),
        ({"swarm": 0}, r"swarm must be an integer >= 1, got 0"),
        ({"tol": float("nan")}, r"tol must be a finite number >= 0, got nan"),
        ({"seed": "a"}, r"seed must be a non-negative integer, got 'a'"),
        ({"pool_waits": ()}, r"pool_waits must be a non-empty list"),
    ],
)
def test_bad_solver_settings(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SolverConfig(**kwargs)


def test_bad_solve_arguments(scene):
    with pytest.raises(ValueError, match=r"scene must be a gtp_env.model.scene.Scene"):
        solve(None)
    env = gtp_env.parallel_env()
    env.reset(seed=0)
    # The PettingZoo state is the flat array; the error names where the Scene is.
    with pytest.raises(ValueError, match=r"env\.scene or infos\[agent\]\['scene'\]"):
        solve(env.state())
    assert solve(env.scene).J >= 0.0
    with pytest.raises(ValueError, match=r"config must be a SolverConfig or None, got \{"):
        solve(scene, config={"budget_ms": 10})
    with pytest.raises(ValueError, match=r"warm_start must be an Equilibrium"):
        solve(scene, warm_start="last")
    with pytest.raises(ValueError, match=r"unknown solver setting\(s\) \['budget'\]"):
        solve(scene, budget=10)
    lat = np.tile(scene.nominal("ego"), (2, 1))
    with pytest.raises(ValueError, match=r"lattice must map \['ego', 'opponent'\]"):
        solve(scene, lattice={"ego": lat})
    with pytest.raises(
        ValueError, match=r"lattice\['opponent'\] must be finite .* got shape \(3, 5\)"
    ):
        solve(scene, lattice={"ego": lat, "opponent": np.zeros((3, 5))})
    with pytest.raises(ValueError, match=r"lattice\['ego'\] must be finite .* got shape \(0, 6\)"):
        solve(scene, lattice={"ego": np.zeros((0, 6)), "opponent": lat})


def test_bad_agent_lattice_and_certificate_budget(scene):
    with pytest.raises(ValueError, match=r"got shape \(3, 5\)"):
        GTPAgent(lattice=np.zeros((3, 5)))
    s = scene.nominal("ego")
    with pytest.raises(ValueError, match=r"budget must be an integer >= 1, got -1"):
        equilibrium_gap(scene, s, scene.nominal("opponent"), budget=-1)
    with pytest.raises(ValueError, match=r"agent must be one of \['ego', 'opponent'\], got 'bob'"):
        best_response_search(scene, "bob", s)
