"""Both players' payoffs for N ego strategies against M opponent strategies (eqs. 6-16).

:func:`payoff_matrix` is the one function the environment and the solver call
(the solver's searches call :func:`payoff_against`, its values for one player only).
It takes two batches of rolled-out trajectories and returns every term of each
player's payoff as named (N, M) arrays:

- ``I_safe`` (eq. 9, **[choice: isafe-worst-instant]** the *worst* instant:
  ``exp(-min_t GTC / G_crit)``, the minimum taken over the interaction window
  ``[t_min, t_max]`` of eq. 9, **[choice: isafe-window]** the instants when both
  vehicles occupy the conflict zone:
  oncoming cars passing each other on their own lanes, 1.6 m apart (also a car
  waiting at its stop line beside one crossing the box), do not interact;
  ``min_gtc`` is ``NO_INTERACTION_GTC`` (100 m) when the window is empty),
- ``I_eff`` (eq. 6, ``|V_max - mean_t v| / V_max``),
- ``safety_zone``: the player's own elliptic safety zone (eqs. 10-12) against the
  other vehicle's box vertices, the largest ``1 - lhs(eq. 11)`` over the horizon;
  **[choice: rear-semi-axis]** stretched by ``TTC * v`` ahead of the centre only, with
  semi-axis
  ``L_v/2 + d_safe`` behind it (:func:`gtp_env.geometry.rear_semi_axis`),
- ``lane_boundary``: the same ellipse test against the closest points of its own
  lane's edges on the approach and exit arms,
- ``off_road``: inside the box, how far a corner leaves the drivable area
  [m] / ``payoff.off_road_scale``,
- ``curvature_excess``: ``max(0, max|kappa| / kappa_max - 1)``,
- ``infeasible``: the path could not be built (C = ``payoff.infeasible_violation``),
- ``C`` (the largest of these), ``penalty`` = ``lambda * max(C, 0)`` (eq. 16),
  ``f`` = ``w1 I_safe + w2 I_eff`` (eq. 13), ``Q`` = ``f + penalty`` (eq. 15),

plus the shared ``min_gtc`` [m], ``t_min_gtc`` [s] (first instant of the
minimum, so the impact time when they collide; NaN when they never interact)
and ``collision`` (GTC = 0 at any instant).
Violations are reported as their positive part (0 = satisfied): the penalty
only sees that part, and it lets the pair computation skip instants that
cannot violate.

Speed: the pair terms (GTC, both ellipses) need all N x M x T pose pairs. The
default kernel is compiled (:mod:`gtp_env.kernels.pair`); in the numpy path a
cheap centre-distance pass bounds each term (inscribed circles and the
45-degree face-normal bound for the GTC, semi-major axis plus circumradius for
the ellipses); the
exact SAT and ellipse kernels then run only on the instants that can matter.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from gtp_env.config import ScenarioConfig, VehicleConfig
from gtp_env.geometry import (
    rear_semi_axis,
)
from gtp_env.geometry.frames import APPROACH_ANGLE, intersection_centre
from gtp_env.kernels import assembly, respond
from gtp_env.kernels import step as kernels
from gtp_env.kernels.own_terms import ROUTE_CODE, own_terms
from gtp_env.kernels.pair import pair_terms_compiled
from gtp_env.model.pair_reference import NO_INTERACTION_GTC, pair_terms_numpy
from gtp_env.model.paths import PathBatch
from gtp_env.model.rollout import BRAKE_MARGIN, DS, STOP_REACH, Trajectory, stop_position


@dataclass(frozen=True)
class PlayerPayoff:
    """One player's payoff terms, each of shape (N, M) (see the module docstring)."""

    Q: np.ndarray
    f: np.ndarray
    penalty: np.ndarray
    C: np.ndarray
    I_safe: np.ndarray
    I_eff: np.ndarray
    safety_zone: np.ndarray
    lane_boundary: np.ndarray
    off_road: np.ndarray
    curvature_excess: np.ndarray
    infeasible: np.ndarray

    def at(self, i: int, j: int) -> dict[str, float]:
        """Every term of pair (i, j) as Python scalars."""
        out: dict[str, float] = {}
        for name in _PLAYER_TERMS:
            val = getattr(self, name)[i, j]
            out[name] = bool(val) if name == "infeasible" else float(val)
        return out


