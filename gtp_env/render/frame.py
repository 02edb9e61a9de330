"""Top-down frame renderer of the intersection (DESIGN.md section 9, rendering).

:func:`render_frame` draws one RGB frame of the scene with pygame on an
off-screen :class:`pygame.Surface` (no window, no display needed): the two
crossing roads (world frame, DESIGN.md section 2: north-south road ``|x| <= l``,
east-west road ``R <= y <= R + 2l``), lane lines, stop lines, the intersection
box (the conflict zone, lightly tinted), each vehicle's oriented box (ego red,
opponent green, as in the paper's figures), its planned path and executed
trail, its elliptic safety zone (eq. 12), and a text overlay with the time, the
current gap to collision (GTC) and G_crit.

:class:`HumanViewer` shows such frames in a pygame window (the environment's
``render_mode="human"``).

pygame is imported lazily, on the first frame, so ``import gtp_env`` never
imports it. On a Linux machine without ``DISPLAY``/``WAYLAND_DISPLAY`` the
import sets ``SDL_VIDEODRIVER=dummy`` (only if unset), so a :class:`HumanViewer`
also runs headless (drawing to nowhere) instead of failing.
"""

from __future__ import annotations

import functools
import math
import os
import sys
from collections.abc import Mapping
from typing import Any

import numpy as np

from gtp_env.config import ScenarioConfig
from gtp_env.geometry import box_corners, rear_semi_axis, safety_zone_axes, safety_zone_outline
from gtp_env.geometry.frames import intersection_centre

DEFAULT_VIEW_WIDTH = 70.0
"""Width of the world window shown by default [m]."""

EGO_COLOUR = (214, 39, 40)
"""Ego (the autonomous vehicle) body colour, red as in the paper (RGB)."""
OPPONENT_COLOUR = (34, 150, 60)
"""Opponent (the human driver) body colour, green as in the paper (RGB)."""
OTHER_COLOUR = (60, 90, 200)
"""Body colour of any other agent name (RGB)."""

_GRASS = (203, 216, 190)
_ASPHALT = (92, 94, 100)
_BOX = (112, 104, 86)
_BOX_EDGE = (226, 178, 60)
_MARK = (236, 236, 236)
_TEXT = (20, 20, 20)
_WARN = (200, 20, 20)

_ZONE_POINTS = 72
"""Vertices of a drawn safety zone."""
_PIXEL_LIMIT = 20_000.0
"""Pixel coordinates are clipped to +-this (pygame works on C ints) [px]."""

_pygame_module: Any = None


def _pygame() -> Any:
    """Import pygame once (lazily), headless-safe, without its banner."""
    global _pygame_module
    if _pygame_module is None:
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        headless = not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
        if sys.platform.startswith("linux") and headless:
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        try:
            import pygame
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise ImportError(
                "rendering needs pygame: pip install 'gtp-udrive[render]' (or pygame-ce)"
            ) from exc
        _pygame_module = pygame
    return _pygame_module


# --------------------------------------------------------------------------- #
# World -> pixel
# --------------------------------------------------------------------------- #


class _View:
    """Affine map world [m] -> pixel [px], y up in the world, down on screen."""

    def __init__(self, centre: tuple[float, float], view_width: float, size: tuple[int, int]):
        self.cx, self.cy = float(centre[0]), float(centre[1])
        self.w, self.h = size
        self.scale = self.w / view_width  # [px/m]

    def px(self, pts: np.ndarray) -> np.ndarray:
        """World points (..., 2) [m] -> pixel coordinates (..., 2) [px], clipped."""
        pts = np.asarray(pts, dtype=np.float64)
        out = np.empty(pts.shape)
        out[..., 0] = 0.5 * self.w + (pts[..., 0] - self.cx) * self.scale
        out[..., 1] = 0.5 * self.h - (pts[..., 1] - self.cy) * self.scale
        return np.clip(out, -_PIXEL_LIMIT, _PIXEL_LIMIT, out=out)

    def visible(self, pix: np.ndarray, margin: float = 2.0) -> bool:
        """Whether the pixel bounding box of ``pix`` (K, 2) meets the frame."""
        lo, hi = pix.min(axis=0), pix.max(axis=0)
        return bool(
            hi[0] >= -margin
            and lo[0] <= self.w + margin
            and hi[1] >= -margin
            and lo[1] <= self.h + margin
        )


