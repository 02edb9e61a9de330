"""GTP-UDrive: the unprotected left turn as a PettingZoo / Gymnasium environment.

Factories (PettingZoo's convention)::

    import gtp_env
    par = gtp_env.parallel_env(scenario="default", mode="receding")   # ParallelEnv
    aec = gtp_env.env(mode="one_shot")        # AEC (parallel_to_aec, order enforced)
    raw = gtp_env.raw_env()                   # AEC without the order-enforcing wrapper

Gymnasium ids (registered on import, idempotently)::

    gymnasium.make("gtp_env/UnprotectedLeftTurn-v0")                  # receding, continuous
    gymnasium.make("gtp_env/UnprotectedLeftTurnOneShot-v0")           # one-shot, continuous
    gymnasium.make("gtp_env/UnprotectedLeftTurnDiscrete-v0")          # receding, lattice
    gymnasium.make("gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0")   # one-shot, lattice

``gymnasium.make("gtp_env:gtp_env/UnprotectedLeftTurn-v0")`` imports this package
first, so it works in a fresh process. The model (config, paths, rollout,
payoff, scene) never imports Gymnasium or PettingZoo; the classes and model
names re-exported here are imported on first access.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

ENV_IDS: dict[str, dict[str, str]] = {
    "gtp_env/UnprotectedLeftTurn-v0": {"mode": "receding", "action_type": "continuous"},
    "gtp_env/UnprotectedLeftTurnOneShot-v0": {"mode": "one_shot", "action_type": "continuous"},
    "gtp_env/UnprotectedLeftTurnDiscrete-v0": {"mode": "receding", "action_type": "discrete"},
    "gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0": {
        "mode": "one_shot",
        "action_type": "discrete",
    },
}
"""Gymnasium ids and the keyword arguments they pass to the single-agent environment."""

_ENTRY_POINT = "gtp_env.envs.single:UnprotectedLeftTurnEnv"

_LAZY = {
    "UnprotectedLeftTurnParallelEnv": "gtp_env.envs.parallel",
    "UnprotectedLeftTurnEnv": "gtp_env.envs.single",
    "ScenarioConfig": "gtp_env.config",
    "ConfigError": "gtp_env.config",
    "load_scenario": "gtp_env.config",
    "available_scenarios": "gtp_env.config",
    "Scene": "gtp_env.model.scene",
    "VehicleState": "gtp_env.model.scene",
    "initial_scene": "gtp_env.model.scene",
    "evaluate": "gtp_env.model.scene",
    "Payoffs": "gtp_env.model.payoff",
    "payoff_matrix": "gtp_env.model.payoff",
    "Trajectory": "gtp_env.model.rollout",
    "build_lattice": "gtp_env.envs.lattice",
    "register_agent": "gtp_env.registry",
    "make_agent": "gtp_env.registry",
}

__all__ = ["ENV_IDS", "env", "parallel_env", "raw_env", *sorted(_LAZY)]


def parallel_env(
    scenario: Any = "default", mode: str = "receding", render_mode: str | None = None, **kwargs: Any
):
    """The PettingZoo ``ParallelEnv`` (agents ``"ego"``, ``"opponent"``).

    Args:
        scenario: a name from ``configs/scenarios/``, a YAML path, a mapping or a
            :class:`~gtp_env.config.ScenarioConfig`.
        mode: ``"receding"`` (a decision every 0.5 s) or ``"one_shot"`` (one step).
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
        **kwargs: environment options (``reward``, ``action_type``, ``lattice``,
            ``max_cycles``, ``step_payoff``, ``render_size``, ``infos``,
            ``reward_transform``) and scenario overrides, validated as the YAML (e.g.
            ``time={"dt": 0.1}``).
    """
    from gtp_env.envs.parallel import UnprotectedLeftTurnParallelEnv

    return UnprotectedLeftTurnParallelEnv(scenario, mode, render_mode, **kwargs)


def raw_env(
    scenario: Any = "default", mode: str = "receding", render_mode: str | None = None, **kwargs: Any
):
    """The AEC environment of :func:`env` without the order-enforcing wrapper."""
    from gtp_env.envs.aec import CheckedParallelToAEC

    return CheckedParallelToAEC(parallel_env(scenario, mode, render_mode, **kwargs))


def env(
    scenario: Any = "default", mode: str = "receding", render_mode: str | None = None, **kwargs: Any
):
    """The AEC environment: PettingZoo's ``parallel_to_aec(parallel_env(...))``, except that each
    agent's action is checked on its own turn (:class:`gtp_env.envs.aec.CheckedParallelToAEC`)."""
    from pettingzoo.utils.wrappers import OrderEnforcingWrapper

    return OrderEnforcingWrapper(raw_env(scenario, mode, render_mode, **kwargs))


def _register_gtp_envs() -> None:
    """Register the Gymnasium ids of :data:`ENV_IDS` (idempotent)."""
    from gymnasium.envs.registration import register, registry

    for env_id, kwargs in ENV_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=_ENTRY_POINT, kwargs=dict(kwargs))


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'gtp_env' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


_register_gtp_envs()
