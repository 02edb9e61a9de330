"""Both players' payoffs for N ego strategies against M opponent strategies (eqs. 6-16).

:func:`payoff_matrix` is the one function the environment and the solver call.
It takes two batches of rolled-out trajectories and returns every term of each
player's payoff as named (N, M) arrays:

- ``I_safe`` (eq. 9, **[choice]** the *worst* instant: ``exp(-min_t GTC / G_crit)``),
- ``I_eff`` (eq. 6, ``|V_max - mean_t v| / V_max``),
- ``safety_zone``: the player's own elliptic safety zone (eqs. 10-12) against the
  other vehicle's box vertices, the largest ``1 - lhs(eq. 11)`` over the horizon,
- ``lane_boundary``: the same ellipse test against the closest points of its own
  lane's edges on the approach and exit arms,
- ``off_road``: inside the box, how far a corner leaves the drivable area
  [m] / ``payoff.off_road_scale``,
- ``curvature_excess``: ``max(0, max|kappa| / kappa_max - 1)``,
- ``infeasible``: the path could not be built (C = ``payoff.infeasible_violation``),
- ``C`` (the largest of these), ``penalty`` = ``lambda * max(C, 0)`` (eq. 16),
  ``f`` = ``w1 I_safe + w2 I_eff`` (eq. 13), ``Q`` = ``f + penalty`` (eq. 15),

plus the shared ``min_gtc`` [m], ``t_min_gtc`` [s] (first instant of the
minimum, so the impact time when they collide) and ``collision`` (GTC = 0).
Violations are reported as their positive part (0 = satisfied): the penalty
only sees that part, and it lets the pair computation skip instants that
cannot violate.

Speed: the pair terms (GTC, both ellipses) need all N x M x T pose pairs. The
default kernel is compiled (:mod:`gtp_env.pair_kernel`); in the numpy path a
cheap centre-distance pass bounds each term (inscribed circles and the
45-degree face-normal bound for the GTC, semi-major axis plus circumradius for
the ellipses); the
exact SAT and ellipse kernels then run only on the instants that can matter.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, fields

import numpy as np

from gtp_env.config import ScenarioConfig
from gtp_env.geometry import (
    box_corners,
    ellipse_value,
    gap_to_collision_poses,
    lane_boundary_value,
    off_road_distance,
    safety_zone_axes,
)
from gtp_env.pair_kernel import AVAILABLE, pair_terms_compiled
from gtp_env.rollout import Trajectory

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
        for f in fields(self):
            val = getattr(self, f.name)[i, j]
            out[f.name] = bool(val) if f.name == "infeasible" else float(val)
        return out


@dataclass(frozen=True)
class Payoffs:
    """Payoffs of N ego strategies against M opponent strategies."""

    ego: PlayerPayoff
    opponent: PlayerPayoff
    min_gtc: np.ndarray
    """Smallest gap to collision over the horizon [m], (N, M)."""
    t_min_gtc: np.ndarray
    """First instant the smallest gap is reached [s], (N, M)."""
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
    return np.abs(v_max - traj.v.mean(axis=1)) / v_max


def own_violations(traj: Trajectory, cfg: ScenarioConfig) -> dict[str, np.ndarray]:
    """Constraint terms that depend on one trajectory only, each of shape (N,).

    Lane boundaries (eq. 11 with the closest edge points), off-road distance in
    the box, curvature excess and infeasibility.
    """
    veh, road, safety = traj.vehicle, cfg.road, cfg.safety
    D, d = safety_zone_axes(veh.length, veh.width, traj.v, safety.ttc, safety.d_safe)
    lane = lane_boundary_value(
        traj.xc, traj.yc, traj.thetac, D, d, traj.route, road.lane_width, road.R
    )
    lane = np.maximum(lane.max(axis=1), 0.0)
    corners = box_corners(traj.xc, traj.yc, traj.thetac, veh.length, veh.width)
    off = off_road_distance(corners, road.lane_width, road.R).max(axis=1)
    off = off / cfg.payoff.off_road_scale
    curv = np.maximum(traj.max_abs_kappa / veh.kappa_max - 1.0, 0.0)
    infeasible = ~traj.feasible
    return {"lane_boundary": lane, "off_road": off, "curvature_excess": curv,
            "infeasible": infeasible}  # fmt: skip


# --------------------------------------------------------------------------- #
# Pair terms (one value per ego x opponent pair)
# --------------------------------------------------------------------------- #


def _pair_terms(
    ego: Trajectory, opp: Trajectory, cfg: ScenarioConfig, kernel: str | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """min GTC, its first instant index, and both safety-zone violations, each (N, M).

    ``kernel``: ``"compiled"`` (numba, the default when available) or ``"numpy"``;
    the environment variable ``GTP_UDRIVE_KERNEL`` sets the default.
    """
    kernel = kernel or os.environ.get("GTP_UDRIVE_KERNEL") or ("compiled" if AVAILABLE else "numpy")
    if kernel not in ("compiled", "numpy"):
        raise ValueError(f"kernel must be 'compiled' or 'numpy', got {kernel!r}")
    if kernel == "compiled":
        ve, vo, safety = ego.vehicle, opp.vehicle, cfg.safety
        De, de = safety_zone_axes(ve.length, ve.width, ego.v, safety.ttc, safety.d_safe)
        Do, do = safety_zone_axes(vo.length, vo.width, opp.v, safety.ttc, safety.d_safe)
        return pair_terms_compiled(
            ego.x, ego.y, ego.theta, De, opp.x, opp.y, opp.theta, Do,
            ve.length, ve.width, vo.length, vo.width, float(de), float(do),
        )  # fmt: skip
    return _pair_terms_numpy(ego, opp, cfg)


def _pair_terms_numpy(
    ego: Trajectory, opp: Trajectory, cfg: ScenarioConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Numpy path of :func:`_pair_terms` (reference for the compiled kernel)."""
    n, m, T = len(ego), len(opp), ego.t.shape[0]
    ve, vo = ego.vehicle, opp.vehicle
    safety = cfg.safety
    r_e = 0.5 * np.hypot(ve.length, ve.width)  # circumradius [m]
    r_o = 0.5 * np.hypot(vo.length, vo.width)
    w_half = 0.5 * (ve.width + vo.width)  # inscribed radii sum [m]
    lb_r = min(0.5 * max(ve.length, ve.width) + r_o, 0.5 * max(vo.length, vo.width) + r_e)
    De, de = safety_zone_axes(ve.length, ve.width, ego.v, safety.ttc, safety.d_safe)
    Do, do = safety_zone_axes(vo.length, vo.width, opp.v, safety.ttc, safety.d_safe)
    ce, se = np.cos(ego.theta), np.sin(ego.theta)
    co, so = np.cos(opp.theta), np.sin(opp.theta)
    corners_e = box_corners(ego.x, ego.y, ego.theta, ve.length, ve.width)  # (N, T, 4, 2)
    corners_o = box_corners(opp.x, opp.y, opp.theta, vo.length, vo.width)  # (M, T, 4, 2)

    min_gtc = np.empty((n, m))
    arg_gtc = np.empty((n, m), dtype=np.int64)
    zone_e = np.zeros((n, m))
    zone_o = np.zeros((n, m))
    # ellipse reach (semi-major + other's circumradius), squared, per instant
    reach_e2 = (De + r_o) ** 2  # (N, T)
    reach_o2 = (Do + r_e) ** 2  # (M, T)

    rows = max(1, PAIR_CHUNK_ELEMENTS // max(1, m * T))
    for lo in range(0, n, rows):
        hi = min(n, lo + rows)
        sl = slice(lo, hi)
        dx = ego.x[sl, None, :] - opp.x[None, :, :]  # (n_c, M, T)
        dy = ego.y[sl, None, :] - opp.y[None, :, :]
        d2 = dx * dx
        d2 += dy * dy

        # -- GTC (eqs. 7-8), exact only at the instants that can hold the minimum:
        # GTC <= box distance <= d - w_half (inscribed circles), and, as one of each box's
        # two face normals is within 45 degrees of the centre line, GTC >= d / sqrt(2) - lb_r
        d_min = np.sqrt(d2.min(axis=2))  # (n_c, M)
        cut = np.sqrt(2.0) * (np.maximum(d_min - w_half, 0.0) + lb_r)
        cand = d2 <= (cut * cut)[:, :, None]
        i, j, k = np.nonzero(cand)
        gi = i + lo
        gtc = np.full(d2.shape, np.inf)
        gtc[i, j, k] = gap_to_collision_poses(
            ego.x[gi, k], ego.y[gi, k], ce[gi, k], se[gi, k], ve.length, ve.width,
            opp.x[j, k], opp.y[j, k], co[j, k], so[j, k], vo.length, vo.width,
        )  # fmt: skip
        arg = gtc.argmin(axis=2)
        arg_gtc[sl] = arg
        min_gtc[sl] = np.take_along_axis(gtc, arg[:, :, None], axis=2)[:, :, 0]

        # -- ego's safety zone against the opponent's vertices (eqs. 10-12)
        i, j, k = np.nonzero(d2 <= reach_e2[sl, None, :])
        if i.size:
            gi = i + lo
            val = ellipse_value(
                corners_o[j, k], ego.x[gi, k], ego.y[gi, k], ego.theta[gi, k], De[gi, k], de
            ).max(axis=-1)
            buf = np.zeros(d2.shape)
            buf[i, j, k] = val
            zone_e[sl] = np.maximum(buf.max(axis=2), 0.0)
        # -- opponent's safety zone against the ego's vertices
        i, j, k = np.nonzero(d2 <= reach_o2[None, :, :])
        if i.size:
            gi = i + lo
            val = ellipse_value(
                corners_e[gi, k], opp.x[j, k], opp.y[j, k], opp.theta[j, k], Do[j, k], do
            ).max(axis=-1)
            buf = np.zeros(d2.shape)
            buf[i, j, k] = val
            zone_o[sl] = np.maximum(buf.max(axis=2), 0.0)
    return min_gtc, arg_gtc, zone_e, zone_o


# --------------------------------------------------------------------------- #
# Assembly (eqs. 13, 15, 16)
# --------------------------------------------------------------------------- #


def _player_payoff(
    own: dict[str, np.ndarray],
    i_eff: np.ndarray,
    i_safe: np.ndarray,
    zone: np.ndarray,
    cfg: ScenarioConfig,
    axis: int,
) -> PlayerPayoff:
    """Assemble one player's (N, M) terms; ``axis`` 0 for the ego's rows, 1 for the opponent's."""
    shape = i_safe.shape

    def spread(v: np.ndarray) -> np.ndarray:
        v = v[:, None] if axis == 0 else v[None, :]
        return np.broadcast_to(v, shape)

    pay = cfg.payoff
    lane, off = spread(own["lane_boundary"]), spread(own["off_road"])
    curv, infeasible = spread(own["curvature_excess"]), spread(own["infeasible"])
    C = np.maximum(np.maximum(zone, lane), np.maximum(off, curv))
    C = np.where(infeasible, np.maximum(C, pay.infeasible_violation), C)
    penalty = pay.penalty_lambda * np.maximum(C, 0.0)  # eq. 16
    eff = spread(i_eff)
    f = pay.w_safe * i_safe + pay.w_eff * eff  # eq. 13
    return PlayerPayoff(
        Q=f + penalty, f=f, penalty=penalty, C=C, I_safe=i_safe, I_eff=eff,
        safety_zone=zone, lane_boundary=lane, off_road=off, curvature_excess=curv,
        infeasible=infeasible,
    )  # fmt: skip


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
    if ego.t.shape != opp.t.shape or not np.allclose(ego.t, opp.t):
        raise ValueError(
            f"ego and opponent trajectories must share one time grid, got {ego.t.shape[0]} and "
            f"{opp.t.shape[0]} instants"
        )
    min_gtc, arg, zone_e, zone_o = _pair_terms(ego, opp, cfg, kernel)
    i_safe = np.exp(-min_gtc / cfg.safety.g_crit)  # eq. 9, worst instant
    v_max = cfg.safety.v_max
    ego_pay = _player_payoff(
        own_violations(ego, cfg), efficiency(ego, v_max), i_safe, zone_e, cfg, axis=0
    )
    opp_pay = _player_payoff(
        own_violations(opp, cfg), efficiency(opp, v_max), i_safe, zone_o, cfg, axis=1
    )
    return Payoffs(
        ego=ego_pay, opponent=opp_pay, min_gtc=min_gtc, t_min_gtc=ego.t[arg],
        collision=min_gtc <= 0.0,
    )  # fmt: skip
