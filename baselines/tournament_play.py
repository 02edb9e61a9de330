"""The tournament's play: agents built once per process, every pair on a chunk of scenes.

A chunk :func:`run_chunk` plays is ``(seed index, [(episode index, scene seed), ...])``:
every ego against every opponent on each of its scenes (:func:`play_episode`), with the
ego's best-response gap in one-shot mode (:func:`best_response_gap`). The agents
(:func:`build_all`; per training seed, :func:`agents_for`) and environments live in the
process's state, built by
:func:`setup_worker` (in the tournament's process with one worker) or by
:func:`init_worker` (a pool initializer).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from agents.cached import CachedAgent
from agents.resolve import at_training_seed, build_agent
from baselines.metrics import episode_metrics

OTHER_SEED = 0x5BD1E995
"""XOR-ed into the scene seed to seed the opponent agent (the ego gets the scene seed)."""


# --------------------------------------------------------------------------- #
# Agent specs (resolved by agents.resolve)
# --------------------------------------------------------------------------- #


def _build_agent(spec: Mapping[str, Any], mode: str, gtp_kwargs: Mapping[str, Any]) -> Any:
    """:func:`agents.resolve.build_agent`, the one-shot ``gtp`` agent memoized per scene."""
    agent = build_agent(spec, **gtp_kwargs)
    # one-shot: the decision depends on the scene alone (deterministic solver, no warm
    # start at t = 0), so it is solved once per (role, scene) and reused across pairs
    gtp = spec["kind"] == "registered" and spec["name"] == "gtp"
    exact = gtp and mode == "one_shot" and gtp_kwargs.get("budget_ms") is None
    return CachedAgent(agent) if exact else agent


def _build_checked(spec: Mapping[str, Any], role: str, setup: Mapping[str, Any]) -> Any:
    """:func:`_build_agent`, its error re-raised naming the role and the agent.

    Raises:
        FileNotFoundError: a model file does not exist.
        ValueError: any other reason the agent cannot be built (bad file, bad option).
    """
    what = f"{role} agent {spec['label']!r}"
    expected = {
        "model": "; expected a stable-baselines3 model file (.zip)",
        "rllib": "; expected an RLlib checkpoint folder (gtp-udrive train --backend rllib)",
    }.get(spec["kind"], "")
    try:
        return _build_agent(spec, setup["mode"], setup["gtp_kwargs"])
    except FileNotFoundError as err:
        raise FileNotFoundError(f"{what}: {err}{expected}") from err
    except Exception as err:
        raise ValueError(f"{what} cannot be built: {err}{expected}") from err


def build_all(
    setup: Mapping[str, Any], training_seed: int | None = None
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Every ego and opponent agent of ``setup``, by label; with ``training_seed``, each
    shipped model's ``training_seed``-th training seed (:func:`agents.resolve.at_training_seed`;
    the other agents as they are)."""

    def at(spec: Mapping[str, Any]) -> Mapping[str, Any]:
        return spec if training_seed is None else at_training_seed(spec, training_seed)

    egos = {s["label"]: _build_checked(at(s), "ego", setup) for s in setup["egos"]}
    opps = {s["label"]: _build_checked(at(s), "opponent", setup) for s in setup["opponents"]}
    return egos, opps


