"""Rollout of a batch of strategies on the time grid (DESIGN.md section 5).

Builds each strategy's path (:mod:`gtp_env.model.paths`), runs the speed plan
(:mod:`gtp_env.kernels.speed`: cruise speed, acceleration and braking limits,
lateral-acceleration cap, stop and wait at the line) and samples the path at
the reached arc lengths, in the vehicle's canonical frame and in the world.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from gtp_env.config import ScenarioConfig, VehicleConfig
from gtp_env.geometry.frames import APPROACH_ANGLE, intersection_centre, to_world
from gtp_env.kernels.speed import speed_plan
from gtp_env.model.paths import PathBatch, build_paths
from gtp_env.model.strategy import TAU, V_C, WAYPOINTS, agent_bounds, check_strategies

DS = 0.25
"""Arc-length step of the speed-limit grid [m]. **[choice: speed-grid-step]** The plan reads
its limit from the cell at or behind the vehicle, so a planned stop comes to rest up to
about ``DS`` past its stop position (measured: 0.04-0.30 m, benchmarks/stop_landing.py)."""
BRAKE_MARGIN = 0.9
"""Share of b_max the speed plan brakes with, keeping headroom for time discretization [-]
(**[choice: brake-margin]**: the last 10% of b_max absorbs the step's rounding)."""
STOP_REACH = 1.0
"""A vehicle at rest within this distance of its stop position counts as stopped at the
line [m] (**[choice: stop-reach]**; a stop the plan cannot make at ``BRAKE_MARGIN * b_max``
but can at ``b_max`` may end up to this far past it)."""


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
    cache: dict = field(default_factory=dict, compare=False, repr=False)
    """Derived per-trajectory terms, filled by :mod:`gtp_env.model.payoff` (not part of the value)."""

    def __len__(self) -> int:
        return self.s.shape[0]

    def take(self, idx: np.ndarray | slice) -> Trajectory:
        """Sub-batch of the given rows."""
        arrays = {k: getattr(self, k)[idx] for k in _BATCH_FIELDS}
        return Trajectory(
            t=self.t, route=self.route, approach=self.approach, vehicle=self.vehicle, **arrays
        )


_BATCH_FIELDS = (
    "s",
    "v",
    "a",
    "x",
    "y",
    "theta",
    "xc",
    "yc",
    "thetac",
    "kappa",
    "feasible",
    "max_abs_kappa",
    "stop_skipped",
)


@functools.lru_cache(maxsize=512)
def time_grid(n_points: int, dt: float) -> np.ndarray:
    """The time grid ``t_i = i dt`` of ``n_points`` instants [s], one shared read-only array
    per ``(n_points, dt)``: trajectories on the same grid hold the same object."""
    t = np.arange(n_points) * dt
    t.setflags(write=False)
    return t


STOP_MARGIN = 0.5
"""Gap kept between the front bumper of a stopped vehicle and the stop line [m]
(**[choice: stop-margin]**: a waiting car stays out of the conflict zone, whose edge is
the line; the plan lands 0.20-0.46 m before it, see ``DS``)."""


def stop_position(vehicle: VehicleConfig) -> float:
    """Arc length of the centre of a vehicle stopped at the line (s = 0 at p1): the front
    bumper ``STOP_MARGIN`` before the line, so a waiting car is outside the conflict zone [m]."""
    return -0.5 * vehicle.length - STOP_MARGIN


@dataclass(frozen=True)
class SpeedProfiles:
    """The first stage of a rollout: N paths and the speed plan's arc length ``s`` [m]
    and speed ``v`` [m/s] on them, (N, T) each, on the time grid of step ``dt`` [s]."""

    paths: PathBatch
    s: np.ndarray
    v: np.ndarray
    stop_skipped: np.ndarray
    """(N,) a wait was asked but no stop was possible."""
    dt: float

    def __len__(self) -> int:
        return self.s.shape[0]

    def take(self, idx: np.ndarray) -> SpeedProfiles:
        """Sub-batch of the given rows (integer indices or a boolean mask)."""
        return SpeedProfiles(
            paths=self.paths.take(idx),
            s=self.s[idx],
            v=self.v[idx],
            stop_skipped=self.stop_skipped[idx],
            dt=self.dt,
        )


def plan_speeds(
    paths: PathBatch,
    s0: np.ndarray | float,
    v0: np.ndarray | float,
    v_c: np.ndarray,
    tau: np.ndarray,
    vehicle: VehicleConfig,
    dt: float,
    n_steps: int,
    compiled: bool = True,
) -> SpeedProfiles:
    """The speed plan of N vehicles along their paths (the first stage of :func:`rollout`).

    Args:
        paths: N paths (canonical frame) of one route.
        s0: initial arc length of each vehicle's centre (0 at p1, negative before) [m], () or (N,).
        v0: initial speed [m/s], () or (N,).
        v_c: cruise speed [m/s], (N,).
        tau: wait at the stop line [s] (0: no stop), (N,).
        vehicle: body and limits.
        dt: time step [s]; n_steps: number of steps (T = n_steps + 1 points).
        compiled: run the compiled speed plan (False: the same code in plain Python).
    """
    n = len(paths)
    s0, v0, v_c, tau = (_per_row(a, n) for a in (s0, v0, v_c, tau))
    s_out, v_out, stop_skipped = speed_plan(
        paths.seg_start,
        paths.kappa0,
        paths.dk,
        paths.length,
        s0,
        v0,
        v_c,
        tau,
        a_max=vehicle.a_max,
        b_max=vehicle.b_max,
        b_plan=BRAKE_MARGIN * vehicle.b_max,
        a_lat=vehicle.a_lat_max,
        dt=dt,
        n_steps=n_steps,
        ds=DS,
        s_stop=stop_position(vehicle),
        stop_reach=STOP_REACH,
        compiled=compiled,
    )
    return SpeedProfiles(paths=paths, s=s_out, v=v_out, stop_skipped=stop_skipped, dt=dt)


def sample_profiles(
    profiles: SpeedProfiles,
    vehicle: VehicleConfig,
    approach: str,
    lane_width: float,
    R: float,
    route: str = "",
    compiled: bool = True,
) -> Trajectory:
    """The :class:`Trajectory` of speed profiles: their paths sampled at the reached arc
    lengths, in the canonical frame and in the world (the second stage of :func:`rollout`).

    Args:
        profiles: the speed plan's output.
        vehicle: body and limits.
        approach: arm the vehicle arrives on (for the world pose).
        lane_width, R: road geometry [m].
        route: route name recorded in the result.
        compiled: run the compiled sampling (False: the numpy sampling).
    """
    paths, s_out, v_out, dt = profiles.paths, profiles.s, profiles.v, profiles.dt
    n, T = s_out.shape
    a_out = np.zeros((n, T))
    a_out[:, :-1] = np.diff(v_out, axis=1) / dt
    if compiled:
        cx, cy = intersection_centre(lane_width, R)
        xc, yc, thc, kappa, x, y, th = paths.sample_world(s_out, APPROACH_ANGLE[approach], cx, cy)
    else:
        xc, yc, thc, kappa = paths.sample(s_out, compiled=False)
        x, y, th = to_world(xc, yc, thc, approach, lane_width, R)
    return Trajectory(
        t=time_grid(T, dt),
        s=s_out,
        v=v_out,
        a=a_out,
        x=x,
        y=y,
        theta=th,
        xc=xc,
        yc=yc,
        thetac=thc,
        kappa=kappa,
        feasible=np.asarray(paths.feasible, dtype=bool).copy(),
        max_abs_kappa=np.asarray(paths.max_abs_kappa, dtype=np.float64).copy(),
        stop_skipped=profiles.stop_skipped,
        route=route,
        approach=approach,
        vehicle=vehicle,
    )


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
    compiled: bool = True,
) -> Trajectory:
    """Roll N vehicles out along their paths: :func:`plan_speeds` (``paths`` to
    ``n_steps``), then :func:`sample_profiles` (``approach`` to ``route``); ``compiled``
    runs the compiled speed plan and path sampling (False: the same speed plan in plain
    Python and the numpy sampling). Returns the :class:`Trajectory`."""
    profiles = plan_speeds(paths, s0, v0, v_c, tau, vehicle, dt, n_steps, compiled=compiled)
    return sample_profiles(profiles, vehicle, approach, lane_width, R, route, compiled=compiled)


