"""The action-independent half of a one-shot episode, packed into one float64 record.

In one-shot mode (the paper's static game) both players choose on the reset
observation, so the opponent's whole part of an episode (the reset, its action
and its rollout over the horizon) does not depend on what the ego does.
:meth:`gtp_env.envs.single.UnprotectedLeftTurnEnv.prepare_episode` does that
part and packs the state into a record of :class:`PreparedLayout`;
:meth:`~gtp_env.envs.single.UnprotectedLeftTurnEnv.start_prepared`, in the
same env or in a twin built with the same arguments, starts the episode from
it, and the next ``step`` rolls out the ego only. The transitions are those of
``reset`` + ``step``, bit for bit (``tests/envs/test_prepared.py``).
:class:`baselines.prefetch_vec_env.PrefetchVecEnv` prepares episodes in a
worker process while the learner runs.

A record holds (float64; booleans as 0/1; ``m = n_steps + 1`` grid points):

| slice | content |
|---|---|
| ``SCENE`` | ego ``s, v``, opponent ``s, v`` at the reset [m, m/s] (no waypoints yet) |
| ``GTC`` | gap to collision at the reset [m] |
| ``ACTION`` | the opponent's action when it was clipped (6 normalized values, for its warning) |
| ``PATH_TERMS`` | the opponent's path: feasible, max abs curvature [1/m] |
| ``EGO_OBS`` | the ego's reset observation (16 values, float32 exactly) |
| ``STRATEGY`` | the opponent's strategy (``x2, y2, x3, y3`` [m], ``v_c`` [m/s], ``tau`` [s]) |
| ``CLIPPED`` | whether the opponent's action was clipped into ``[-1, 1]`` (a warning) |
| ``track_scalars(agent)`` | :meth:`gtp_env.envs.episode.Track.pack`'s scalars |
| ``track_buffer(agent)`` | the track's executed points, ``(9, m)`` (only the first ``n`` are read) |
"""

from __future__ import annotations

from typing import Any

import numpy as np

from gtp_env.config import AGENTS
from gtp_env.envs.actions import clipped_warning
from gtp_env.envs.observation import OBS_DIM
from gtp_env.kernels import step as kernels
from gtp_env.model.frozen import frozen
from gtp_env.model.scene import Scene, VehicleState
from gtp_env.model.strategy import STRATEGY_DIM

TRACK_SCALARS = (
    "n",
    "entered",
    "cleared",
    "inside",
    "zone_distance",
    "feasible",
    "max_abs_kappa",
    "stop_skipped",
)
"""The scalars of a :class:`gtp_env.envs.episode.Track` a record keeps, in order."""

_AGENT_INDEX = {"ego": 0, "opponent": 1}


class PreparedLayout:
    """Where each part of a prepared-episode record lies, for episodes of ``n_steps`` steps.

    Args:
        n_steps: the scenario's number of time steps (``ScenarioConfig.time.n_steps``).
    """

    SCENE = slice(0, 4)
    GTC = 4
    ACTION = slice(5, 5 + STRATEGY_DIM)
    PATH_TERMS = slice(ACTION.stop, ACTION.stop + 2)
    EGO_OBS = slice(PATH_TERMS.stop, PATH_TERMS.stop + OBS_DIM)
    STRATEGY = slice(EGO_OBS.stop, EGO_OBS.stop + STRATEGY_DIM)
    CLIPPED = STRATEGY.stop
    _TRACKS = CLIPPED + 1

    def __init__(self, n_steps: int) -> None:
        self.n_points = int(n_steps) + 1
        n_scalars, n_buffer = len(TRACK_SCALARS), len(kernels.ROWS) * self.n_points
        self._scalars = [
            slice(self._TRACKS + i * n_scalars, self._TRACKS + (i + 1) * n_scalars)
            for i in range(2)
        ]
        first = self._TRACKS + 2 * n_scalars
        self._buffers = [slice(first + i * n_buffer, first + (i + 1) * n_buffer) for i in range(2)]
        self.size = first + 2 * n_buffer
        """Length of a record (float64 entries)."""

    def empty(self) -> np.ndarray:
        """A new record (zeros)."""
        return np.zeros(self.size)

    def track_scalars(self, record: np.ndarray, agent: str) -> np.ndarray:
        """The view of ``agent``'s track scalars (:data:`TRACK_SCALARS`) in ``record``."""
        return record[self._scalars[_AGENT_INDEX[agent]]]

    def track_buffer(self, record: np.ndarray, agent: str) -> np.ndarray:
        """The ``(9, n_points)`` view of ``agent``'s track points in ``record``."""
        return record[self._buffers[_AGENT_INDEX[agent]]].reshape(len(kernels.ROWS), -1)

    def check(self, record: np.ndarray) -> np.ndarray:
        """``record`` as a float64 array of this layout's size, or a ValueError."""
        rec = np.asarray(record)
        if rec.dtype != np.float64 or rec.shape != (self.size,):
            raise ValueError(
                f"a prepared-episode record must be a float64 array of shape ({self.size},) "
                f"(from prepare_episode of an env of the same scenario), got dtype {rec.dtype} "
                f"and shape {rec.shape}"
            )
        return rec


