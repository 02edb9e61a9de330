"""Speed plan and rollout of a batch of strategies on the time grid (DESIGN.md section 5).

The paper gives no speed law; ours **[choice]**: along its path each vehicle
tracks its cruise speed ``v_c`` with acceleration at most ``a_max`` and braking
at most ``b_max``, and slows ahead of curves so that its lateral acceleration
``v^2 |kappa|`` stays under ``a_lat_max``. With a wait ``tau > 0`` it stops with
its front bumper at the stop line, waits ``tau`` seconds, then goes on to
``v_c``. A stop it can no longer make (too fast, too close, or already past the
line) is skipped and flagged.

Implementation: the speed limit is built once per vehicle on an arc-length grid
(``ds`` = 0.1 m): the curvature cap and ``v_c``, made braking-consistent by a
closed-form backward pass (``v(s)^2 <= v(s')^2 + 2 b (s' - s)``, a reversed
cumulative minimum), then a forward running minimum over one step's reach so
that a step never ends above the limit. The time loop then advances all N
vehicles together, one numpy operation per step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gtp_env.config import ScenarioConfig, VehicleConfig
from gtp_env.frames import to_world
from gtp_env.paths import PathBatch, build_paths
from gtp_env.strategy import agent_bounds, check_strategies

DS = 0.1
"""Arc-length step of the speed-limit grid [m]."""
BRAKE_MARGIN = 0.9
"""Share of b_max the speed plan brakes with, keeping headroom for time discretization [-]."""
STOP_REACH = 1.0
"""A vehicle at rest within this distance behind its stop position counts as stopped at the line [m]."""

_APPROACH, _WAIT, _GO = 0, 1, 2


@dataclass(frozen=True)
class Trajectory:
    """N rolled-out vehicles of one player on the time grid ``t`` (shape (T,)).

    Arrays of shape (N, T): ``s`` arc length (0 at p1) [m], ``v`` speed [m/s],
    ``a`` acceleration over the step that starts at t (last column 0) [m/s^2],
    ``x, y, theta`` world pose [m, m, rad], ``xc, yc, thetac`` the same pose in
    the vehicle's canonical frame, ``kappa`` path curvature [1/m].
    Arrays of shape (N,): ``feasible`` (path built, no loop), ``max_abs_kappa``
    over the curve [1/m], ``stop_skipped`` (a wait was asked but no stop was
    possible).
    """

    t: np.ndarray
    s: np.ndarray
    v: np.ndarray
    a: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    xc: np.ndarray
    yc: np.ndarray
    thetac: np.ndarray
    kappa: np.ndarray
    feasible: np.ndarray
    max_abs_kappa: np.ndarray
    stop_skipped: np.ndarray
    route: str
    approach: str
    vehicle: VehicleConfig

    def __len__(self) -> int:
        return self.s.shape[0]

    def take(self, idx: np.ndarray | slice) -> Trajectory:
        """Sub-batch of the given rows."""
        arrays = {k: getattr(self, k)[idx] for k in _BATCH_FIELDS}
        return Trajectory(t=self.t, route=self.route, approach=self.approach,
                          vehicle=self.vehicle, **arrays)  # fmt: skip


_BATCH_FIELDS = ("s", "v", "a", "x", "y", "theta", "xc", "yc", "thetac", "kappa", "feasible",
                 "max_abs_kappa", "stop_skipped")  # fmt: skip


def stop_position(vehicle: VehicleConfig) -> float:
    """Arc length of the centre when the front bumper is on the stop line (s = 0 at p1) [m]."""
    return -0.5 * vehicle.length


def _running_min_ahead(v: np.ndarray, width: int) -> np.ndarray:
    """out[:, i] = min(v[:, i : i + width + 1]) (the window is cut at the grid's end)."""
    out = v.copy()
    for k in range(1, width + 1):
        np.minimum(out[:, :-k], v[:, k:], out=out[:, :-k])
    return out


def _braking_consistent(vlim: np.ndarray, s_grid: np.ndarray, b: float) -> np.ndarray:
    """Largest profile <= vlim that can brake at ``b``: v_i^2 = min_{j>=i}(v_j^2 + 2b(s_j - s_i))."""
    w = vlim**2 + 2.0 * b * s_grid
    w = np.minimum.accumulate(w[:, ::-1], axis=1)[:, ::-1]
    return np.sqrt(np.maximum(w - 2.0 * b * s_grid, 0.0))


def rollout(
    paths: PathBatch,
    s0: np.ndarray | float,
    v0: np.ndarray | float,
    v_c: np.ndarray,
    tau: np.ndarray,
    vehicle: VehicleConfig,
    dt: float,
    n_steps: int,
    approach: str,
    lane_width: float,
    R: float,
    route: str = "",
) -> Trajectory:
    """Roll N vehicles out along their paths.

    Args:
        paths: N paths (canonical frame) of one route.
        s0: initial arc length of each vehicle's centre (0 at p1, negative before) [m], () or (N,).
        v0: initial speed [m/s], () or (N,).
        v_c: cruise speed [m/s], (N,).
        tau: wait at the stop line [s] (0: no stop), (N,).
        vehicle: body and limits.
        dt: time step [s]; n_steps: number of steps (T = n_steps + 1 points).
        approach: arm the vehicle arrives on (for the world pose).
        lane_width, R: road geometry [m].
        route: route name recorded in the result.

    Returns:
        The :class:`Trajectory`.
    """
    n = len(paths)
    s0 = np.broadcast_to(np.asarray(s0, dtype=np.float64), (n,)).copy()
    v0 = np.broadcast_to(np.asarray(v0, dtype=np.float64), (n,)).copy()
    v_c = np.broadcast_to(np.asarray(v_c, dtype=np.float64), (n,))
    tau = np.broadcast_to(np.asarray(tau, dtype=np.float64), (n,))
    a_max, b_max = vehicle.a_max, vehicle.b_max
    b_plan = BRAKE_MARGIN * b_max

    # ---- speed-limit grid along each path: curvature cap, cruise speed, braking (section 5)
    reach = (max(float(v0.max(initial=0.0)), float(v_c.max(initial=0.0))) + a_max * dt) * dt
    width = int(np.ceil(reach / DS)) + 1
    v_top = max(float(v0.max(initial=0.0)), float(v_c.max(initial=0.0)))
    # the grid reaches past the last step by a braking distance, so that short rollouts
    # (receding decisions) still see the curve or the stop line they must brake for
    travel = v_top * n_steps * dt + v_top**2 / (2.0 * b_plan) + 5.0
    n_grid = int(np.ceil(travel / DS)) + width + 2
    s_grid = s0[:, None] + DS * np.arange(n_grid)
    _, kappa_grid = paths.heading_curvature(s_grid)
    v_curve = np.sqrt(vehicle.a_lat_max / np.maximum(np.abs(kappa_grid), 1e-12))
    # curvature is linear within a segment: its peaks are on grid points or segment ends,
    # so put each segment end's cap into the grid cell that holds it
    k_end = np.maximum(np.abs(paths.kappa0), np.abs(paths.kappa0 + paths.dk * paths.length))
    cell = np.floor((paths.seg_start + paths.length - s0[:, None]) / DS).astype(np.int64)
    inside = (cell >= 0) & (cell < n_grid)
    r, c = np.nonzero(inside)
    cap = np.sqrt(vehicle.a_lat_max / np.maximum(k_end[r, c], 1e-12))
    np.minimum.at(v_curve, (r, cell[r, c]), cap)
    kept = cell[r, c] + 1 < n_grid
    np.minimum.at(v_curve, (r[kept], cell[r, c][kept] + 1), cap[kept])
    v_go = _braking_consistent(np.minimum(v_curve, v_c[:, None]), s_grid, b_plan)
    s_stop = stop_position(vehicle)
    # the stop target sits `width` cells ahead so that the running minimum lands it on s_stop
    v_stop = np.sqrt(2.0 * b_plan * np.maximum(s_stop + width * DS - s_grid, 0.0))
    lim_go = _running_min_ahead(v_go, width)
    lim_stop = _running_min_ahead(np.minimum(v_go, v_stop), width)

    # ---- which vehicles can still make their stop
    wants_stop = tau > 0
    can_stop = (s0 <= s_stop + STOP_REACH) & (v0**2 / (2.0 * b_max) <= s_stop - s0 + STOP_REACH)
    stop_skipped = wants_stop & ~can_stop
    phase = np.where(wants_stop & can_stop, _APPROACH, _GO)
    wait_left = tau.copy()

    # ---- time loop, all vehicles at once
    T = n_steps + 1
    s_out = np.empty((n, T))
    v_out = np.empty((n, T))
    s, v = s0.copy(), v0.copy()
    rows = np.arange(n)
    for k in range(T):
        s_out[:, k], v_out[:, k] = s, v
        if k == n_steps:
            break
        idx = np.minimum(((s - s0) * (1.0 / DS)).astype(np.int64), n_grid - 1)
        np.maximum(idx, 0, out=idx)
        lim = np.where(phase == _APPROACH, lim_stop[rows, idx], lim_go[rows, idx])
        lim[phase == _WAIT] = 0.0
        v_new = np.maximum(np.minimum(v + a_max * dt, lim), v - b_max * dt)
        np.maximum(v_new, 0.0, out=v_new)
        # arrive at the line: at rest near the stop position -> start waiting
        arrived = (phase == _APPROACH) & (v_new <= 1e-9) & (s >= s_stop - STOP_REACH)
        v_new[arrived] = 0.0
        phase[arrived] = _WAIT
        waiting = phase == _WAIT
        wait_left[waiting & ~arrived] -= dt
        done = waiting & (wait_left <= 1e-9)
        phase[done] = _GO
        s = s + 0.5 * (v + v_new) * dt
        v = v_new

    a_out = np.zeros((n, T))
    a_out[:, :-1] = np.diff(v_out, axis=1) / dt
    xc, yc, thc, kappa = paths.sample(s_out)
    x, y, th = to_world(xc, yc, thc, approach, lane_width, R)
    return Trajectory(
        t=np.arange(T) * dt, s=s_out, v=v_out, a=a_out, x=x, y=y, theta=th, xc=xc, yc=yc,
        thetac=thc, kappa=kappa, feasible=np.asarray(paths.feasible, dtype=bool).copy(),
        max_abs_kappa=np.asarray(paths.max_abs_kappa, dtype=np.float64).copy(),
        stop_skipped=stop_skipped, route=route, approach=approach, vehicle=vehicle,
    )  # fmt: skip


def rollout_strategies(
    cfg: ScenarioConfig,
    agent: str,
    strategies: np.ndarray,
    s0: float | np.ndarray,
    v0: float | np.ndarray,
    *,
    n_steps: int | None = None,
    check: bool = True,
) -> Trajectory:
    """Build the paths of ``agent``'s strategies (N, 6) and roll them out.

    Args:
        cfg: the scenario.
        agent: ``"ego"`` or ``"opponent"``.
        strategies: (N, 6) or (6,) strategies (x2, y2, x3, y3, v_c, tau), canonical frame.
        s0: initial arc length of the centre (negative before p1) [m].
        v0: initial speed [m/s].
        n_steps: number of time steps (default: the scenario's horizon).
        check: validate the strategies against the agent's box (ValueError when bad).
    """
    player = cfg.player(agent)
    low, high = agent_bounds(cfg, agent)
    s = check_strategies(strategies, low, high, name=f"{agent} strategies") if check else strategies
    s = np.atleast_2d(s)
    _check_state(s0, v0, cfg.safety.v_max, agent)
    paths = build_paths(player.route, s[:, :4], cfg.road.lane_width, cfg.road.R)
    return rollout(
        paths, s0, v0, s[:, 4], s[:, 5], player.vehicle, cfg.time.dt,
        cfg.time.n_steps if n_steps is None else n_steps, player.approach,
        cfg.road.lane_width, cfg.road.R, route=player.route,
    )  # fmt: skip


def _check_state(s0: float | np.ndarray, v0: float | np.ndarray, v_max: float, agent: str) -> None:
    s0, v0 = np.asarray(s0, dtype=np.float64), np.asarray(v0, dtype=np.float64)
    if not np.all(np.isfinite(s0)):
        raise ValueError(f"{agent} initial arc length s0 must be finite [m], got {s0}")
    if not np.all(np.isfinite(v0)) or np.any(v0 < 0) or np.any(v0 > v_max + 1e-9):
        raise ValueError(f"{agent} initial speed v0 must lie in [0, {v_max}] [m/s], got {v0}")
