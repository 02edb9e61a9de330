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

import numpy as np

from gtp_env.envs.observation import OBS_DIM
from gtp_env.kernels import step as kernels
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
