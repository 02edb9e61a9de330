"""Bookkeeping of the executed trajectory of one vehicle during an episode.

A :class:`Track` stores, on the episode's time grid ``t_i = i * dt``, every
executed step of one vehicle (arc length, speed, world and canonical pose,
curvature), its conflict-zone status (entered, cleared) and the waypoints it
has committed to. :meth:`Track.trajectory` turns the executed prefix into a
:class:`gtp_env.model.rollout.Trajectory` of one row, so the payoff of what was
actually driven is :func:`gtp_env.model.payoff.payoff_matrix` of two tracks;
:class:`PairPayoff` computes the same terms straight from the two track buffers.

Path-level terms of the executed trajectory **[choice]**: once the vehicle has
entered its curve it is committed to that curve, so ``feasible`` and
``max_abs_kappa`` are those of the committed path (the whole curve, even if
the episode ends half-way through it); a vehicle that never reached its curve
drove the straight approach only: ``feasible = True``, ``max_abs_kappa = 0``.
``stop_skipped`` is True if any decision asked for a stop it could no longer make.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gtp_env.config import ScenarioConfig
from gtp_env.geometry import box_corners, rear_semi_axis
from gtp_env.geometry.frames import APPROACH_ANGLE, intersection_centre, to_world
from gtp_env.kernels import step as kernels
from gtp_env.kernels.own_terms import ROUTE_CODE
from gtp_env.kernels.paths import GL_U, GL_W2
from gtp_env.kernels.speed import lookahead
from gtp_env.model.paths import PathBatch
from gtp_env.model.payoff import NO_INTERACTION_GTC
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
        self._params = np.array([
            v.a_max, v.b_max, BRAKE_MARGIN * v.b_max, v.a_lat_max, dt, DS, stop_position(v),
            STOP_REACH, APPROACH_ANGLE[self.player.approach], cx, cy,
        ])  # fmt: skip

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
        return bool(kernels.advance(paths.packed, paths.s_end, float(v_c), float(tau), k,
                                    self._params, GL_U, GL_W2, self._buf, self.n))  # fmt: skip

    def lookahead(self, v_c: float, k: int) -> float:
        """How far ahead of the last point a ``k``-step rollout at cruise speed ``v_c``
        reads its path [m] (:func:`gtp_env.kernels.speed.lookahead`)."""
        v = self.vehicle
        return lookahead(self.last("v"), v_c, v.a_max, BRAKE_MARGIN * v.b_max, self.cfg.time.dt,
                         k, DS)  # fmt: skip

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

    def _commit_path(self, driven: Trajectory | PathBatch) -> None:
        """Take the path-level terms of the one-row path (or its rollout) now driven."""
        self.feasible = bool(driven.feasible[0])
        self.max_abs_kappa = float(driven.max_abs_kappa[0])

    def _update_zone(self, lo: int, hi: int) -> None:
        """Conflict-zone status over points ``lo .. hi - 1`` (DESIGN.md section 2)."""
        road, v = self.cfg.road, self.vehicle
        self.entered, self.cleared, self.inside, self.zone_distance = kernels.zone_scan(
            self._buf, lo, hi, 0.5 * v.length, 0.5 * v.width, road.lane_width, road.R,
            self.entered, self.cleared,
        )  # fmt: skip

    # ------------------------------------------------------------------ packing

    def pack(self, scalars: np.ndarray, points: np.ndarray) -> None:
        """Write the track into a prepared-episode record's views
        (:mod:`gtp_env.envs.prepared`): ``scalars`` in the order of ``TRACK_SCALARS``,
        the executed points into ``points[:, :n]``."""
        scalars[:] = (self.n, self.entered, self.cleared, self.inside, self.zone_distance,
                      self.feasible, self.max_abs_kappa, self.stop_skipped)  # fmt: skip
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
            t=time_grid(n, dt), a=a, feasible=feasible, max_abs_kappa=kappa,
            stop_skipped=np.array([self.stop_skipped]), route=self.player.route,
            approach=self.player.approach, vehicle=self.vehicle, **cols,
        )  # fmt: skip


class PayoffTerms(dict):
    """A read-only dict of one agent's payoff terms (``info["payoff_terms"]``).

    **[choice]** ``copy`` and ``deepcopy`` return the object itself, as for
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


