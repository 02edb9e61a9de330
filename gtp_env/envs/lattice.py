"""Discrete strategies: a fixed lattice per agent, for DQN and exact bimatrix games.

A lattice is the product ``waypoints x v_c x tau`` of an agent's route
(DESIGN.md section 3), as an array of strategies ``(K, 6)`` in strategy units
(``x2, y2, x3, y3`` canonical frame with absolute ``y``, ``v_c`` [m/s],
``tau`` [s]); action ``k`` of the discrete environment is row ``k``. Rows run
in :func:`itertools.product` order: waypoint set slowest, ``tau`` fastest,
so ``k = (w * n_v + i_v) * n_tau + i_tau``.

Specification (the environment's ``lattice=`` argument), either one spec for
both agents or ``{"ego": spec, "opponent": spec}``; a spec is ``None`` (the
default) or a mapping with any of:

- ``"waypoints"``: ``"default"`` (the route's nominal lane-centre waypoints and
  the two variants of :data:`WAYPOINT_VARIANTS`, clipped into the route's box),
  ``"nominal"`` (the nominal waypoints only) or a list of ``(x2, y2, x3, y3)``
  in the route's canonical frame with ``y`` measured from the stop line [m]
  (the convention of the scenario's strategy boxes), each inside the box;
- ``"v_c"``: cruise speeds [m/s], default :data:`DEFAULT_V_C` (clipped into the
  box, duplicates dropped); given values must lie in the box;
- ``"tau"``: waits at the stop line [s], default :data:`DEFAULT_TAU` (likewise).

The default lattice has 3 x 4 x 3 = 36 strategies per agent.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from gtp_env.config import AGENTS, ScenarioConfig
from gtp_env.model.strategy import WAYPOINTS

DEFAULT_V_C = (4.0, 7.0, 10.0, 13.0)
"""Default cruise speeds of the lattice [m/s]."""
DEFAULT_TAU = (0.0, 2.0, 4.0)
"""Default waits at the stop line [s] (0 = no stop)."""

WAYPOINT_VARIANTS: dict[str, tuple[tuple[float, float, float, float], ...]] = {
    # left: the nominal mid-curve point, the curve ending early (at the box edge) or late
    # (3.5 m into the exit lane); max |kappa| 0.27 and 0.25 1/m with the default road
    "left": ((0.4, 3.8, -3.5, 5.25), (0.4, 3.8, -7.0, 5.25)),
    # straight: lateral shifts of 0.3 m to either side of the lane centre (0.21 1/m)
    "straight": ((1.45, 3.5, 1.45, 7.0), (2.05, 3.5, 2.05, 7.0)),
    # right: p3 earlier or later (p2 is unused by the right-turn path)
    "right": ((2.5, 0.75, 4.0, 2.3), (2.5, 0.75, 6.5, 2.3)),
}
"""The two waypoint variants of the default lattice per route (canonical, y past the stop line) [m]."""

_SPEC_KEYS = ("waypoints", "v_c", "tau")


def _values(
    values: Any, lo: float, hi: float, default: Sequence[float], path: str, unit: str
) -> np.ndarray:
    if values is None:
        return np.unique(np.clip(np.asarray(default, dtype=np.float64), lo, hi))
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence | np.ndarray):
        raise ValueError(f"{path} must be a list of numbers [{unit}], got {values!r}")
    out = []
    for i, v in enumerate(values):
        if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
            raise ValueError(f"{path}[{i}] must be a number [{unit}], got {v!r}")
        if not math.isfinite(v) or not lo - 1e-9 <= v <= hi + 1e-9:
            raise ValueError(
                f"{path}[{i}] = {v!r} lies outside the strategy box [{lo}, {hi}] {unit}"
            )
        out.append(min(max(float(v), lo), hi))
    if not out:
        raise ValueError(f"{path} must hold at least one value")
    return np.asarray(out)


def _waypoints(values: Any, cfg: ScenarioConfig, agent: str, path: str) -> np.ndarray:
    box = cfg.box(agent)
    lo, hi = box.low[WAYPOINTS], box.high[WAYPOINTS]
    nominal = np.asarray(box.nominal, dtype=np.float64)
    if values is None or (isinstance(values, str) and values == "default"):
        variants = np.clip(np.asarray(WAYPOINT_VARIANTS[cfg.player(agent).route]), lo, hi)
        rows = np.vstack([nominal, variants])
        _, first = np.unique(rows, axis=0, return_index=True)
        return rows[np.sort(first)]
    if isinstance(values, str):
        if values == "nominal":
            return nominal[None, :]
        raise ValueError(
            f"{path} must be 'default', 'nominal' or a list of (x2, y2, x3, y3), got {values!r}"
        )
    try:
        wp = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{path} must be a list of (x2, y2, x3, y3) [m], got {values!r}") from err
    if wp.ndim != 2 or wp.shape[1] != 4 or wp.shape[0] == 0:
        raise ValueError(
            f"{path} must be a non-empty list of (x2, y2, x3, y3) [m], got shape {wp.shape}"
        )
    for i, row in enumerate(wp):
        if not np.isfinite(row).all():
            raise ValueError(f"{path}[{i}] must be finite, got {row.tolist()}")
        bad = (row < lo - 1e-9) | (row > hi + 1e-9)
        if bad.any():
            j = int(np.argmax(bad))
            name = ("x2", "y2", "x3", "y3")[j]
            raise ValueError(
                f"{path}[{i}].{name} = {row[j]} lies outside the {cfg.player(agent).route!r} "
                f"strategy box [{lo[j]}, {hi[j]}] (canonical frame, y past the stop line) [m]"
            )
    return np.clip(wp, lo, hi)


def agent_spec(spec: Any, agent: str) -> dict[str, Any] | None:
    """``agent``'s part of a lattice specification (module docstring): the spec itself, or
    its ``agent`` entry when it has one per agent; None for the default lattice."""
    sub, _ = _agent_spec(spec, agent)
    return dict(sub) or None


def players_lattice(players: Mapping[str, Any]) -> dict[str, Any] | None:
    """The environment's ``lattice`` argument for ``players`` (role -> agent): the lattice
    spec each discrete player was trained on (its ``lattice_spec``, e.g. a DQN model's),
    for the role it plays; None when all play the default lattice."""
    specs = {role: getattr(p, "lattice_spec", None) for role, p in players.items()}
    specs = {role: spec for role, spec in specs.items() if spec}
    return specs or None


def _agent_spec(spec: Any, agent: str) -> tuple[Mapping[str, Any], str]:
    if spec is None:
        return {}, "lattice"
    if not isinstance(spec, Mapping):
        raise ValueError(f"lattice must be None or a mapping, got {type(spec).__name__}")
    if set(spec) & set(AGENTS):
        unknown = set(spec) - set(AGENTS)
        if unknown:
            raise ValueError(
                f"lattice: mix of agent keys and unknown keys {sorted(unknown)}; "
                f"use {{'ego': spec, 'opponent': spec}} or one spec with keys {_SPEC_KEYS}"
            )
        sub = spec.get(agent)
        if sub is None:
            return {}, f"lattice.{agent}"
        if not isinstance(sub, Mapping):
            raise ValueError(f"lattice.{agent} must be a mapping, got {type(sub).__name__}")
        return sub, f"lattice.{agent}"
    return spec, "lattice"


def build_lattice(cfg: ScenarioConfig, agent: str, spec: Any = None) -> np.ndarray:
    """The lattice of ``agent``'s strategies, shape (K, 6), strategy units.

    Args:
        cfg: the scenario (the agent's route and strategy box).
        agent: ``"ego"`` or ``"opponent"``.
        spec: the lattice specification (module docstring); ``None`` for the default.

    Raises:
        ValueError: an unknown key or a value outside the agent's strategy box
            (the message names the dotted path, e.g. ``lattice.ego.v_c[2]``).
    """
    sub, path = _agent_spec(spec, agent)
    unknown = set(sub) - set(_SPEC_KEYS)
    if unknown:
        raise ValueError(f"{path}: unknown keys {sorted(unknown)}; expected some of {_SPEC_KEYS}")
    box = cfg.box(agent)
    wp = _waypoints(sub.get("waypoints"), cfg, agent, f"{path}.waypoints")
    v_c = _values(sub.get("v_c"), box.v_c.low, box.v_c.high, DEFAULT_V_C, f"{path}.v_c", "m/s")
    tau = _values(sub.get("tau"), box.tau.low, box.tau.high, DEFAULT_TAU, f"{path}.tau", "s")
    R = cfg.road.R
    rows = [
        (w[0], w[1] + R, w[2], w[3] + R, v, t)
        for w, v, t in itertools.product(wp.tolist(), v_c.tolist(), tau.tolist())
    ]
    return np.asarray(rows, dtype=np.float64)