def _per_row(value, n: int) -> np.ndarray:
    """A scalar or (n,) value as a contiguous float64 array (n,)."""
    if isinstance(value, float | int):
        return np.full(n, float(value))
    a = np.asarray(value, dtype=np.float64)
    if a.ndim == 0:
        return np.full(n, float(a))
    if a.shape == (n,):
        return np.ascontiguousarray(a)
    return np.ascontiguousarray(np.broadcast_to(a, (n,)))


def plan_strategies(
    cfg: ScenarioConfig,
    agent: str,
    strategies: np.ndarray,
    s0: float | np.ndarray,
    v0: float | np.ndarray,
    *,
    n_steps: int | None = None,
    check: bool = True,
) -> SpeedProfiles:
    """Build the paths of ``agent``'s strategies (N, 6) and run their speed plan (the first
    stage of :func:`rollout_strategies`; :func:`trajectory_of` is the second).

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
    paths = build_paths(player.route, s[:, WAYPOINTS], cfg.road.lane_width, cfg.road.R)
    return plan_speeds(
        paths,
        s0,
        v0,
        s[:, V_C],
        s[:, TAU],
        player.vehicle,
        cfg.time.dt,
        cfg.time.n_steps if n_steps is None else n_steps,
    )


def trajectory_of(cfg: ScenarioConfig, agent: str, profiles: SpeedProfiles) -> Trajectory:
    """The trajectories of ``agent``'s speed profiles (:func:`sample_profiles`)."""
    player = cfg.player(agent)
    return sample_profiles(
        profiles,
        player.vehicle,
        player.approach,
        cfg.road.lane_width,
        cfg.road.R,
        route=player.route,
    )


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
    """Build the paths of ``agent``'s strategies (N, 6) and roll them out:
    :func:`plan_strategies` (the same arguments), then :func:`trajectory_of`."""
    profiles = plan_strategies(cfg, agent, strategies, s0, v0, n_steps=n_steps, check=check)
    return trajectory_of(cfg, agent, profiles)


def _check_state(s0: float | np.ndarray, v0: float | np.ndarray, v_max: float, agent: str) -> None:
    if isinstance(s0, float | int) and isinstance(v0, float | int):  # the common, scalar case
        if math.isfinite(s0) and math.isfinite(v0) and 0.0 <= v0 <= v_max + 1e-9:
            return
    s0, v0 = np.asarray(s0, dtype=np.float64), np.asarray(v0, dtype=np.float64)
    if not np.all(np.isfinite(s0)):
        raise ValueError(f"{agent} initial arc length s0 must be finite [m], got {s0}")
    if not np.all(np.isfinite(v0)) or np.any(v0 < 0) or np.any(v0 > v_max + 1e-9):
        raise ValueError(f"{agent} initial speed v0 must lie in [0, {v_max}] [m/s], got {v0}")