_PLAYER_TERMS = tuple(f.name for f in fields(PlayerPayoff))


@dataclass(frozen=True)
class Payoffs:
    """Payoffs of N ego strategies against M opponent strategies."""

    ego: PlayerPayoff
    opponent: PlayerPayoff
    min_gtc: np.ndarray
    """Smallest gap to collision over the interaction window [m], (N, M)."""
    t_min_gtc: np.ndarray
    """First instant the smallest gap is reached [s] (NaN without interaction), (N, M)."""
    collision: np.ndarray
    """True where the boxes touch or overlap at some instant (GTC = 0), (N, M)."""

    @property
    def shape(self) -> tuple[int, int]:
        return self.min_gtc.shape

    def player(self, agent: str) -> PlayerPayoff:
        return self.ego if agent == "ego" else self.opponent

    def terms(self, agent: str, i: int = 0, j: int = 0) -> dict[str, float]:
        """All terms of pair (i, j) for ``agent``, with the shared ones, as Python scalars."""
        out = self.player(agent).at(i, j)
        out["min_gtc"] = float(self.min_gtc[i, j])
        out["t_min_gtc"] = float(self.t_min_gtc[i, j])
        out["collision"] = bool(self.collision[i, j])
        return out


# --------------------------------------------------------------------------- #
# Own-trajectory terms (one value per trajectory)
# --------------------------------------------------------------------------- #


def efficiency(traj: Trajectory, v_max: float) -> np.ndarray:
    """I_eff of eq. 6, ``|V_max - mean_t v(t)| / V_max``, shape (N,)."""
    return speed_efficiency(traj.v, v_max)


def speed_efficiency(v: np.ndarray, v_max: float) -> np.ndarray:
    """I_eff of eq. 6 from speed profiles ``v`` (N, T) [m/s], shape (N,)."""
    # np.add.reduce / T is what v.mean(axis=1) computes, minus its Python overhead
    return np.abs(v_max - np.add.reduce(v, axis=1) / v.shape[1]) / v_max


def payoff_lower_bound(
    v: np.ndarray,
    max_abs_kappa: np.ndarray,
    feasible: np.ndarray,
    vehicle: VehicleConfig,
    cfg: ScenarioConfig,
) -> np.ndarray:
    """A lower bound of a player's Q (eq. 15) from its speed profiles and paths alone,
    against any other player: ``w_eff I_eff + lambda * max(curvature excess, infeasible
    violation)``, shape (N,).

    Q adds the non-negative terms left out (``w_safe I_safe`` and, inside the penalty's
    max, the safety-zone, lane and off-road violations), with the same floating-point
    operations on the same values otherwise, so ``Q >= bound`` holds exactly (rounding is
    monotone). The solver's searches skip sampling and pair terms for a move whose bound
    already reaches the payoff it must beat.

    Args:
        v: speed profiles (N, T) [m/s]; max_abs_kappa: (N,) [1/m]; feasible: (N,) bool.
        vehicle: the player's vehicle (``kappa_max``); cfg: the scenario.
    """
    pay = cfg.payoff
    curv = np.maximum(max_abs_kappa / vehicle.kappa_max - 1.0, 0.0)
    worst = np.where(feasible, curv, np.maximum(curv, pay.infeasible_violation))
    return pay.w_eff * speed_efficiency(v, cfg.safety.v_max) + pay.penalty_lambda * worst