def _pts(pix: np.ndarray) -> list[list[float]]:
    return pix.tolist()


def _ipts(pix: np.ndarray) -> list[list[int]]:
    return np.rint(pix).astype(np.int64).tolist()


# --------------------------------------------------------------------------- #
# Static background (cached per road geometry, view and size)
# --------------------------------------------------------------------------- #


def _dashes(a: float, b: float, dash: float, gap: float) -> list[tuple[float, float]]:
    """Dash intervals [m] covering [a, b], anchored at a."""
    out, s = [], a
    while s < b:
        out.append((s, min(s + dash, b)))
        s += dash + gap
    return out


@functools.lru_cache(maxsize=8)
def _background(
    size: tuple[int, int], view_width: float, centre: tuple[float, float], lane: float, R: float
) -> Any:
    pg = _pygame()
    view = _View(centre, view_width, size)
    surf = pg.Surface(size)
    surf.fill(_GRASS)
    w, h = size
    half_w = 0.5 * view_width + 5.0
    half_h = 0.5 * view_width * h / w + 5.0
    cx, cy = centre
    x_lo, x_hi, y_lo, y_hi = cx - half_w, cx + half_w, cy - half_h, cy + half_h
    y0, y1 = R, R + 2.0 * lane  # box rows [m]

    def rect(xa: float, xb: float, ya: float, yb: float, colour: tuple[int, int, int]) -> None:
        p = view.px(np.array([[xa, yb], [xb, ya]]))
        r = pg.Rect(int(round(p[0, 0])), int(round(p[0, 1])), 0, 0)
        r.width = int(round(p[1, 0])) - r.x
        r.height = int(round(p[1, 1])) - r.y
        pg.draw.rect(surf, colour, r)

    def seg(a: tuple[float, float], b: tuple[float, float], width_m: float) -> None:
        p = view.px(np.array([a, b]))
        wpx = max(1, int(round(width_m * view.scale)))
        if wpx <= 1:
            pg.draw.aaline(surf, _MARK, p[0], p[1])
        else:
            pg.draw.line(surf, _MARK, _ipts(p[:1])[0], _ipts(p[1:])[0], wpx)

    # asphalt of both roads, then the box (conflict zone) tinted
    rect(-lane, lane, y_lo, y_hi, _ASPHALT)
    rect(x_lo, x_hi, y0, y1, _ASPHALT)
    rect(-lane, lane, y0, y1, _BOX)
    box = view.px(np.array([[-lane, y0], [lane, y0], [lane, y1], [-lane, y1]]))
    for i in range(4):  # dashed amber outline of the conflict zone
        a, b = box[i], box[(i + 1) % 4]
        n = 10
        for k in range(0, n, 2):
            pg.draw.aaline(surf, _BOX_EDGE, a + (b - a) * k / n, a + (b - a) * (k + 1) / n)

    line_w = 0.15  # marking width [m]
    # solid curbs (road edges) outside the box
    for x in (-lane, lane):
        seg((x, y_lo), (x, y0), line_w)
        seg((x, y1), (x, y_hi), line_w)
    for y in (y0, y1):
        seg((x_lo, y), (-lane, y), line_w)
        seg((lane, y), (x_hi, y), line_w)
    # dashed centre lines outside the box (3 m dashes, 3 m gaps, anchored at the box)
    start = 0.5  # gap between the box edge and the first dash [m]
    for a, b in _dashes(start, max(y0 - y_lo, start), 3.0, 3.0):
        seg((0.0, y0 - a), (0.0, y0 - b), line_w)  # south arm
    for a, b in _dashes(start, max(y_hi - y1, start), 3.0, 3.0):
        seg((0.0, y1 + a), (0.0, y1 + b), line_w)  # north arm
    for a, b in _dashes(start, max(x_hi - lane, start), 3.0, 3.0):
        seg((lane + a, y0 + lane), (lane + b, y0 + lane), line_w)  # east arm
    for a, b in _dashes(start, max(-lane - x_lo, start), 3.0, 3.0):
        seg((-lane - a, y0 + lane), (-lane - b, y0 + lane), line_w)  # west arm
    # stop lines across each incoming lane at the box edge (right-hand traffic)
    stop_w = 0.4
    seg((0.0, y0 - 0.5 * stop_w), (lane, y0 - 0.5 * stop_w), stop_w)  # from the south
    seg((-lane, y1 + 0.5 * stop_w), (0.0, y1 + 0.5 * stop_w), stop_w)  # from the north
    seg((lane + 0.5 * stop_w, y0 + lane), (lane + 0.5 * stop_w, y1), stop_w)  # from the east
    seg((-lane - 0.5 * stop_w, y0), (-lane - 0.5 * stop_w, y0 + lane), stop_w)  # from the west

    # scale bar (10 m) in the lower right corner
    bar_m = 10.0 if view_width >= 25.0 else 2.0
    bar = bar_m * view.scale
    x1, yb = w - 12, h - 12
    pg.draw.line(surf, _TEXT, (int(x1 - bar), yb), (x1, yb), 2)
    for xt in (x1 - bar, x1):
        pg.draw.line(surf, _TEXT, (int(xt), yb - 4), (int(xt), yb + 1), 2)
    font = _font(max(13, min(w, h) // 36))
    if font is not None:
        label = font.render(f"{bar_m:g} m", True, _TEXT)
        surf.blit(
            label, (int(x1 - 0.5 * bar - 0.5 * label.get_width()), yb - 6 - label.get_height())
        )
    return surf


def _font(px: int) -> Any:
    """pygame's default font at ``px`` pixels, or None if fonts are unavailable.

    Fonts are cached; the cache is dropped when the font module was shut down
    in between (e.g. by a ``pygame.quit()`` elsewhere), as old fonts are then dead.
    """
    pg = _pygame()
    try:
        if not pg.font.get_init():
            _font_cached.cache_clear()
            pg.font.init()
    except Exception:  # noqa: BLE001 - no text is better than no frame
        return None
    return _font_cached(px)


@functools.lru_cache(maxsize=8)
def _font_cached(px: int) -> Any:
    try:
        return _pygame().font.Font(None, px)
    except Exception:  # noqa: BLE001 - no text is better than no frame
        return None


# --------------------------------------------------------------------------- #
# Frame
# --------------------------------------------------------------------------- #


def _colour(agent: str) -> tuple[int, int, int]:
    return {"ego": EGO_COLOUR, "opponent": OPPONENT_COLOUR}.get(agent, OTHER_COLOUR)


def _mix(c: tuple[int, int, int], other: tuple[int, int, int], t: float) -> tuple[int, int, int]:
    """Colour ``c`` moved a share ``t`` towards ``other``."""
    return tuple(int(round(a + (b - a) * t)) for a, b in zip(c, other, strict=True))  # type: ignore[return-value]


def _check_vehicle(agent: str, veh: Any) -> tuple[float, float, float, float]:
    if not isinstance(veh, Mapping):
        raise ValueError(f"vehicles[{agent!r}] must be a mapping, got {type(veh).__name__}")
    vals = []
    for key in ("x", "y", "theta", "v"):
        if key not in veh:
            raise ValueError(
                f"vehicles[{agent!r}] needs key {key!r} (x, y [m], theta [rad], v [m/s])"
            )
        try:
            val = float(veh[key])
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"vehicles[{agent!r}][{key!r}] must be a number, got {veh[key]!r}"
            ) from exc
        if not math.isfinite(val):
            raise ValueError(f"vehicles[{agent!r}][{key!r}] must be finite, got {val}")
        vals.append(val)
    if vals[3] < 0:
        raise ValueError(f"vehicles[{agent!r}]['v'] must be >= 0 [m/s], got {vals[3]}")
    return vals[0], vals[1], vals[2], vals[3]


def _polyline(veh: Mapping[str, Any], key: str, agent: str) -> np.ndarray | None:
    pts = veh.get(key)
    if pts is None:
        return None
    arr = np.asarray(pts, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"vehicles[{agent!r}][{key!r}] must have shape (K, 2), got {arr.shape}")
    arr = arr[np.all(np.isfinite(arr), axis=1)]
    return arr if arr.shape[0] >= 2 else None


def _check_size(size: Any) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"size must be (width, height) in pixels, got {size!r}") from exc
    if w < 16 or h < 16:
        raise ValueError(f"size must be at least (16, 16) pixels, got {size!r}")
    return w, h


