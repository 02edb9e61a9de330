"""Write rendered frames to an MP4 or GIF file, and record whole episodes.

:func:`write_video` streams frames ((H, W, 3) uint8, as returned by
:func:`gtp_env.render.frame.render_frame` or ``env.render()``) to

- ``.mp4``: H.264 (yuv420p) through the ffmpeg binary of ``imageio-ffmpeg``;
  frames of odd width or height are padded by one edge pixel (H.264 in 4:2:0
  needs even sizes);
- ``.gif``: through Pillow (a matplotlib dependency), one 256-colour palette
  per frame (fast octree quantization), looping forever. GIF stores frame delays in 1/100 s, so
  the delay is ``round(100 / fps)`` centiseconds; Pillow merges identical
  consecutive frames into one longer frame (same total duration).

Files are written atomically: to a hidden temporary file in the target
folder, renamed over the target (``os.replace``) only once complete, removed on
any error. :func:`record_episode` runs a PettingZoo parallel environment with
``render_mode="rgb_array"`` and writes its frames.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gtp_env.io import atomic_path

VIDEO_SUFFIXES = (".mp4", ".gif")
"""File suffixes :func:`write_video` understands."""


def _check_frame(frame: Any, i: int, shape: tuple[int, ...] | None) -> np.ndarray:
    if not isinstance(frame, np.ndarray):
        raise ValueError(f"frame {i} must be a numpy array, got {type(frame).__name__}")
    if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
        raise ValueError(
            f"frame {i} must be an (H, W, 3) uint8 RGB array, got dtype {frame.dtype} "
            f"shape {frame.shape}"
        )
    if frame.shape[0] < 1 or frame.shape[1] < 1:
        raise ValueError(f"frame {i} is empty: shape {frame.shape}")
    if shape is not None and frame.shape != shape:
        raise ValueError(
            f"frame {i} has shape {frame.shape} but frame 0 has {shape}; all frames must "
            "have the same size"
        )
    return frame


def _checked(frames: Iterable[np.ndarray]) -> Iterator[np.ndarray]:
    """Frames validated one by one as they are consumed (works on generators)."""
    if isinstance(frames, np.ndarray) and frames.ndim != 4:
        raise ValueError(f"frames as one array must have shape (N, H, W, 3), got {frames.shape}")
    shape = None
    n = 0
    for i, frame in enumerate(frames):
        frame = _check_frame(frame, i, shape)
        shape = frame.shape
        n += 1
        yield frame
    if n == 0:
        raise ValueError("no frames to write")


def _write_mp4(frames: Iterator[np.ndarray], path: Path, fps: float, quality: float) -> int:
    import imageio_ffmpeg

    writer = None
    n = 0
    try:
        for frame in frames:
            h, w = frame.shape[:2]
            ph, pw = h % 2, w % 2
            if ph or pw:
                frame = np.pad(frame, ((0, ph), (0, pw), (0, 0)), mode="edge")
            if writer is None:
                writer = imageio_ffmpeg.write_frames(
                    str(path),
                    (w + pw, h + ph),
                    fps=fps,
                    quality=quality,
                    pix_fmt_in="rgb24",
                    pix_fmt_out="yuv420p",
                    macro_block_size=1,
                    ffmpeg_log_level="error",
                    output_params=["-movflags", "+faststart"],
                )
                writer.send(None)
            writer.send(np.ascontiguousarray(frame))
            n += 1
    finally:
        if writer is not None:
            writer.close()
    return n


def _write_gif(frames: Iterator[np.ndarray], path: Path, fps: float) -> int:
    from PIL import Image

    # quantize as frames come (a P-mode frame takes a third of the memory of RGB); fast
    # octree, about one level of 255 off on rendered frames
    images = [
        Image.fromarray(f).quantize(colors=256, method=Image.Quantize.FASTOCTREE) for f in frames
    ]
    delay_ms = 10 * max(1, round(100.0 / fps))  # GIF delays are in 1/100 s
    images[0].save(
        path,
        format="GIF",
        save_all=True,
        append_images=images[1:],
        duration=delay_ms,
        loop=0,
        optimize=False,
    )
    return len(images)


def write_video(
    frames: Iterable[np.ndarray],
    path: str | os.PathLike[str],
    fps: float = 20,
    *,
    quality: float = 8,
) -> Path:
    """Write frames to an MP4 or GIF file, chosen by the suffix of ``path``.

    Args:
        frames: (H, W, 3) uint8 RGB arrays, all of the same size; a list, an
            (N, H, W, 3) array or a generator (frames are streamed to MP4).
        path: target file, ``.mp4`` or ``.gif`` (case-insensitive).
        fps: frame rate [frames/s], > 0.
        quality: MP4 quality from 1 to 10 (imageio-ffmpeg's scale; 8 is an
            H.264 CRF of 10, visually lossless for these flat frames). Unused for GIF.

    Returns:
        The written path.

    Raises:
        ValueError: for another suffix, a non-positive fps, a bad quality, no
            frames, a frame that is not (H, W, 3) uint8 or a frame of a different
            size than the first. The target is then left untouched.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(
            f"unsupported video format {path.suffix!r} for {str(path)!r}; use one of {VIDEO_SUFFIXES}"
        )
    if (
        isinstance(fps, bool)
        or not isinstance(fps, (int, float))
        or not math.isfinite(fps)
        or fps <= 0
    ):
        raise ValueError(f"fps must be a positive number [frames/s], got {fps!r}")
    if not (isinstance(quality, (int, float)) and 1 <= quality <= 10):
        raise ValueError(f"quality must lie in [1, 10], got {quality!r}")
    with atomic_path(path) as tmp:
        if suffix == ".mp4":
            _write_mp4(_checked(frames), tmp, float(fps), float(quality))
        else:
            _write_gif(_checked(frames), tmp, float(fps))
    return path


