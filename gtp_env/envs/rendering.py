"""Rendering of the parallel environment: ``render_mode="rgb_array"`` frames and the
``"human"`` window (:mod:`gtp_env.render.viewer` draws them).

:class:`Rendering` is a mixin of
:class:`gtp_env.envs.parallel.UnprotectedLeftTurnParallelEnv`: it reads the episode's
tracks (``_tracks``), last strategies (``_strategies``), gap to collision (``_gtc``)
and scene (``_scene``).
"""

from __future__ import annotations

import gymnasium
import numpy as np

from gtp_env.config import AGENTS
from gtp_env.geometry.frames import to_world
from gtp_env.model.paths import build_paths
from gtp_env.render.viewer import PATH_AHEAD, PATH_STEP, Window, render_frame


class Rendering:
    """``render``, ``close`` and the frame of the current instant (module docstring)."""

    def render(self) -> np.ndarray | None:
        """An (H, W, 3) uint8 frame in ``"rgb_array"`` mode; shows it in ``"human"`` mode."""
        if self.render_mode is None:
            gymnasium.logger.warn(
                "You are calling render method without specifying any render mode "
                "(pass render_mode='rgb_array' or 'human' to the constructor)."
            )
            return None
        if self._scene is None:
            raise RuntimeError("call reset() before render()")
        if self.render_mode == "rgb_array":
            return self._frame()
        self._show(wait=False)
        return None

    def _show(self, wait: bool) -> None:
        if self._window is None:
            self._window = Window(f"GTP-UDrive ({self.cfg.name}, {self.mode})")
        self._window.show(self._frame(), self.metadata["render_fps"] if wait else None)

    def _frame(self) -> np.ndarray:
        vehicles = {}
        for a in AGENTS:
            tr = self._tracks[a]
            trail = np.stack([tr.column("x"), tr.column("y")], axis=1)
            vehicles[a] = {
                "x": tr.last("x"),
                "y": tr.last("y"),
                "theta": tr.last("theta"),
                "v": tr.last("v"),
                "path": self._planned_path(a),
                "trail": trail,
            }
        return render_frame(
            self.cfg, vehicles, float(self._gtc), float(self._scene.time), size=self.render_size
        )

    def _planned_path(self, agent: str) -> np.ndarray | None:
        """(K, 2) world points of the path of the agent's last strategy, ahead of it [m]."""
        strategy = self._strategies[agent]
        if strategy is None:
            return None
        player, road = self.cfg.player(agent), self.cfg.road
        path = build_paths(player.route, strategy[None, :4], road.lane_width, road.R)
        s = self._tracks[agent].last("s") + np.arange(0.0, PATH_AHEAD + PATH_STEP, PATH_STEP)
        s = np.minimum(s, path.s_end[0])
        xc, yc, thc, _ = path.sample(s[None, :])
        x, y, _ = to_world(xc[0], yc[0], thc[0], player.approach, road.lane_width, road.R)
        return np.stack([x, y], axis=1)

    def close(self) -> None:
        """Close the window, if any (safe to call more than once)."""
        if self._window is not None:
            self._window.close()
            self._window = None