def _own(traj: Trajectory, cfg: ScenarioConfig) -> dict[str, np.ndarray]:
    """Own-trajectory terms, computed once per trajectory and configuration (cached)."""
    key = (cfg.road, cfg.safety, cfg.payoff)
    hit = traj.cache.get(key)
    if hit is None:
        veh, road, safety = traj.vehicle, cfg.road, cfg.safety
        # eq. 12 as in safety_zone_axes (the speeds of a rollout are finite and >= 0)
        D = safety.ttc * traj.v
        D += 0.5 * veh.length
        d = 0.5 * veh.width + safety.d_safe
        lane, off, in_zone, cos_w, sin_w = own_terms(
            traj.xc,
            traj.yc,
            traj.thetac,
            D,
            float(d),
            veh.length,
            veh.width,
            road.lane_width,
            road.R,
            traj.route,
            APPROACH_ANGLE[traj.approach],
        )
        # the per-trajectory terms of the assembly (gtp_env.kernels.assembly.OWN_ROWS)
        rows = np.empty((len(assembly.OWN_ROWS), len(traj)))
        lane_row, off_row, curv_row = (
            rows[assembly.LANE],
            rows[assembly.OFF_ROAD],
            rows[assembly.CURVATURE],
        )
        lane_row[:] = lane
        np.maximum(lane_row, 0.0, out=lane_row)
        off_row[:] = off
        off_row /= cfg.payoff.off_road_scale
        curv_row[:] = traj.max_abs_kappa / veh.kappa_max - 1.0
        np.maximum(curv_row, 0.0, out=curv_row)
        rows[assembly.INFEASIBLE] = ~traj.feasible
        rows[assembly.I_EFF] = efficiency(traj, safety.v_max)
        hit = {
            "rows": rows,
            "lane_boundary": lane_row,
            "off_road": off_row,
            "curvature_excess": curv_row,
            "infeasible": ~traj.feasible,
            "in_zone": in_zone,
            "D": D,
            "d": d,
            "cos": cos_w,
            "sin": sin_w,
            "i_eff": rows[assembly.I_EFF],
        }
        traj.cache[key] = hit
    return hit


def in_conflict_zone(traj: Trajectory, cfg: ScenarioConfig) -> np.ndarray:
    """(N, T) bool: a corner of the vehicle's box lies in the conflict zone (the box).

    The box is a square centred on the intersection, so the canonical-frame test holds
    in the world frame too.
    """
    return _own(traj, cfg)["in_zone"]


# --------------------------------------------------------------------------- #
# Pair terms (one value per ego x opponent pair)
# --------------------------------------------------------------------------- #