def render_frame(
    cfg: ScenarioConfig,
    vehicles: Mapping[str, Mapping[str, Any]],
    gtc: float | None,
    time: float,
    size: tuple[int, int] = (600, 600),
    *,
    view_width: float = DEFAULT_VIEW_WIDTH,
    centre: tuple[float, float] | None = None,
    safety_zones: bool = True,
    text: bool = True,
) -> np.ndarray:
    """Draw one top-down frame of the scene.

    Args:
        cfg: the scenario (road geometry, vehicle bodies, safety parameters).
        vehicles: per agent (``"ego"``, ``"opponent"``; other names are drawn in
            blue with the ego's body) a mapping with ``"x"``, ``"y"`` [m],
            ``"theta"`` [rad] (world pose of the centre), ``"v"`` [m/s], and
            optionally ``"path"`` (planned path, (K, 2) world points [m], thin
            line) and ``"trail"`` (executed positions, (K, 2) [m]), each may be None.
        gtc: current gap to collision [m] (eqs. 7-8), or None if unknown.
        time: episode time shown in the overlay [s].
        size: (width, height) of the frame [px].
        view_width: width of the world window [m]; the height follows the aspect.
        centre: world point at the frame centre [m]; default the intersection
            centre (0, R + l).
        safety_zones: draw the elliptic safety zones (eq. 12).
        text: draw the text overlay (time, GTC, G_crit, speeds).

    Returns:
        The frame, shape (height, width, 3), dtype uint8, C-contiguous.

    Raises:
        ValueError: on a malformed vehicle entry, size or view width.
    """
    w, h = _check_size(size)
    if not (isinstance(view_width, (int, float)) and math.isfinite(view_width) and view_width > 0):
        raise ValueError(f"view_width must be a positive number [m], got {view_width!r}")
    lane, R = cfg.road.lane_width, cfg.road.R
    if centre is None:
        centre = intersection_centre(lane, R)
    centre = (float(centre[0]), float(centre[1]))
    states = {agent: _check_vehicle(agent, veh) for agent, veh in vehicles.items()}

    pg = _pygame()
    gfx = _gfxdraw()
    surf = _background((w, h), float(view_width), centre, float(lane), float(R)).copy()
    view = _View(centre, float(view_width), (w, h))
    thin = max(1, int(round(h / 300)))

    # planned paths (thin) and trails (thicker, darker), under everything else
    for agent, veh in vehicles.items():
        col = _colour(agent)
        path = _polyline(veh, "path", agent)
        if path is not None:
            pix = view.px(path)
            if view.visible(pix):
                pg.draw.aalines(surf, _mix(col, (255, 255, 255), 0.3), False, _pts(pix))
        trail = _polyline(veh, "trail", agent)
        if trail is not None:
            pix = view.px(trail)
            if view.visible(pix):
                pg.draw.lines(surf, _mix(col, (0, 0, 0), 0.25), False, _ipts(pix), thin + 1)

    # safety zones (eqs. 10-12), translucent: the zone the payoff tests, stretched by
    # TTC * v ahead of the centre only (gtp_env.geometry.safety_zone_outline)
    if safety_zones:
        for agent, (x, y, th, v) in states.items():
            pix = view.px(zone_outline(cfg, agent, x, y, th, v))
            if not view.visible(pix):
                continue
            col = _colour(agent)
            ipix = _ipts(pix)
            if gfx is not None:
                gfx.filled_polygon(surf, ipix, (*col, 56))
            pg.draw.aalines(surf, _mix(col, (255, 255, 255), 0.2), True, _pts(pix))

    # vehicle boxes with a windscreen marking the front
    for agent, (x, y, th, _v) in states.items():
        body = _body(cfg, agent)
        corners = box_corners(x, y, th, body.length, body.width)
        pix = view.px(corners)
        if not view.visible(pix):
            continue
        col = _colour(agent)
        pg.draw.polygon(surf, col, _ipts(pix))
        pg.draw.aalines(surf, _mix(col, (0, 0, 0), 0.55), True, _pts(pix))
        # windscreen: a band across the box at 60-78 % of the length from the rear
        fr, fl, rl, rr = corners
        a, b = 0.6, 0.78
        ws = np.array(
            [rr + (fr - rr) * a, rl + (fl - rl) * a, rl + (fl - rl) * b, rr + (fr - rr) * b]
        )
        inset = 0.18 * (ws[[1, 0, 3, 2]] - ws)
        pg.draw.polygon(surf, _mix(col, (255, 255, 255), 0.65), _ipts(view.px(ws + inset)))

    if text:
        _overlay(surf, cfg, states, gtc, time)

    return _to_array(surf)