class PreparedEpisodes:
    """The prepared one-shot episodes of the parallel environment: a mixin of
    :class:`gtp_env.envs.parallel.UnprotectedLeftTurnParallelEnv` (module docstring).
    It reads and writes the episode's bookkeeping (``_begin``, ``_tracks``, ``_gtc``, ...)."""

    @property
    def prepared_layout(self) -> PreparedLayout:
        """The layout of this env's prepared-episode records (:mod:`gtp_env.envs.prepared`)."""
        if self._layout is None:
            self._layout = PreparedLayout(self.n_steps)
        return self._layout

    def pack_prepared(self, opponent_action: Any, ego_obs: np.ndarray) -> np.ndarray:
        """Right after :meth:`reset` in one-shot mode: roll the opponent out on its action
        (its half of the static game) and pack the episode into a record
        (:mod:`gtp_env.envs.prepared`); :meth:`start_prepared` starts from it.

        Args:
            opponent_action: the opponent's action on its reset observation.
            ego_obs: the ego's reset observation.

        Raises:
            ValueError: not one-shot mode, not right after a reset, a bad action, or a reset
                scene with committed waypoints (``options={"scene": ...}``).
        """
        if self.mode != "one_shot":
            raise ValueError(f"prepared episodes are for mode='one_shot', not {self.mode!r}")
        if self._scene is None or self._steps or not self.agents or self._rolled_out:
            raise ValueError("pack_prepared: call it right after reset()")
        scene = self._scene
        if scene.ego.waypoints is not None or scene.opponent.waypoints is not None:
            raise ValueError("pack_prepared: the reset scene has committed waypoints")
        lay = self.prepared_layout
        rec = lay.empty()
        strategy, warnings = self._strategy("opponent", opponent_action)
        rec[PreparedLayout.STRATEGY] = strategy
        rec[PreparedLayout.CLIPPED] = bool(warnings)
        rec[PreparedLayout.PATH_TERMS] = self._roll_out_one_shot("opponent", strategy)
        rec[PreparedLayout.SCENE] = (scene.ego.s, scene.ego.v, scene.opponent.s, scene.opponent.v)
        rec[PreparedLayout.GTC] = self._gtc
        if warnings:  # a clipped continuous action: kept for its warning
            rec[PreparedLayout.ACTION] = opponent_action
        rec[PreparedLayout.EGO_OBS] = ego_obs
        for a in AGENTS:
            self._tracks[a].pack(lay.track_scalars(rec, a), lay.track_buffer(rec, a))
        # the opponent's rollout is in the record: this env's episode cannot go on
        self._scene, self.agents = None, []
        return rec

    def start_prepared(self, record: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        """Start the episode of a :meth:`pack_prepared` record (of this env or of a twin
        built with the same arguments): the state ``reset`` left, with the opponent
        already rolled out on the recorded action. The generator is not drawn from.

        Returns:
            ``(ego observation, ego info)``; the next :meth:`step` takes the ego's action only
            (the opponent's strategy comes from the record).
        """
        if self.mode != "one_shot":
            raise ValueError(f"prepared episodes are for mode='one_shot', not {self.mode!r}")
        lay = self.prepared_layout
        rec = lay.check(record)
        se, ve, so, vo = rec[PreparedLayout.SCENE].tolist()
        scene = frozen(
            Scene,
            config=self.cfg,
            ego=frozen(VehicleState, s=se, v=ve, waypoints=None),
            opponent=frozen(VehicleState, s=so, v=vo, waypoints=None),
            time=0.0,
        )
        tracks = self._begin(scene)
        for a in AGENTS:
            tracks[a].unpack(lay.track_scalars(rec, a), lay.track_buffer(rec, a))
        self._gtc = float(rec[PreparedLayout.GTC])
        self._collision = self._gtc <= 0.0
        feasible, kappa = rec[PreparedLayout.PATH_TERMS].tolist()
        clipped = bool(rec[PreparedLayout.CLIPPED] > 0.5)
        self._warned["opponent"] = clipped
        warnings = [clipped_warning("opponent", rec[PreparedLayout.ACTION])] if clipped else []
        self._rolled_out["opponent"] = (
            (feasible > 0.5, kappa),
            rec[PreparedLayout.STRATEGY].copy(),
            warnings,
        )
        obs = rec[PreparedLayout.EGO_OBS].astype(np.float32)
        return obs, self._info("ego", [])
