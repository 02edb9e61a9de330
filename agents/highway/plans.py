"""Plans the ego can drive exactly: sequences of highway-env actions and their speed profiles.

The agent's plan is a speed profile of our model; highway-env's ego can only
follow it roughly (three meta actions with target speeds 0, 4.5, 9 m/s, or an
acceleration held for a second). A yield plan built from a smooth braking
curve therefore ends where the meta actions take it, often 30 m before the
stop line, and a start from there takes too long for any gap in the traffic
(issue 21's diagnosis). :func:`action_sequences` lists plans that *are*
highway-env actions: every sequence of ``depth`` actions, one per decision,
then pulling away as fast as the actions allow, each with the speed profile
highway-env's own controller gives it:

- :class:`~highway_env.envs.common.action.DiscreteMetaAction`: ``SLOWER`` /
  ``IDLE`` / ``FASTER`` at each decision, the target speed tracked with
  ``dv/dt = (target - v) / TAU_ACC``, integrated as highway-env does (Euler at
  ``simulation_frequency``); the speed index of ``SLOWER`` and ``FASTER``
  comes from the current speed (``MDPVehicle.speed_to_index``), ``IDLE`` keeps
  the target;
- :class:`~highway_env.envs.common.action.ContinuousAction`: an acceleration
  from :data:`ACCEL_LEVELS` held over each decision (clipped so that the
  speed stops at 0 instead of reversing, and at ``v_max`` instead of passing
  it), then ``a_max`` up to ``v_max``.

The shield (:mod:`agents.highway.shield`) checks each of them like any other
candidate; when one is driven, its first action is sent as it is.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from highway_env.envs.common.action import ContinuousAction, DiscreteMetaAction
from highway_env.vehicle.controller import ControlledVehicle

from agents.highway.actuator import decision_period
from agents.highway.shield import Candidate

ACCEL_LEVELS = (-5.0, -3.0, -1.5, 0.0, 1.5, 3.0)
"""Accelerations a continuous-action sequence may hold over a decision [m/s^2]."""
META_DEPTH = 4
"""Decisions of a meta-action sequence before it pulls away (3**4 = 81 sequences)."""
ACCEL_DEPTH = 2
"""Decisions of an acceleration sequence before it pulls away (6**2 = 36 sequences)."""


def _meta_profiles(env: Any, t: np.ndarray, depth: int) -> tuple[list[int], np.ndarray, np.ndarray]:
    """Every meta-action sequence of ``depth`` decisions: first action indices, speeds (N, T)
    [m/s] and distances travelled (N, T) [m] on ``t``."""
    at = env.action_type
    ego = env.vehicle
    speeds = np.asarray(getattr(ego, "target_speeds", at.target_speeds), dtype=np.float64)
    names = at.actions_indexes
    moves = [m for m in ("SLOWER", "IDLE", "FASTER") if m in names]
    seqs = list(itertools.product(moves, repeat=depth))
    dt = 1.0 / float(env.config["simulation_frequency"])
    every = max(int(round(decision_period(env) / dt)), 1)
    n_sim = int(np.ceil(float(t[-1]) / dt)) + 1
    v = np.full(len(seqs), float(ego.speed))
    target = np.full(len(seqs), float(ego.target_speed))
    out = np.empty((len(seqs), n_sim))
    out[:, 0] = v
    lo, hi = speeds[0], speeds[-1]
    for k in range(1, n_sim):
        step = k - 1
        if step % every == 0:
            d = step // every
            idx = np.clip(np.round((v - lo) / (hi - lo) * (speeds.size - 1)), 0, speeds.size - 1)
            for j, seq in enumerate(seqs):
                move = seq[d] if d < depth else "FASTER"
                if move == "FASTER":
                    target[j] = speeds[int(min(idx[j] + 1, speeds.size - 1))]
                elif move == "SLOWER":
                    target[j] = speeds[int(max(idx[j] - 1, 0))]
        v = v + (target - v) / ControlledVehicle.TAU_ACC * dt
        out[:, k] = v
    t_sim = np.arange(n_sim) * dt
    # highway-env moves by the speed before its update (explicit Euler)
    dist = np.concatenate([np.zeros((len(seqs), 1)), np.cumsum(out[:, :-1] * dt, axis=1)], axis=1)
    prof = np.stack([np.interp(t, t_sim, row) for row in out])
    dist = np.stack([np.interp(t, t_sim, row) for row in dist])
    first = [names[s[0]] for s in seqs]
    return first, prof, dist


def _accel_profiles(
    env: Any, t: np.ndarray, depth: int, a_max: float, v_max: float
) -> tuple[list[float], np.ndarray]:
    """Every acceleration sequence of ``depth`` decisions: first accelerations, speeds (N, T)."""
    period = decision_period(env)
    lo, hi = env.action_type.acceleration_range
    levels = [a for a in ACCEL_LEVELS if lo <= a <= hi]
    seqs = list(itertools.product(levels, repeat=depth))
    v0 = float(env.vehicle.speed)
    first, rows = [], []
    for seq in seqs:
        v = np.empty_like(t)
        v_start, a_first = v0, None
        for d in range(depth):
            a = max(seq[d], -v_start / period)  # stop at 0 rather than reverse
            if a > 0.0:  # and never beyond the speed limit (issue 21: -v1 reached 22 m/s)
                a = min(a, max(v_max - v_start, 0.0) / period)
            a_first = a if a_first is None else a_first
            m = (t >= d * period) & (t <= (d + 1) * period)
            v[m] = v_start + a * (t[m] - d * period)
            v_start = v_start + a * period
        tail = t > depth * period
        v[tail] = np.minimum(v_start + a_max * (t[tail] - depth * period), max(v_max, v_start))
        first.append(float(a_first))
        rows.append(v)
    return first, np.stack(rows)


def action_sequences(
    env: Any,
    t: np.ndarray,
    s_ego: float,
    a_max: float,
    v_max: float,
    depth: int | None = None,
) -> list[Candidate]:
    """The ego's action sequences as candidates (``source="sequence"``), their first action kept.

    Args:
        env: the unwrapped highway-env intersection.
        t: the candidates' time grid (T,) [s].
        s_ego: the ego's highway-env arc length [m].
        a_max: acceleration of the pull-away of a continuous-action sequence [m/s^2].
        v_max: its top speed [m/s].
        depth: decisions before the pull-away (default :data:`META_DEPTH` /
            :data:`ACCEL_DEPTH`).

    Returns:
        One :class:`~agents.highway.shield.Candidate` per sequence; its ``first`` is the
        action to send now (a meta-action index, or an acceleration [m/s^2]).
    """
    at = env.action_type
    if isinstance(at, DiscreteMetaAction):
        first, prof, dist = _meta_profiles(env, t, META_DEPTH if depth is None else depth)
    elif isinstance(at, ContinuousAction):
        first, prof = _accel_profiles(env, t, ACCEL_DEPTH if depth is None else depth, a_max, v_max)
        steps = np.cumsum(0.5 * (prof[:, 1:] + prof[:, :-1]) * np.diff(t), axis=1)
        dist = np.concatenate([np.zeros((prof.shape[0], 1)), steps], axis=1)
    else:
        raise TypeError(
            f"unsupported highway-env action type {type(at).__name__}; "
            "expected DiscreteMetaAction or ContinuousAction"
        )
    return [
        Candidate("sequence", t, prof[i], s_ego + dist[i], first=first[i])
        for i in range(prof.shape[0])
    ]