def _pair_terms(
    ego: Trajectory, opp: Trajectory, cfg: ScenarioConfig, kernel: str | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """min GTC over the interaction window, its first instant index, both safety-zone
    violations and the collision flag, each (N, M).

    ``kernel``: ``"compiled"`` (numba, the default when available) or ``"numpy"``;
    the environment variable ``GTP_UDRIVE_KERNEL`` sets the default.
    """
    kernel = kernel or os.environ.get("GTP_UDRIVE_KERNEL") or "compiled"
    if kernel not in ("compiled", "numpy"):
        raise ValueError(f"kernel must be 'compiled' or 'numpy', got {kernel!r}")
    ve, vo, safety = ego.vehicle, opp.vehicle, cfg.safety
    own_e, own_o = _own(ego, cfg), _own(opp, cfg)
    De, de, in_e = own_e["D"], own_e["d"], own_e["in_zone"]
    Do, do, in_o = own_o["D"], own_o["d"], own_o["in_zone"]
    rear_e = rear_semi_axis(ve.length, safety.d_safe)
    rear_o = rear_semi_axis(vo.length, safety.d_safe)
    if kernel == "compiled":
        return pair_terms_compiled(
            ego.x,
            ego.y,
            own_e["cos"],
            own_e["sin"],
            De,
            in_e,
            opp.x,
            opp.y,
            own_o["cos"],
            own_o["sin"],
            Do,
            in_o,
            ve.length,
            ve.width,
            vo.length,
            vo.width,
            float(de),
            float(do),
            rear_e,
            rear_o,
            NO_INTERACTION_GTC,
        )
    return pair_terms_numpy(ego, opp, De, float(de), rear_e, in_e, Do, float(do), rear_o, in_o)


# --------------------------------------------------------------------------- #
# Assembly (eqs. 9, 13, 15, 16)
# --------------------------------------------------------------------------- #


def safety_indicator(min_gtc: np.ndarray | float, g_crit: float) -> np.ndarray:
    """I_safe of eq. 9 from the smallest gap to collision [m] over the interaction window,
    ``exp(-min_gtc / G_crit)`` (**[choice: isafe-worst-instant]**, module docstring).

    The one copy of eq. 9: :func:`payoff_matrix`, :func:`payoff_against` and the
    payoff of executed tracks (:class:`ExecutedPayoff`) all call it.
    """
    return np.exp(-min_gtc / g_crit)


def assembly_weights(cfg: ScenarioConfig) -> np.ndarray:
    """The weights of the assembly (:data:`gtp_env.kernels.assembly.WEIGHTS`) of ``cfg``."""
    pay = cfg.payoff
    values = {
        "w_safe": pay.w_safe,
        "w_eff": pay.w_eff,
        "penalty_lambda": pay.penalty_lambda,
        "infeasible_violation": pay.infeasible_violation,
    }
    return np.array([values[k] for k in assembly.WEIGHTS], dtype=np.float64)


def _assembled(
    own: dict[str, np.ndarray],
    i_safe: np.ndarray,
    zone: np.ndarray,
    cfg: ScenarioConfig,
    axis: int,
) -> np.ndarray:
    """``C, penalty, f, Q`` (4, N, M) of one player by the one assembly
    (:func:`gtp_env.kernels.assembly.assemble`); ``axis`` 0 for the ego's rows, 1 for the
    opponent's."""
    out = np.empty((len(assembly.OUT_ROWS), *zone.shape))
    assembly.assemble_player(
        np.ascontiguousarray(zone),
        own["rows"],
        np.ascontiguousarray(i_safe),
        assembly_weights(cfg),
        axis == 0,
        out,
    )
    return out


def _player_payoff(
    own: dict[str, np.ndarray],
    i_safe: np.ndarray,
    zone: np.ndarray,
    cfg: ScenarioConfig,
    axis: int,
) -> PlayerPayoff:
    """Assemble one player's (N, M) terms; ``axis`` 0 for the ego's rows, 1 for the opponent's."""
    n, m = i_safe.shape
    rows = own["rows"]  # gtp_env.kernels.assembly.OWN_ROWS
    if axis == 0:
        spread = np.repeat(rows[:, :, None], m, axis=2)  # (5, N, M)
    else:
        spread = np.repeat(rows[:, None, :], n, axis=1)
    C, penalty, f, Q = _assembled(own, i_safe, zone, cfg, axis)
    return PlayerPayoff(
        Q=Q,
        f=f,
        penalty=penalty,
        C=C,
        I_safe=i_safe,
        I_eff=spread[assembly.I_EFF],
        safety_zone=zone,
        lane_boundary=spread[assembly.LANE],
        off_road=spread[assembly.OFF_ROAD],
        curvature_excess=spread[assembly.CURVATURE],
        infeasible=spread[assembly.INFEASIBLE] > 0.5,
    )


def _same_grid(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two time grids are the same (rollouts share one array per grid:
    :func:`gtp_env.model.rollout.time_grid`, so the comparison is usually free)."""
    return a is b or (a.shape == b.shape and bool(np.allclose(a, b)))


def _check_grids(ego: Trajectory, opp: Trajectory) -> None:
    if not _same_grid(ego.t, opp.t):
        raise ValueError(
            f"ego and opponent trajectories must share one time grid, got {ego.t.shape[0]} and "
            f"{opp.t.shape[0]} instants"
        )


def payoff_against(
    agent: str, own: Trajectory, other: Trajectory, cfg: ScenarioConfig
) -> np.ndarray:
    """Q (eq. 15) of ``agent``'s N trajectories against the other player's one, shape (N,):
    the values of ``payoff_matrix(...).player(agent).Q`` (the same operations on the same
    arrays), without the other player's terms (the solver's searches need only these)."""
    ego, opp = (own, other) if agent == "ego" else (other, own)
    _check_grids(ego, opp)
    min_gtc, _, zone_e, zone_o, _ = _pair_terms(ego, opp, cfg)
    i_safe = safety_indicator(min_gtc, cfg.safety.g_crit)
    if agent == "ego":
        return _assembled(_own(ego, cfg), i_safe, zone_e, cfg, axis=0)[assembly.Q_ROW, :, 0]
    return _assembled(_own(opp, cfg), i_safe, zone_o, cfg, axis=1)[assembly.Q_ROW, 0, :]


def respond_params(cfg: ScenarioConfig, agent: str) -> np.ndarray:
    """The constants of ``agent``'s :func:`strategy_payoffs_against` in ``cfg``
    (:data:`gtp_env.kernels.respond.PARAMS`; a solver computes them once per scene)."""
    player, pay, safety, road = cfg.player(agent), cfg.payoff, cfg.safety, cfg.road
    veh = player.vehicle
    phi = APPROACH_ANGLE[player.approach]
    cx, cy = intersection_centre(road.lane_width, road.R)
    values = {
        "a_max": veh.a_max,
        "b_max": veh.b_max,
        "b_plan": BRAKE_MARGIN * veh.b_max,
        "a_lat": veh.a_lat_max,
        "dt": cfg.time.dt,
        "ds": DS,
        "s_stop": stop_position(veh),
        "stop_reach": STOP_REACH,
        "kappa_max": veh.kappa_max,
        "w_eff": pay.w_eff,
        "penalty_lambda": pay.penalty_lambda,
        "infeasible_violation": pay.infeasible_violation,
        "v_max": safety.v_max,
        "ttc": safety.ttc,
        "half_length": 0.5 * veh.length,
        "length": veh.length,
        "width": veh.width,
        "d": 0.5 * veh.width + safety.d_safe,
        "lane_width": road.lane_width,
        "R": road.R,
        "phi": phi,
        "cos_phi": math.cos(phi),
        "sin_phi": math.sin(phi),
        "cx": cx,
        "cy": cy,
        "off_road_scale": pay.off_road_scale,
    }
    return np.array([float(values[k]) for k in respond.PARAMS])


def pair_sizes_against(
    agent: str, other: Trajectory, other_d: float, cfg: ScenarioConfig
) -> tuple[float, ...]:
    """The size arguments of the pair kernel
    (:func:`gtp_env.kernels.pair.pair_terms_compiled`) for ``agent``'s rows against the
    other player's trajectory, ego first: both bodies' length and width, the semi-minor
    axes ``de``, ``do`` and the rear semi-axes of both safety zones [m]. ``other_d``: the
    other trajectory's semi-minor axis [m] (``_own(other, cfg)["d"]``, which the callers
    have already computed)."""
    veh, oveh, safety = cfg.player(agent).vehicle, other.vehicle, cfg.safety
    mine = (veh.length, veh.width, 0.5 * veh.width + safety.d_safe)
    theirs = (oveh.length, oveh.width, float(other_d))
    mine += (rear_semi_axis(veh.length, safety.d_safe),)
    theirs += (rear_semi_axis(oveh.length, safety.d_safe),)
    e, o = (mine, theirs) if agent == "ego" else (theirs, mine)
    return e[0], e[1], o[0], o[1], e[2], o[2], e[3], o[3]


def strategy_payoffs_against(
    agent: str,
    paths: PathBatch,
    v_c: np.ndarray,
    tau: np.ndarray,
    s0: float,
    v0: float,
    other: Trajectory,
    cfg: ScenarioConfig,
    above: np.ndarray | None = None,
    params: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Q (eq. 15) of ``agent``'s N strategies against the other player's one trajectory,
    from their paths and speed plans: :func:`payoff_against` of their rollouts from
    ``(s0, v0)``, to the last bit, without building the trajectories of rows that
    cannot matter (the solver's searches; :mod:`gtp_env.kernels.respond`).

    Args:
        agent: the player; paths: its N paths; v_c, tau: (N,) cruise speeds [m/s] and
            waits [s]; s0, v0: its arc length [m] and speed [m/s] now.
        other: the other player's one trajectory (on the scenario's time grid).
        above: (N,) a row whose lower bound of Q (:func:`payoff_lower_bound`) reaches its
            entry gets the bound instead of Q (then both are ``>= above``); None: Q for all.
        params: :func:`respond_params` of ``(cfg, agent)``, if already computed.

    Returns:
        ``(q, exact)``, (N,) each: Q, or the bound where ``exact`` is False.
    """
    n = len(paths)
    params = respond_params(cfg, agent) if params is None else params
    above = np.full(n, np.inf) if above is None else np.ascontiguousarray(above, dtype=np.float64)
    f = np.ascontiguousarray
    bound, kept, own = respond.plan_own(
        paths.packed,
        f(paths.s_end, dtype=np.float64),
        f(paths.feasible, dtype=np.bool_),
        f(paths.max_abs_kappa, dtype=np.float64),
        np.full(n, float(s0)),
        np.full(n, float(v0)),
        f(v_c, dtype=np.float64),
        f(tau, dtype=np.float64),
        above,
        params,
        ROUTE_CODE[cfg.player(agent).route],
        cfg.time.n_steps,
    )
    exact = np.zeros(n, dtype=bool)
    exact[kept] = True
    if not kept.size:
        return bound, exact
    other_own = _own(other, cfg)
    mine = (own["x"], own["y"], own["cos"], own["sin"], own["D"], own["in_zone"])
    theirs = (other.x, other.y, other_own["cos"], other_own["sin"], other_own["D"])
    theirs += (other_own["in_zone"],)
    first, second = (mine, theirs) if agent == "ego" else (theirs, mine)  # the kernel: ego first
    min_gtc, _, zone_e, zone_o, _ = pair_terms_compiled(
        *first, *second, *pair_sizes_against(agent, other, other_own["d"], cfg), NO_INTERACTION_GTC
    )
    zone = zone_e if agent == "ego" else zone_o
    m = kept.size
    i_safe = safety_indicator(min_gtc.reshape(m, 1), cfg.safety.g_crit)  # eq. 9
    out = np.empty((len(assembly.OUT_ROWS), m, 1))
    assembly.assemble_player(
        f(zone.reshape(m, 1)), own["rows"], f(i_safe), assembly_weights(cfg), True, out
    )
    bound[kept] = out[assembly.Q_ROW, :, 0]
    return bound, exact


