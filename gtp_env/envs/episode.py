"""Bookkeeping of the executed trajectory of one vehicle during an episode.

A :class:`Track` stores, on the episode's time grid ``t_i = i * dt``, every
executed step of one vehicle (arc length, speed, world and canonical pose,
curvature), its conflict-zone status (entered, cleared) and the waypoints it
has committed to. :meth:`Track.trajectory` turns the executed prefix into a
:class:`gtp_env.model.rollout.Trajectory` of one row, so the payoff of what was
actually driven is :func:`gtp_env.model.payoff.payoff_matrix` of two tracks;
:class:`gtp_env.model.payoff.ExecutedPayoff` computes the same terms straight from the
two track buffers (:attr:`Track.buffer`), which is how the environment pays.

Path-level terms of the executed trajectory **[choice: executed-path-terms]**: once the vehicle has
entered its curve it is committed to that curve, so ``feasible`` and
``max_abs_kappa`` are those of the committed path (the whole curve, even if
the episode ends half-way through it); a vehicle that never reached its curve
drove the straight approach only: ``feasible = True``, ``max_abs_kappa = 0``.
``stop_skipped`` is True if any decision asked for a stop it could no longer make.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gtp_env.config import ScenarioConfig
from gtp_env.geometry import box_corners
from gtp_env.geometry.frames import APPROACH_ANGLE, intersection_centre, to_world
from gtp_env.kernels import step as kernels
from gtp_env.kernels.paths import GL_U, GL_W2
from gtp_env.kernels.speed import lookahead
from gtp_env.model.paths import PathBatch
from gtp_env.model.rollout import BRAKE_MARGIN, DS, STOP_REACH, Trajectory, stop_position, time_grid
from gtp_env.model.scene import Scene, rollout_agent

_FIELDS = kernels.ROWS


class Track:
    """Executed steps of one vehicle (module docstring).

    Args:
        cfg: the scenario.
        agent: ``"ego"`` or ``"opponent"``.
        capacity: largest number of grid points the episode can hold.
    """

    def __init__(self, cfg: ScenarioConfig, agent: str, capacity: int) -> None:
        self.cfg = cfg
        self.agent = agent
        self.player = cfg.player(agent)
        self.vehicle = self.player.vehicle
        self._buf = np.zeros((len(_FIELDS), capacity))
        self._data = {k: self._buf[i] for i, k in enumerate(_FIELDS)}
        self.n = 0
        self.zone_distance = 0.0
        """Distance of the nearest corner to the conflict zone at the last point [m]."""
        road, dt = cfg.road, cfg.time.dt
        v = self.vehicle
        cx, cy = intersection_centre(road.lane_width, road.R)
        # kernels.advance's parameters, fixed for the episode
        self._params = np.array(
            [
                v.a_max,
                v.b_max,
                BRAKE_MARGIN * v.b_max,
                v.a_lat_max,
                dt,
                DS,
                stop_position(v),
                STOP_REACH,
                APPROACH_ANGLE[self.player.approach],
                cx,
                cy,
            ]
        )

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["_data"]  # views of _buf: rebuilt on unpickling so they keep sharing it
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._data = {k: self._buf[i] for i, k in enumerate(_FIELDS)}

    # ------------------------------------------------------------------ filling

    def start(self, scene: Scene) -> None:
        """Start an episode (the track may be reused): the vehicle's pose at the scene's
        instant is grid point 0."""
        st = scene.vehicle(self.agent)
        road = self.cfg.road
        self.n = 0
        self.entered = self.cleared = self.inside = False
        self.feasible = True
        self.max_abs_kappa = 0.0
        self.stop_skipped = False
        if st.s <= 0.0 and st.waypoints is None:
            # the straight approach, in closed form: canonical (l/2, R + s, pi/2); scalars
            # through to_world (the same arithmetic as on arrays)
            xc, yc, thc = 0.5 * road.lane_width, road.R + st.s, 0.5 * np.pi
            x, y, th = to_world(xc, yc, thc, self.player.approach, road.lane_width, road.R)
            self._buf[:, 0] = (st.s, st.v, x, y, th, xc, yc, thc, 0.0)
        else:
            tr = rollout_agent(scene, self.agent, scene.nominal(self.agent), n_steps=0)
            for i, k in enumerate(_FIELDS):
                self._buf[i, 0] = getattr(tr, k)[0, 0]
            if st.waypoints is not None:
                self._commit_path(tr)
        self.n = 1
        self._update_zone(0, 1)

    def extend(self, paths: PathBatch, v_c: float, tau: float, k: int) -> bool:
        """Roll the vehicle ``k`` steps on from its last point along a one-row path
        (cruise ``v_c`` [m/s], wait ``tau`` [s]) and write them after the executed
        points, *tentatively*: :meth:`keep` decides how many count.

        The same numbers as :func:`gtp_env.model.rollout.rollout` from the last point,
        without building a :class:`~gtp_env.model.rollout.Trajectory` (see
        :mod:`gtp_env.kernels.step`). Returns whether a wait asked for could no
        longer be made (stop skipped).

        Raises:
            ValueError: the ``k`` points do not fit in the buffer (the compiled kernel
                does not check its writes).
        """
        if not 0 < k <= self._buf.shape[1] - self.n:
            raise ValueError(
                f"extend: {k} steps from point {self.n} do not fit in the track's "
                f"{self._buf.shape[1]} points"
            )
        return bool(
            kernels.advance(
                paths.packed,
                paths.s_end,
                float(v_c),
                float(tau),
                k,
                self._params,
                GL_U,
                GL_W2,
                self._buf,
                self.n,
            )
        )

    def lookahead(self, v_c: float, k: int) -> float:
        """How far ahead of the last point a ``k``-step rollout at cruise speed ``v_c``
        reads its path [m] (:func:`gtp_env.kernels.speed.lookahead`)."""
        v = self.vehicle
        return lookahead(
            self.last("v"), v_c, v.a_max, BRAKE_MARGIN * v.b_max, self.cfg.time.dt, k, DS
        )

    def keep(self, n_new: int, stop_skipped: bool, paths: PathBatch | None) -> None:
        """Keep ``n_new`` of the points written by :meth:`extend`.

        Args:
            n_new: number of new steps kept.
            stop_skipped: what :meth:`extend` returned.
            paths: the one-row path driven, when the vehicle's waypoints are locked
                after this chunk (it has entered its curve); else None.
        """
        lo, hi = self.n, self.n + n_new
        self.n = hi
        self.stop_skipped |= stop_skipped
        if paths is not None:
            self._commit_path(paths)
        self._update_zone(lo, hi)

    @property
    def buffer(self) -> np.ndarray:
        """The points buffer (rows :data:`gtp_env.kernels.step.ROWS`); the first :attr:`n`
        columns are the executed points."""
        return self._buf

    def path_terms(self) -> tuple[bool, float]:
        """``(feasible, max_abs_kappa)`` of the path driven (module docstring), as
        :meth:`gtp_env.model.payoff.ExecutedPayoff.terms` reads them."""
        return self.feasible, self.max_abs_kappa

    def _commit_path(self, driven: Trajectory | PathBatch) -> None:
        """Take the path-level terms of the one-row path (or its rollout) now driven."""
        self.feasible = bool(driven.feasible[0])
        self.max_abs_kappa = float(driven.max_abs_kappa[0])

    def _update_zone(self, lo: int, hi: int) -> None:
        """Conflict-zone status over points ``lo .. hi - 1`` (DESIGN.md section 2)."""
        road, v = self.cfg.road, self.vehicle
        self.entered, self.cleared, self.inside, self.zone_distance = kernels.zone_scan(
            self._buf,
            lo,
            hi,
            0.5 * v.length,
            0.5 * v.width,
            road.lane_width,
            road.R,
            self.entered,
            self.cleared,
        )

    # ------------------------------------------------------------------ packing

    def pack(self, scalars: np.ndarray, points: np.ndarray) -> None:
        """Write the track into a prepared-episode record's views
        (:mod:`gtp_env.envs.prepared`): ``scalars`` in the order of ``TRACK_SCALARS``,
        the executed points into ``points[:, :n]``."""
        scalars[:] = (
            self.n,
            self.entered,
            self.cleared,
            self.inside,
            self.zone_distance,
            self.feasible,
            self.max_abs_kappa,
            self.stop_skipped,
        )
        points[:, : self.n] = self._buf[:, : self.n]

    def unpack(self, scalars: np.ndarray, points: np.ndarray) -> None:
        """Become the track :meth:`pack` wrote (the inverse; the points are copied)."""
        n, entered, cleared, inside, zone_distance, feasible, kappa, skipped = scalars.tolist()
        self.n = int(n)
        self._buf[:, : self.n] = points[:, : self.n]
        self.entered, self.cleared, self.inside = entered > 0.5, cleared > 0.5, inside > 0.5
        self.zone_distance, self.max_abs_kappa = zone_distance, kappa
        self.feasible, self.stop_skipped = feasible > 0.5, skipped > 0.5

    # ------------------------------------------------------------------ reading

    def last(self, key: str) -> float:
        """Value of ``key`` (one of s, v, x, y, theta, xc, yc, thetac, kappa) at the last point."""
        return float(self._data[key][self.n - 1])

    def point(self) -> list[float]:
        """The last point's values, in the order of :data:`gtp_env.kernels.step.ROWS`."""
        return self._buf[:, self.n - 1].tolist()

    def column(self, key: str, lo: int = 0, hi: int | None = None) -> np.ndarray:
        """A copy of ``key`` over points ``lo .. hi - 1`` (default: all executed points)."""
        return self._data[key][lo : self.n if hi is None else hi].copy()

    def corners(self) -> np.ndarray:
        """Canonical box corners at the last point, shape (4, 2) [m]."""
        d, v = self._data, self.vehicle
        i = self.n - 1
        return box_corners(d["xc"][i], d["yc"][i], d["thetac"][i], v.length, v.width)

    def trajectory(self, n: int | None = None, path: PathBatch | None = None) -> Trajectory:
        """The executed prefix of ``n`` points (default: all) as a one-row Trajectory.

        Args:
            n: number of points.
            path: the one-row path of a whole-horizon rollout (one-shot mode): its
                ``feasible`` and ``max_abs_kappa`` are reported, as
                :func:`gtp_env.model.rollout.rollout` does, instead of the driven ones
                (module docstring).
        """
        n = self.n if n is None else n
        dt = self.cfg.time.dt
        buf = self._buf[:, :n].copy()
        cols = {k: buf[i : i + 1] for i, k in enumerate(_FIELDS)}
        a = np.zeros((1, n))
        if n > 1:
            a[:, :-1] = np.diff(cols["v"], axis=1) / dt
        if path is None:
            feasible, kappa = np.array([self.feasible]), np.array([self.max_abs_kappa])
        else:
            feasible, kappa = path.feasible.copy(), path.max_abs_kappa.copy()
        return Trajectory(
            t=time_grid(n, dt),
            a=a,
            feasible=feasible,
            max_abs_kappa=kappa,
            stop_skipped=np.array([self.stop_skipped]),
            route=self.player.route,
            approach=self.player.approach,
            vehicle=self.vehicle,
            **cols,
        )