class PairPayoff:
    """Every payoff term of the pair of tracks executed so far (eqs. 6-16).

    The same numbers as :func:`gtp_env.model.payoff.payoff_matrix` of the two tracks'
    :meth:`Track.trajectory` (a test holds them equal), from the track buffers
    in one compiled call (:func:`gtp_env.kernels.step.pair_payoff`): the
    environment pays it at every one-shot step, and at every receding step
    with ``step_payoff``.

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
                "length": v.length, "width": v.width, "kappa_max": v.kappa_max,
                "route": ROUTE_CODE[player.route], "ttc": safety.ttc, "d_safe": safety.d_safe,
                "v_max": safety.v_max, "lane_width": road.lane_width, "R": road.R,
                "off_road_scale": pay.off_road_scale,
                "rear": rear_semi_axis(v.length, safety.d_safe),
                "cos_phi": math.cos(APPROACH_ANGLE[player.approach]),
                "sin_phi": math.sin(APPROACH_ANGLE[player.approach]),
            }  # fmt: skip
            rows.append([values[k] for k in kernels.PLAYER_PARAMS])
        self._player = np.array(rows, dtype=np.float64)
        shared = {
            "penalty_lambda": pay.penalty_lambda, "infeasible_violation": pay.infeasible_violation,
            "no_interaction": NO_INTERACTION_GTC,
        }  # fmt: skip
        self._g_crit, self._w_safe, self._w_eff = safety.g_crit, pay.w_safe, pay.w_eff
        self._shared = np.array([shared[k] for k in kernels.SHARED_PARAMS], dtype=np.float64)
        self._dt = cfg.time.dt
        self._path_terms = np.empty((2, 2))
        self._out = np.empty((2, len(kernels.PAIR_PAYOFF_TERMS)))

    def terms(
        self,
        ego: Track,
        opponent: Track,
        path_terms: tuple[tuple[bool, float], tuple[bool, float]] | None = None,
    ) -> dict[str, PayoffTerms]:
        """Each agent's terms, as ``Payoffs.terms(agent)`` of the executed pair.

        Args:
            ego, opponent: the tracks (the shorter one's points count).
            path_terms: ``(feasible, max_abs_kappa)`` of the one-row paths of whole-horizon
                rollouts (one-shot mode), per agent: they count, as in
                :meth:`Track.trajectory` (:func:`path_terms`).

        Returns:
            ``{agent: terms}`` with Python scalars; ``t_min_gtc`` is None (not NaN) when
            the vehicles never interact: infos must compare equal to themselves
            (PettingZoo's and Gymnasium's determinism checks compare them with ``==``).
        """
        pt = self._path_terms
        for p, tr in enumerate((ego, opponent)):
            if path_terms is None:
                pt[p, 0], pt[p, 1] = float(tr.feasible), tr.max_abs_kappa
            else:
                pt[p, 0], pt[p, 1] = float(path_terms[p][0]), path_terms[p][1]
        out = self._out
        kernels.pair_payoff(ego._buf, opponent._buf, min(ego.n, opponent.n), pt, self._player,
                            self._shared, out)  # fmt: skip
        # eq. 9 with numpy's exp on an array, as payoff_matrix: the same bits
        i_safe = float(np.exp(-out[0, 11] / self._g_crit))
        result = {}
        for agent, row in zip(("ego", "opponent"), out.tolist(), strict=True):
            f = self._w_safe * i_safe + self._w_eff * row[5]  # eq. 13
            row[0], row[1], row[4] = f + row[2], f, i_safe  # eq. 15
            interacting = row[11] < NO_INTERACTION_GTC
            result[agent] = PayoffTerms(
                zip(_TERM_NAMES, row[:12], strict=True), infeasible=row[10] > 0.5,
                t_min_gtc=row[12] * self._dt if interacting else None, collision=row[13] > 0.5,
            )  # fmt: skip
        return result


def path_terms(path: PathBatch) -> tuple[bool, float]:
    """``(feasible, max_abs_kappa)`` of a one-row path, as :meth:`PairPayoff.terms` reads them."""
    return bool(path.feasible[0]), float(path.max_abs_kappa[0])


_TERM_NAMES = kernels.PAIR_PAYOFF_TERMS[:12]
"""Payoff terms read as floats (infeasible, t_min_gtc, collision are set after)."""