def payoff_matrix(
    ego: Trajectory, opp: Trajectory, cfg: ScenarioConfig, kernel: str | None = None
) -> Payoffs:
    """Both players' payoffs for every pair of N ego and M opponent trajectories.

    Args:
        ego: N rolled-out ego trajectories.
        opp: M rolled-out opponent trajectories on the same time grid.
        cfg: the scenario (Table I, payoff weights).
        kernel: pair-term kernel, ``"compiled"`` (numba) or ``"numpy"`` (default: compiled).

    Returns:
        :class:`Payoffs` with (N, M) arrays.
    """
    _check_grids(ego, opp)
    min_gtc, arg, zone_e, zone_o, collision = _pair_terms(ego, opp, cfg, kernel)
    i_safe = safety_indicator(min_gtc, cfg.safety.g_crit)
    own_e, own_o = _own(ego, cfg), _own(opp, cfg)
    ego_pay = _player_payoff(own_e, i_safe, zone_e, cfg, axis=0)
    opp_pay = _player_payoff(own_o, i_safe, zone_o, cfg, axis=1)
    return Payoffs(
        ego=ego_pay,
        opponent=opp_pay,
        min_gtc=min_gtc,
        t_min_gtc=np.where(min_gtc < NO_INTERACTION_GTC, ego.t[arg], np.nan),
        collision=collision,
    )


