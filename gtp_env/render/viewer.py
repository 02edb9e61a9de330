"""Rendering glue: what the environment hands to :func:`gtp_env.render.frame.render_frame`, and a window.

The drawing itself lives in :mod:`gtp_env.render.frame` (imported on first use, so
the environment works without pygame until it is asked for a frame). The
contract::

    render_frame(cfg: ScenarioConfig, vehicles: dict[str, dict], gtc: float | None,
                 time: float, size: tuple[int, int] = (600, 600)) -> np.ndarray  # (H, W, 3) uint8

with ``vehicles[agent] = {"x", "y", "theta", "v"`` (world pose [m, m, rad] and
speed [m/s]), ``"path"``: (K, 2) world points of its planned path or None,
``"trail"``: (K, 2) executed world points or None ``}``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

PATH_AHEAD = 60.0
"""Length of the planned path drawn ahead of a vehicle [m]."""
PATH_STEP = 0.5
"""Spacing of the planned path's points [m]."""


def render_frame(*args: Any, **kwargs: Any) -> np.ndarray:
    """Call :func:`gtp_env.render.frame.render_frame` (imported on first use)."""
    from gtp_env.render.frame import render_frame as draw

    return draw(*args, **kwargs)


class Window:
    """A window for the ``"human"`` render mode (:class:`gtp_env.render.frame.HumanViewer`), paced.

    Args:
        title: the window's caption.
    """

    def __init__(self, title: str = "GTP-UDrive") -> None:
        self.title = title
        self._viewer: Any = None
        self._last = 0.0

    def show(self, frame: np.ndarray, fps: float | None = None) -> None:
        """Display ``frame``; with ``fps``, first wait until ``1 / fps`` s after the last frame."""
        if self._viewer is None:
            from gtp_env.render.frame import HumanViewer

            self._viewer = HumanViewer(self.title)
        if fps:
            wait = self._last + 1.0 / fps - time.monotonic()
            if wait > 0:
                time.sleep(wait)
        self._viewer.show(frame)
        self._last = time.monotonic()

    def close(self) -> None:
        """Close the window (safe to call more than once)."""
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def __getstate__(self) -> dict[str, Any]:
        # a pickled window is a closed window
        return {"title": self.title, "_viewer": None, "_last": 0.0}
