"""Cached one-shot decisions: a deterministic agent's action, computed once per scene.

- :func:`scene_key`: an exact JSON key of (role, scene);
- :class:`CachedAgent`: wraps an agent and memoizes its actions by that key
  (the ``gtp`` opponent of the one-shot game solves once per scene);
- :func:`precompute_actions`: the first-decision actions of an agent from many
  scene seeds, over a ``spawn`` process pool (the trainer pre-solves its scene
  pool with it, on both cores).

Exact only for an agent whose action is a function of the scene alone, which
every one-shot decision of the deterministic GTP-UDrive agent is.
"""

from __future__ import annotations

import json
import multiprocessing
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

import gtp_env
from gtp_env.io import atomic_path
from gtp_env.registry import make_agent

SAVE_EVERY = 50
"""Pre-solved decisions between two saves of the table (:func:`precompute_actions`)."""


def scene_key(info: Mapping[str, Any]) -> str:
    """A JSON key of (role, scene): exact floats, so equal scenes give equal keys."""
    scene = info["scene"]
    veh = [
        [v.s, v.v, None if v.waypoints is None else list(v.waypoints)]
        for v in (scene.ego, scene.opponent)
    ]
    return json.dumps([info["agent"], scene.config.name, scene.time, veh])


class CachedAgent:
    """Memoizes a deterministic agent's actions by (role, scene).

    Exact for an agent whose action is a function of the scene alone (the
    GTP-UDrive agent in fast mode at the first decision: its solver is
    deterministic and seed-independent, and there is no warm start at t = 0),
    which is every decision of the one-shot game. Do not use it in receding mode.

    Args:
        agent: the wrapped agent (``reset`` / ``act``).
        table: known actions, ``{scene_key: action list}``.
    """

    def __init__(self, agent: Any, table: Mapping[str, Any] | None = None) -> None:
        self.agent = agent
        self.table: dict[str, Any] = dict(table or {})
        self.hits = 0
        self.misses = 0

    def reset(self, seed: int | None = None) -> None:
        self.agent.reset(seed=seed)

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> Any:
        key = scene_key(info)
        if key in self.table:
            self.hits += 1
            return _as_action(self.table[key])
        self.misses += 1
        action = self.agent.act(observation, info)
        self.table[key] = _to_jsonable(action)
        return action

    def save(self, path: str | os.PathLike) -> None:
        """Write the table as JSON (atomically)."""
        with atomic_path(path) as tmp:
            Path(tmp).write_text(json.dumps(self.table))

    @staticmethod
    def load_table(path: str | os.PathLike) -> dict[str, Any]:
        """Read a table written by :meth:`save`."""
        return json.loads(Path(path).read_text())


def _to_jsonable(action: Any) -> Any:
    """An action as JSON: a lattice index as an int, a continuous action as a list of floats."""
    a = np.asarray(action)
    return int(a) if a.dtype.kind in "iu" and a.ndim == 0 else [float(x) for x in a.ravel()]


def _as_action(value: Any) -> Any:
    """The inverse of :func:`_to_jsonable` (a continuous action as float32, as the envs take)."""
    return value if isinstance(value, int) else np.asarray(value, dtype=np.float32)


# --------------------------------------------------------------------------- #
# Pre-solving over a process pool
# --------------------------------------------------------------------------- #

_WORKER_AGENTS: dict[str, Any] = {}
"""The agents of one pool worker, built once per (name, kwargs)."""


def _worker_agent(name: str, kwargs: dict) -> Any:
    key = json.dumps([name, kwargs], sort_keys=True)
    if key not in _WORKER_AGENTS:
        _WORKER_AGENTS[key] = make_agent(name, **kwargs)
    return _WORKER_AGENTS[key]


def _precompute_one(job: tuple[str, dict, str, dict, int, str]) -> tuple[str, Any]:
    """One job ``(name, kwargs, env_id, env_kwargs, seed, role)``: (scene key, action)."""
    name, kwargs, env_id, env_kwargs, seed, role = job
    agent = _worker_agent(name, kwargs)
    spec = gtp_env.ENV_IDS[env_id]
    par = gtp_env.parallel_env(mode=spec["mode"], **env_kwargs)
    obs, infos = par.reset(seed=seed)
    agent.reset(seed=seed)
    return scene_key(infos[role]), _to_jsonable(agent.act(obs[role], infos[role]))


def _quiet_worker() -> None:
    """Worker initializer: one torch thread per process (two workers on two cores)."""
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover - torch is a dependency of the rl extra
        pass


def precompute_actions(
    name: str,
    env_id: str,
    seeds: Iterable[int],
    *,
    agent_kwargs: Mapping[str, Any] | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    role: str = "opponent",
    processes: int = 2,
    progress: bool = True,
    known: Mapping[str, Any] | None = None,
    save_to: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """The first-decision actions of agent ``name`` playing ``role`` from each seed's scene.

    Runs in a ``spawn`` process pool (one agent per worker).

    Args:
        name: a registered agent name (e.g. ``"gtp"``).
        env_id: the Gymnasium id whose environment draws the scenes.
        seeds: scene seeds.
        agent_kwargs: the agent's constructor arguments.
        env_kwargs: the environment's keyword arguments (scenario, overrides).
        role: ``"ego"`` or ``"opponent"``.
        processes: worker processes (1 = in this process).
        progress: show a progress bar.
        known: a table already computed: its scenes are skipped.
        save_to: write ``known`` + the new entries here every :data:`SAVE_EVERY`
            decisions and at the end (atomically).

    Returns:
        A table for :class:`CachedAgent`: the new entries only.
    """
    from tqdm.auto import tqdm

    known = known or {}
    seeds = [int(s) for s in seeds]
    if known:
        spec = gtp_env.ENV_IDS[env_id]
        par = gtp_env.parallel_env(mode=spec["mode"], **dict(env_kwargs or {}))
        seeds = [s for s in seeds if scene_key(par.reset(seed=s)[1][role]) not in known]
    jobs = [
        (name, dict(agent_kwargs or {}), env_id, dict(env_kwargs or {}), s, role) for s in seeds
    ]
    bar = tqdm(total=len(jobs), desc=f"pre-solving {name} ({role})", disable=not progress)
    table: dict[str, Any] = {}

    def add(k: str, a: Any) -> None:
        table[k] = a
        bar.update()
        if save_to is not None and len(table) % SAVE_EVERY == 0:  # an interrupted run keeps these
            CachedAgent(None, {**known, **table}).save(save_to)

    if processes <= 1:
        for job in jobs:
            add(*_precompute_one(job))
    else:
        ctx = multiprocessing.get_context("spawn")
        with ctx.Pool(processes, initializer=_quiet_worker) as pool:
            for k, a in pool.imap_unordered(_precompute_one, jobs, chunksize=4):
                add(k, a)
    bar.close()
    if save_to is not None and table:
        CachedAgent(None, {**known, **table}).save(save_to)
    return table