# --------------------------------------------------------------------------- #
# Episodes
# --------------------------------------------------------------------------- #


@dataclass
class RecordedEpisode:
    """Summary of an episode recorded by :func:`record_episode`."""

    path: Path
    """The written video."""
    n_frames: int
    """Frames written (the reset frame plus one per step)."""
    n_steps: int
    """Environment steps taken."""
    returns: dict[str, float] = field(default_factory=dict)
    """Sum of each agent's rewards."""
    final_infos: dict[str, Any] = field(default_factory=dict)
    """The infos of the last step."""


def record_episode(
    env: Any,
    policy_fn: Callable[[Mapping[str, Any], Mapping[str, Any]], Mapping[str, Any]],
    path: str | os.PathLike[str],
    seed: int | None = 0,
    fps: float = 20,
    *,
    max_steps: int = 100_000,
) -> RecordedEpisode:
    """Run one episode of a PettingZoo parallel environment and write it as a video.

    The environment must have been made with ``render_mode="rgb_array"``. One
    frame is taken after the reset and one after every step, so the video's
    time scale is one env step per frame: in receding mode (a decision every
    0.5 s) ``fps=2`` plays in real time.

    Args:
        env: a PettingZoo ``ParallelEnv``.
        policy_fn: ``policy_fn(observations, infos) -> actions`` (dicts keyed
            by agent), called once per step with the current live agents' data.
        path: ``.mp4`` or ``.gif`` target.
        seed: reset seed.
        fps: frame rate of the video [frames/s].
        max_steps: stop after this many steps even if agents remain.

    Returns:
        A :class:`RecordedEpisode` summary.

    Raises:
        ValueError: if the environment does not render RGB arrays, or on a bad
            path or fps (as :func:`write_video`).
    """
    mode = getattr(env, "render_mode", "rgb_array")
    if mode != "rgb_array":
        raise ValueError(
            f"record_episode needs an env made with render_mode='rgb_array', got {mode!r}"
        )
    path = Path(path)
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise ValueError(f"unsupported video format {path.suffix!r}; use one of {VIDEO_SUFFIXES}")
    stats: dict[str, Any] = {"steps": 0, "frames": 0, "returns": {}, "infos": {}}

    def frames() -> Iterator[np.ndarray]:
        obs, infos = env.reset(seed=seed)
        stats["infos"] = infos
        yield _render(env)
        stats["frames"] += 1
        while env.agents and stats["steps"] < max_steps:
            actions = policy_fn(obs, infos)
            obs, rewards, _term, _trunc, infos = env.step(actions)
            stats["steps"] += 1
            stats["infos"] = infos
            for agent, r in rewards.items():
                stats["returns"][agent] = stats["returns"].get(agent, 0.0) + float(r)
            yield _render(env)
            stats["frames"] += 1

    write_video(frames(), path, fps=fps)
    return RecordedEpisode(
        path=path,
        n_frames=stats["frames"],
        n_steps=stats["steps"],
        returns=stats["returns"],
        final_infos=stats["infos"],
    )


def _render(env: Any) -> np.ndarray:
    frame = env.render()
    if frame is None:
        raise ValueError("env.render() returned None; make the env with render_mode='rgb_array'")
    return np.asarray(frame)
