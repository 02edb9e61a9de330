"""Both players' payoffs for N ego strategies against M opponent strategies (eqs. 6-16).

:func:`payoff_matrix` is the one function the environment and the solver call
(the solver's searches call :func:`payoff_against`, its values for one player only).
It takes two batches of rolled-out trajectories and returns every term of each
player's payoff as named (N, M) arrays:

- ``I_safe`` (eq. 9, **[choice]** the *worst* instant: ``exp(-min_t GTC / G_crit)``,
  the minimum taken over the interaction window ``[t_min, t_max]`` of eq. 9,
  **[choice]** the instants when both vehicles occupy the conflict zone:
  oncoming cars passing each other on their own lanes, 1.6 m apart (also a car
  waiting at its stop line beside one crossing the box), do not interact;
  ``min_gtc`` is ``NO_INTERACTION_GTC`` (100 m) when the window is empty),
- ``I_eff`` (eq. 6, ``|V_max - mean_t v| / V_max``),
- ``safety_zone``: the player's own elliptic safety zone (eqs. 10-12) against the
  other vehicle's box vertices, the largest ``1 - lhs(eq. 11)`` over the horizon;
  **[choice]** stretched by ``TTC * v`` ahead of the centre only, with semi-axis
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

import os
from dataclasses import dataclass, fields

import numpy as np

from gtp_env.config import ScenarioConfig, VehicleConfig
from gtp_env.geometry import (
    box_corners,
    ellipse_value,
    gap_to_collision_poses,
    rear_semi_axis,
)
from gtp_env.geometry.frames import APPROACH_ANGLE
from gtp_env.kernels.own_terms import own_terms
from gtp_env.kernels.pair import pair_terms_compiled
from gtp_env.model.rollout import Trajectory

NO_INTERACTION_GTC = 100.0
"""Gap reported when the vehicles never occupy the conflict zone in the horizon [m]."""
PAIR_CHUNK_ELEMENTS = 1 << 21
"""Pose pairs processed per chunk of ego rows (bounds the memory of the pair pass)."""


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
    v: np.ndarray, max_abs_kappa: np.ndarray, feasible: np.ndarray, vehicle: VehicleConfig,
    cfg: ScenarioConfig,
) -> np.ndarray:  # fmt: skip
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
            traj.xc, traj.yc, traj.thetac, D, float(d), veh.length, veh.width,
            road.lane_width, road.R, traj.route, APPROACH_ANGLE[traj.approach],
        )  # fmt: skip
        # the per-trajectory vectors of the assembly, stacked for one spread (N,) -> (N, M)
        rows = np.empty((5, len(traj)))
        rows[0] = lane
        np.maximum(rows[0], 0.0, out=rows[0])
        rows[1] = off
        rows[1] /= cfg.payoff.off_road_scale
        rows[2] = traj.max_abs_kappa / veh.kappa_max - 1.0
        np.maximum(rows[2], 0.0, out=rows[2])
        rows[3] = ~traj.feasible
        rows[4] = efficiency(traj, safety.v_max)
        hit = {
            "rows": rows,
            "lane_boundary": rows[0],
            "off_road": rows[1],
            "curvature_excess": rows[2],
            "infeasible": ~traj.feasible,
            "in_zone": in_zone,
            "D": D,
            "d": d,
            "cos": cos_w,
            "sin": sin_w,
            "i_eff": rows[4],
        }
        traj.cache[key] = hit
    return hit


def own_violations(traj: Trajectory, cfg: ScenarioConfig) -> dict[str, np.ndarray]:
    """Constraint terms that depend on one trajectory only, each of shape (N,).

    ``lane_boundary`` (eq. 11 with the closest points of the lane edges, positive
    part), ``off_road`` (largest distance of a corner to the drivable area /
    ``payoff.off_road_scale``), ``curvature_excess`` and ``infeasible``.
    """
    own = _own(traj, cfg)
    return {k: own[k] for k in ("lane_boundary", "off_road", "curvature_excess", "infeasible")}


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
            ego.x, ego.y, own_e["cos"], own_e["sin"], De, in_e, opp.x, opp.y, own_o["cos"],
            own_o["sin"], Do, in_o, ve.length, ve.width, vo.length, vo.width, float(de),
            float(do), rear_e, rear_o, NO_INTERACTION_GTC,
        )  # fmt: skip
    return _pair_terms_numpy(ego, opp, De, float(de), rear_e, in_e, Do, float(do), rear_o, in_o)


def _zone_violation(
    near: np.ndarray, lo: int, corners: np.ndarray, owner: Trajectory, D: np.ndarray,
    d: float, rear: float, *, ego_rows: bool,
) -> np.ndarray:  # fmt: skip
    """Positive part of the largest ellipse value (eq. 11) per pair of a chunk, (n_c, M).

    ``near`` (n_c, M, T) marks the instants where a vertex can be inside; ``owner`` is the
    player whose ellipse it is (``ego_rows``: the ego, indexed by the chunk's rows from
    ``lo``), ``corners`` the other player's box vertices (., T, 4, 2).
    """
    i, j, k = np.nonzero(near)
    if not i.size:
        return np.zeros(near.shape[:2])
    gi = i + lo
    own, other = (gi, j) if ego_rows else (j, gi)
    val = ellipse_value(
        corners[other, k], owner.x[own, k], owner.y[own, k], owner.theta[own, k], D[own, k], d,
        semi_major_rear=rear,
    ).max(axis=-1)  # fmt: skip
    buf = np.zeros(near.shape)
    buf[i, j, k] = val
    return np.maximum(buf.max(axis=2), 0.0)


def _pair_terms_numpy(
    ego: Trajectory, opp: Trajectory, De: np.ndarray, de: float, rear_e: float,
    in_e: np.ndarray, Do: np.ndarray, do: float, rear_o: float, in_o: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Numpy path of :func:`_pair_terms` (the reference the compiled kernel is tested on)."""
    n, m, T = len(ego), len(opp), ego.t.shape[0]
    ve, vo = ego.vehicle, opp.vehicle
    r_e = 0.5 * np.hypot(ve.length, ve.width)  # circumradius [m]
    r_o = 0.5 * np.hypot(vo.length, vo.width)
    w_half = 0.5 * (ve.width + vo.width)  # inscribed radii sum [m]
    lb_r = min(0.5 * max(ve.length, ve.width) + r_o, 0.5 * max(vo.length, vo.width) + r_e)
    ce, se = np.cos(ego.theta), np.sin(ego.theta)
    co, so = np.cos(opp.theta), np.sin(opp.theta)
    corners_e = box_corners(ego.x, ego.y, ego.theta, ve.length, ve.width)  # (N, T, 4, 2)
    corners_o = box_corners(opp.x, opp.y, opp.theta, vo.length, vo.width)  # (M, T, 4, 2)
    reach_e2 = (De + r_o) ** 2  # ellipse reach (semi-major + circumradius)^2, (N, T)
    reach_o2 = (Do + r_e) ** 2  # (M, T)

    min_gtc = np.empty((n, m))
    arg_gtc = np.empty((n, m), dtype=np.int64)
    zone_e = np.zeros((n, m))
    zone_o = np.zeros((n, m))
    collision = np.zeros((n, m), dtype=bool)

    def gtc_at(i, j, k):
        return gap_to_collision_poses(
            ego.x[i, k], ego.y[i, k], ce[i, k], se[i, k], ve.length, ve.width,
            opp.x[j, k], opp.y[j, k], co[j, k], so[j, k], vo.length, vo.width,
        )  # fmt: skip

    rows = max(1, PAIR_CHUNK_ELEMENTS // max(1, m * T))
    for lo in range(0, n, rows):
        hi = min(n, lo + rows)
        sl = slice(lo, hi)
        dx = ego.x[sl, None, :] - opp.x[None, :, :]  # (n_c, M, T)
        dy = ego.y[sl, None, :] - opp.y[None, :, :]
        d2 = dx * dx
        d2 += dy * dy
        window = in_e[sl, None, :] & in_o[None, :, :]

        # -- GTC (eqs. 7-8) over the interaction window (both in the zone), exact only where it can
        # hold the minimum: GTC <= box distance <= d - w_half (inscribed circles), and, as one
        # of each box's two face normals is within 45 degrees of the centre line,
        # GTC >= d / sqrt(2) - lb_r
        d_win = np.where(window, d2, np.inf).min(axis=2)  # (n_c, M)
        cut = np.sqrt(2.0) * (np.maximum(np.sqrt(d_win) - w_half, 0.0) + lb_r)
        i, j, k = np.nonzero(window & (d2 <= (cut * cut)[:, :, None]))
        gtc = np.full(d2.shape, np.inf)
        gtc[i, j, k] = gtc_at(i + lo, j, k)
        arg = gtc.argmin(axis=2)
        best = np.take_along_axis(gtc, arg[:, :, None], axis=2)[:, :, 0]
        empty = ~np.isfinite(best)
        best[empty], arg[empty] = NO_INTERACTION_GTC, 0
        min_gtc[sl], arg_gtc[sl] = best, arg
        # -- collision at any instant: boxes can only touch within both circumradii
        i, j, k = np.nonzero(d2 < (r_e + r_o) ** 2)
        hit = np.zeros(d2.shape, dtype=bool)
        hit[i, j, k] = gtc_at(i + lo, j, k) <= 0.0
        collision[sl] = hit.any(axis=2)

        # -- each player's safety zone against the other's vertices (eqs. 10-12)
        near_e, near_o = d2 <= reach_e2[sl, None, :], d2 <= reach_o2[None, :, :]
        zone_e[sl] = _zone_violation(near_e, lo, corners_o, ego, De, de, rear_e, ego_rows=True)
        zone_o[sl] = _zone_violation(near_o, lo, corners_e, opp, Do, do, rear_o, ego_rows=False)
    return min_gtc, arg_gtc, zone_e, zone_o, collision


# --------------------------------------------------------------------------- #
# Assembly (eqs. 13, 15, 16)
# --------------------------------------------------------------------------- #


def _player_terms(
    own: dict[str, np.ndarray],
    i_safe: np.ndarray,
    zone: np.ndarray,
    cfg: ScenarioConfig,
    axis: int,
) -> tuple[np.ndarray, ...]:
    """One player's (N, M) terms ``lane, off, curv, eff, infeasible, C, penalty, f``
    (eqs. 13, 16); ``axis`` 0 for the ego's rows, 1 for the opponent's."""
    n, m = i_safe.shape
    rows = own["rows"]  # lane_boundary, off_road, curvature_excess, infeasible, I_eff
    if axis == 0:
        spread = np.repeat(rows[:, :, None], m, axis=2)  # (5, N, M)
    else:
        spread = np.repeat(rows[:, None, :], n, axis=1)
    lane, off, curv, eff = spread[0], spread[1], spread[2], spread[4]
    infeasible = spread[3] > 0.5
    pay = cfg.payoff
    C = np.maximum(np.maximum(zone, lane), np.maximum(off, curv))
    C[infeasible] = np.maximum(C[infeasible], pay.infeasible_violation)
    penalty = pay.penalty_lambda * np.maximum(C, 0.0)  # eq. 16
    f = pay.w_safe * i_safe + pay.w_eff * eff  # eq. 13
    return lane, off, curv, eff, infeasible, C, penalty, f


def _player_payoff(
    own: dict[str, np.ndarray],
    i_safe: np.ndarray,
    zone: np.ndarray,
    cfg: ScenarioConfig,
    axis: int,
) -> PlayerPayoff:
    """Assemble one player's (N, M) terms; ``axis`` 0 for the ego's rows, 1 for the opponent's."""
    lane, off, curv, eff, infeasible, C, penalty, f = _player_terms(own, i_safe, zone, cfg, axis)
    return PlayerPayoff(
        Q=f + penalty, f=f, penalty=penalty, C=C, I_safe=i_safe, I_eff=eff,
        safety_zone=zone, lane_boundary=lane, off_road=off, curvature_excess=curv,
        infeasible=infeasible,
    )  # fmt: skip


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
    i_safe = np.exp(-min_gtc / cfg.safety.g_crit)  # eq. 9
    if agent == "ego":
        *_, penalty, f = _player_terms(_own(ego, cfg), i_safe, zone_e, cfg, axis=0)
        return (f + penalty)[:, 0]
    *_, penalty, f = _player_terms(_own(opp, cfg), i_safe, zone_o, cfg, axis=1)
    return (f + penalty)[0, :]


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
    i_safe = np.exp(-min_gtc / cfg.safety.g_crit)  # eq. 9, worst instant of the interaction
    own_e, own_o = _own(ego, cfg), _own(opp, cfg)
    ego_pay = _player_payoff(own_e, i_safe, zone_e, cfg, axis=0)
    opp_pay = _player_payoff(own_o, i_safe, zone_o, cfg, axis=1)
    return Payoffs(
        ego=ego_pay, opponent=opp_pay, min_gtc=min_gtc,
        t_min_gtc=np.where(min_gtc < NO_INTERACTION_GTC, ego.t[arg], np.nan),
        collision=collision,
    )  # fmt: skip