def agents_for(k: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """This process's egos and opponents for seed ``k`` of the tournament (built on first
    use): the same agents for every seed, or with ``setup["training_seeds"]`` those of
    training seed ``k``."""
    key = k if _W["setup"].get("training_seeds") else None
    if key not in _W["agents"]:
        _W["agents"][key] = build_all(_W["setup"], key)
    return _W["agents"][key]


def _action_type(agent: Any) -> str:
    """``"continuous"`` or ``"discrete"``: the actions ``agent`` answers with."""
    return getattr(agent, "action_type", "continuous")


# --------------------------------------------------------------------------- #
# Worker
# --------------------------------------------------------------------------- #

_W: dict[str, Any] = {}
"""This process's ``setup``, agents (``agents``: (egos, opponents) by training seed, or under
None for all seeds) and environments by action types
(or the ``init_error`` of :func:`init_worker`)."""


def setup_worker(setup: dict[str, Any]) -> None:
    """One torch thread, agents built once per process (environments on first use)."""
    _W.clear()
    if any(s["kind"] in ("model", "rllib") for s in setup["egos"] + setup["opponents"]):
        import torch  # only when a model plays: the import alone takes seconds

        torch.set_num_threads(1)
    _W["setup"] = setup
    _W["envs"] = {}
    _W["agents"] = {}
    agents_for(0)  # built now, so that a bad agent fails here


def init_worker(setup: dict[str, Any]) -> None:
    """Pool initializer: :func:`setup_worker`, its error kept for the first task to raise.

    A raising initializer makes the pool restart the worker forever; a raising task
    reaches the parent like any task error.
    """
    try:
        setup_worker(setup)
    except Exception as err:
        _W.clear()
        _W["init_error"] = err


def _env(ego: Any, opp: Any) -> Any:
    """The worker's environment for the action types and lattices of ``ego`` and ``opp``."""
    import gtp_env
    from gtp_env.envs.lattice import players_lattice

    lattice = players_lattice({"ego": ego, "opponent": opp})
    types = (_action_type(ego), _action_type(opp))
    key = (*types, json.dumps(lattice, sort_keys=True))
    if key not in _W["envs"]:
        setup = _W["setup"]
        _W["envs"][key] = gtp_env.parallel_env(
            setup["scenario"],
            mode=setup["mode"],
            action_type={"ego": types[0], "opponent": types[1]},
            lattice=lattice,
        )
    return _W["envs"][key]


def play_episode(env: Any, ego: Any, opp: Any, scene_seed: int) -> dict[str, Any]:
    """Play one episode of ``env`` (a parallel env) from ``scene_seed``.

    Returns:
        ``{"metrics", "scene", "strategies", "outcome"}``: the per-episode metrics
        (:func:`baselines.metrics.episode_metrics`), the initial Scene, each agent's
        last applied strategy (6,) and the outcome.
    """
    obs, infos = env.reset(seed=int(scene_seed))
    scene = env.scene
    ego.reset(seed=int(scene_seed))
    opp.reset(seed=int(scene_seed) ^ OTHER_SEED)
    while env.agents:
        actions = {
            "ego": ego.act(obs["ego"], infos["ego"]),
            "opponent": opp.act(obs["opponent"], infos["opponent"]),
        }
        obs, _, _, _, infos = env.step(actions)
    trajs, t = env.trajectories(), env.cfg.time
    metrics = episode_metrics(
        trajs["ego"],
        trajs["opponent"],
        infos["ego"]["payoff_terms"],
        infos["opponent"]["payoff_terms"],
        env.cfg,
        censor_at=t.horizon if env.mode == "one_shot" else t.episode_duration,
    )
    strategies = {a: np.asarray(infos[a]["strategy"], dtype=float) for a in ("ego", "opponent")}
    return {
        "metrics": metrics,
        "scene": scene,
        "strategies": strategies,
        "outcome": infos["ego"].get("outcome"),
    }


def best_response_gap(
    scene: Any, q_ego: float, opponent_strategy: np.ndarray, budget: int, memo: dict | None = None
) -> float:
    """``Q_ego`` minus the payoff of the ego's best response to ``opponent_strategy`` (>= 0).

    The best response is :func:`agents.gtp.certificate.best_response_search` with
    ``budget`` uniform samples (plus its speed-plan grid), 4 starts and 8 rounds of
    coordinate descent. ``memo`` caches it per (scene, opponent strategy).
    """
    from agents.gtp.certificate import best_response_search

    key = (id(scene) if memo is None else _scene_id(scene), tuple(np.round(opponent_strategy, 12)))
    if memo is not None and key in memo:
        best_q = memo[key]
    else:
        _, best_q, _ = best_response_search(
            scene, "ego", opponent_strategy, budget=budget, starts=4, descent_iters=8
        )
        if memo is not None:
            memo[key] = best_q
    return max(float(q_ego) - float(best_q), 0.0)


def _scene_id(scene: Any) -> tuple:
    return (scene.time, scene.ego.s, scene.ego.v, scene.opponent.s, scene.opponent.v)


def run_chunk(task: tuple[int, list[tuple[int, int]]]) -> list[dict[str, Any]]:
    """All pairs on a chunk of scenes: ``(seed index, [(episode index, scene seed), ...])``."""
    if "init_error" in _W:
        raise _W["init_error"]
    k, scenes = task
    setup = _W["setup"]
    egos, opps = agents_for(k)
    out = []
    for i, scene_seed in scenes:
        memo_br: dict = {}
        for ego_label, ego in egos.items():
            for opp_label, opp in opps.items():
                env = _env(ego, opp)
                t0 = time.perf_counter()
                ep = play_episode(env, ego, opp, scene_seed)
                m = ep["metrics"]
                if setup["mode"] == "one_shot" and setup["br_budget"] > 0:
                    m["br_gap"] = best_response_gap(
                        ep["scene"],
                        m["Q_ego"],
                        ep["strategies"]["opponent"],
                        setup["br_budget"],
                        memo_br,
                    )
                else:
                    m["br_gap"] = math.nan
                out.append(
                    {
                        "ego": ego_label,
                        "opponent": opp_label,
                        "seed": k,
                        "episode": i,
                        "scene_seed": int(scene_seed),
                        "outcome": ep["outcome"],
                        **m,
                        "wall_time_s": time.perf_counter() - t0,
                    }
                )
    return out