def _to_array(surf: Any) -> np.ndarray:
    """Surface -> (H, W, 3) uint8 RGB array.

    Reads the surface's pixel buffer channel by channel (faster than
    ``surfarray.array3d(...).transpose``);
    falls back to ``array3d`` for pixel formats other than 8-bit channels in
    32-bit pixels.
    """
    pg = _pygame()
    w, h = surf.get_size()
    shifts = surf.get_shifts()[:3]
    if surf.get_bytesize() != 4 or any(s % 8 for s in shifts):
        return np.ascontiguousarray(pg.surfarray.array3d(surf).transpose(1, 0, 2))
    little = sys.byteorder == "little"
    offsets = [s // 8 if little else 3 - s // 8 for s in shifts]
    buf = surf.get_buffer()
    try:
        raw = np.frombuffer(buf.raw, dtype=np.uint8).reshape(h, surf.get_pitch())
        out = np.empty((h, w, 3), dtype=np.uint8)
        for c, off in enumerate(offsets):
            out[:, :, c] = raw[:, off : 4 * w : 4]
    finally:
        del buf
    return out


def zone_outline(
    cfg: ScenarioConfig, agent: str, x: float, y: float, theta: float, v: float
) -> np.ndarray:
    """The boundary of ``agent``'s safety zone at pose ``(x, y, theta)`` [m, m, rad] and
    speed ``v`` [m/s], world points (K, 2) [m]: ``D = L/2 + TTC v`` ahead, ``L/2 + d_safe``
    behind, ``W/2 + d_safe`` across (eq. 12 with the rear semi-axis, as the payoff tests
    it), by :func:`gtp_env.geometry.safety_zone_outline`. The figures of
    :mod:`gtp_env.render.plots` draw the same."""
    body = _body(cfg, agent)
    D, d = safety_zone_axes(body.length, body.width, v, cfg.safety.ttc, cfg.safety.d_safe)
    rear = rear_semi_axis(body.length, cfg.safety.d_safe)
    return safety_zone_outline(x, y, theta, float(D), float(d), rear, n=_ZONE_POINTS)


def _body(cfg: ScenarioConfig, agent: str) -> Any:
    return cfg.player(agent).vehicle if agent in ("ego", "opponent") else cfg.ego.vehicle


@functools.lru_cache(maxsize=1)
def _gfxdraw() -> Any:
    try:
        import pygame.gfxdraw as gfx
    except ImportError:  # pragma: no cover - gfxdraw ships with pygame and pygame-ce
        return None
    return gfx


def _overlay(
    surf: Any,
    cfg: ScenarioConfig,
    states: Mapping[str, tuple[float, float, float, float]],
    gtc: float | None,
    time: float,
) -> None:
    """Text box in the top-left corner: time, GTC vs G_crit, speeds."""
    pg = _pygame()
    h = surf.get_height()
    font = _font(max(13, h // 27))
    if font is None:
        return
    g_crit = cfg.safety.g_crit
    lines: list[tuple[str, tuple[int, int, int]]] = [(f"t = {float(time):.2f} s", _TEXT)]
    if gtc is None or not math.isfinite(float(gtc)):
        lines.append(("GTC = n/a", _TEXT))
    else:
        g = float(gtc)
        tag = "  COLLISION" if g <= 0.0 else ""
        lines.append((f"GTC = {g:.2f} m{tag}", _WARN if g < g_crit else _TEXT))
    lines.append((f"G_crit = {g_crit:g} m", _TEXT))
    names = {"ego": "ego", "opponent": "opp"}
    for agent, (_x, _y, _th, v) in states.items():
        lines.append(
            (f"{names.get(agent, agent)}: {v:.2f} m/s", _mix(_colour(agent), (0, 0, 0), 0.2))
        )
    rendered = [font.render(s, True, c) for s, c in lines]
    pad, gap = 6, 2
    bw = max(r.get_width() for r in rendered) + 2 * pad
    bh = sum(r.get_height() for r in rendered) + gap * (len(rendered) - 1) + 2 * pad
    panel = pg.Surface((bw, bh), pg.SRCALPHA)
    panel.fill((255, 255, 255, 210))
    surf.blit(panel, (6, 6))
    y = 6 + pad
    for r in rendered:
        surf.blit(r, (6 + pad, y))
        y += r.get_height() + gap


# --------------------------------------------------------------------------- #
# Window
# --------------------------------------------------------------------------- #


class HumanViewer:
    """A pygame window that shows rendered frames (``render_mode="human"``).

    The window opens on the first :meth:`show`, sized to the frame. Closing it
    (the window's close button) makes :meth:`show` return False from then on.

    Args:
        title: window caption.
        fps: if set, :meth:`show` waits so that frames come at most this often
            [frames/s] (real-time playback); None shows them as fast as they come.
    """

    def __init__(self, title: str = "GTP-UDrive", fps: float | None = None):
        if fps is not None and not (math.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be a positive number or None, got {fps!r}")
        self.title = title
        self.fps = fps
        self._screen: Any = None
        self._clock: Any = None
        self._closed = False

    @property
    def is_open(self) -> bool:
        """Whether the window is open."""
        return self._screen is not None and not self._closed

    def show(self, frame: np.ndarray) -> bool:
        """Display ``frame`` ((H, W, 3) uint8); returns False once the user closed the window."""
        if self._closed:
            return False
        frame = np.asarray(frame)
        if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(
                f"frame must be a (H, W, 3) uint8 array, got {frame.dtype} {frame.shape}"
            )
        pg = _pygame()
        h, w = frame.shape[:2]
        if self._screen is None or self._screen.get_size() != (w, h):
            try:
                pg.display.init()
                self._screen = pg.display.set_mode((w, h))
            except pg.error as exc:
                raise RuntimeError(
                    f"cannot open a pygame window ({exc}); on a machine without a display use "
                    "render_mode='rgb_array' or set SDL_VIDEODRIVER=dummy"
                ) from exc
            pg.display.set_caption(self.title)
            self._clock = pg.time.Clock()
        for event in pg.event.get():
            if event.type == pg.QUIT:
                self.close()
                return False
        pg.surfarray.blit_array(self._screen, frame.transpose(1, 0, 2))
        pg.display.flip()
        if self.fps is not None:
            self._clock.tick(self.fps)
        return True

    def close(self) -> None:
        """Close the window (safe to call twice)."""
        if self._screen is not None:
            pg = _pygame()
            pg.display.quit()
            self._screen = None
        self._closed = True

    def __enter__(self) -> HumanViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