# --------------------------------------------------------------------------- #
# Executed tracks (the environment's rewards)
# --------------------------------------------------------------------------- #


class PayoffTerms(dict):
    """A read-only dict of one agent's payoff terms (``info["payoff_terms"]``).

    **[choice: payoff-terms-copy]** ``copy`` and ``deepcopy`` return the object itself, as for
    :class:`gtp_env.model.scene.Scene`: it cannot change, and stable-baselines3's
    ``DummyVecEnv`` deep-copies every info at every step (a fifth of a one-shot
    step's time). ``dict(terms)`` makes a mutable copy.
    """

    def _read_only(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError("payoff terms are read-only; dict(terms) makes a mutable copy")

    __setitem__ = __delitem__ = __ior__ = _read_only
    update = pop = popitem = setdefault = clear = _read_only

    def __copy__(self) -> PayoffTerms:
        return self

    def __deepcopy__(self, memo: dict) -> PayoffTerms:
        return self

    def __reduce__(self) -> tuple:
        return (PayoffTerms, (dict(self),))


class ExecutedPayoff:
    """Every payoff term of a pair of executed tracks (eqs. 6-16): the environment's
    rewards and ``info["payoff_terms"]``.

    A track is the buffer of one vehicle's executed points, rows
    :data:`gtp_env.kernels.step.ROWS` (:class:`gtp_env.envs.episode.Track` keeps it).
    The terms are those of :func:`payoff_matrix` of the two one-row trajectories (a test
    holds them equal): the pair and own-trajectory kernels are the same, the safety
    indicator is :func:`safety_indicator`, and the assembly the same compiled function
    (:mod:`gtp_env.kernels.assembly`), from the buffers in two compiled calls.

    Args:
        cfg: the scenario.
    """

    def __init__(self, cfg: ScenarioConfig) -> None:
        safety, road, pay = cfg.safety, cfg.road, cfg.payoff
        rows = []
        for agent in ("ego", "opponent"):
            player = cfg.player(agent)
            v = player.vehicle
            values = {
                "length": v.length,
                "width": v.width,
                "kappa_max": v.kappa_max,
                "route": ROUTE_CODE[player.route],
                "ttc": safety.ttc,
                "d_safe": safety.d_safe,
                "v_max": safety.v_max,
                "lane_width": road.lane_width,
                "R": road.R,
                "off_road_scale": pay.off_road_scale,
                "rear": rear_semi_axis(v.length, safety.d_safe),
                "cos_phi": math.cos(APPROACH_ANGLE[player.approach]),
                "sin_phi": math.sin(APPROACH_ANGLE[player.approach]),
            }
            rows.append([values[k] for k in kernels.PLAYER_PARAMS])
        self._player = np.array(rows, dtype=np.float64)
        shared = {"no_interaction": NO_INTERACTION_GTC}
        self._shared = np.array([shared[k] for k in kernels.SHARED_PARAMS], dtype=np.float64)
        self._weights = assembly_weights(cfg)
        self._g_crit = safety.g_crit
        self._dt = cfg.time.dt
        self._path_terms = np.empty((2, 2))
        self._out = np.empty((2, len(kernels.PAIR_PAYOFF_TERMS)))

    def terms(
        self,
        ego: np.ndarray,
        opponent: np.ndarray,
        n: int,
        path_terms: tuple[tuple[bool, float], tuple[bool, float]],
    ) -> dict[str, PayoffTerms]:
        """Each agent's terms, as ``Payoffs.terms(agent)`` of the executed pair.

        Args:
            ego, opponent: the two track buffers (rows :data:`gtp_env.kernels.step.ROWS`).
            n: the number of executed points that count (both tracks have them).
            path_terms: ``(feasible, max_abs_kappa)`` per agent: the path-level terms of
                what each vehicle drives (:func:`path_terms`).

        Returns:
            ``{agent: terms}`` with Python scalars; ``t_min_gtc`` is None (not NaN) when
            the vehicles never interact: infos must compare equal to themselves
            (PettingZoo's and Gymnasium's determinism checks compare them with ``==``).
        """
        pt = self._path_terms
        for p in range(2):
            pt[p, 0], pt[p, 1] = float(path_terms[p][0]), path_terms[p][1]
        out = self._out
        kernels.pair_payoff(ego, opponent, n, pt, self._player, self._shared, out)
        i_safe = float(safety_indicator(out[0, kernels.T_MIN_GTC], self._g_crit))  # eq. 9
        kernels.complete_pair_payoff(out, i_safe, self._weights)  # eqs. 13, 15, 16
        result = {}
        for agent, row in zip(("ego", "opponent"), out.tolist(), strict=True):
            interacting = row[kernels.T_MIN_GTC] < NO_INTERACTION_GTC
            result[agent] = PayoffTerms(
                zip(_TERM_NAMES, row[: len(_TERM_NAMES)], strict=True),
                infeasible=row[kernels.T_INFEASIBLE] > 0.5,
                t_min_gtc=row[kernels.T_ARG_MIN_GTC] * self._dt if interacting else None,
                collision=row[kernels.T_COLLISION] > 0.5,
            )
        return result


def path_terms(path: PathBatch) -> tuple[bool, float]:
    """``(feasible, max_abs_kappa)`` of a one-row path, as :meth:`ExecutedPayoff.terms`
    reads them."""
    return bool(path.feasible[0]), float(path.max_abs_kappa[0])


_TERM_NAMES = kernels.PAIR_PAYOFF_TERMS[: kernels.T_MIN_GTC + 1]
"""Payoff terms read from the kernel's row, in order (``infeasible`` is then replaced by
a bool; ``t_min_gtc`` and ``collision`` are set after)."""
EXECUTED_TERM_NAMES = (*_TERM_NAMES, "t_min_gtc", "collision")
"""The keys of :meth:`ExecutedPayoff.terms`' :class:`PayoffTerms`, in order."""
