"""Renderer, publication figures and video writer (gtp_env.render.frame, .plots, .video)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from gtp_env.config import load_scenario
from gtp_env.geometry.frames import intersection_centre
from gtp_env.model.scene import evaluate, initial_scene
from gtp_env.render import plots
from gtp_env.render.frame import DEFAULT_VIEW_WIDTH, render_frame
from gtp_env.render.video import RecordedEpisode, record_episode, write_video

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def nominal():
    """(cfg, payoffs, ego, opp) of the paper's nominal case (they collide)."""
    cfg = load_scenario("nominal")
    scene = initial_scene(cfg, 0)
    payoffs, ego, opp = evaluate(scene, scene.nominal("ego"), scene.nominal("opponent"))
    return cfg, payoffs, ego, opp


def _vehicles(ego, opp, k: int) -> dict[str, dict]:
    out = {}
    for name, tr in (("ego", ego), ("opponent", opp)):
        pts = np.stack([tr.x[0], tr.y[0]], axis=1)
        out[name] = {"x": tr.x[0, k], "y": tr.y[0, k], "theta": tr.theta[0, k],
                     "v": tr.v[0, k], "path": pts[k:], "trail": pts[: k + 1]}  # fmt: skip
    return out


def _pixel(cfg, x: float, y: float, size: tuple[int, int], view_width: float = DEFAULT_VIEW_WIDTH):
    """(row, col) of world point (x, y) in a default-centred frame."""
    cx, cy = intersection_centre(cfg.road.lane_width, cfg.road.R)
    scale = size[0] / view_width
    return int(size[1] / 2 - (y - cy) * scale), int(size[0] / 2 + (x - cx) * scale)


# --------------------------------------------------------------------------- #
# render_frame
# --------------------------------------------------------------------------- #


def test_render_frame_shape_dtype_and_content(nominal):
    cfg, _p, ego, opp = nominal
    frame = render_frame(cfg, _vehicles(ego, opp, 140), 12.3, 7.0, size=(320, 240))
    assert frame.shape == (240, 320, 3)
    assert frame.dtype == np.uint8
    assert frame.flags["C_CONTIGUOUS"]
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20  # not a constant image


@pytest.mark.parametrize("k", [130, 150])
def test_vehicles_drawn_where_they_are(nominal, k):
    cfg, _p, ego, opp = nominal
    size = (600, 600)
    frame = render_frame(cfg, _vehicles(ego, opp, k), None, float(ego.t[k]), size=size)
    r, c = _pixel(cfg, ego.x[0, k], ego.y[0, k], size)
    red = frame[r, c].astype(int)
    assert red[0] > 150 and red[1] < 100 and red[2] < 100, red
    r, c = _pixel(cfg, opp.x[0, k], opp.y[0, k], size)
    green = frame[r, c].astype(int)
    assert green[1] > 110 and green[1] > green[0] + 50 and green[1] > green[2] + 50, green


def test_render_frame_options_and_far_vehicles(nominal):
    cfg, _p, ego, opp = nominal
    vehicles = _vehicles(ego, opp, 0)  # both far outside the 70 m view
    vehicles["ego"]["path"] = None
    a = render_frame(cfg, vehicles, None, 0.0)
    b = render_frame(cfg, vehicles, 190.0, 0.0, text=False, safety_zones=False, view_width=500.0)
    assert a.shape == b.shape == (600, 600, 3)
    assert not np.array_equal(a, b)
    # the road alone (no vehicles) is grey asphalt at the intersection centre
    empty = render_frame(cfg, {}, None, 0.0, text=False)
    centre = empty[300, 300].astype(int)
    assert abs(centre[0] - centre[1]) < 30 and centre.max() < 160


def test_fast_pixel_readout_matches_surfarray(nominal):
    from gtp_env.render import frame as render

    pg = render._pygame()
    surf = pg.Surface((37, 23))
    rng = np.random.default_rng(0)
    pg.surfarray.blit_array(surf, rng.integers(0, 256, (37, 23, 3), dtype=np.uint8))
    expect = pg.surfarray.array3d(surf).transpose(1, 0, 2)
    np.testing.assert_array_equal(render._to_array(surf), expect)


@pytest.mark.parametrize(
    ("vehicles", "size", "match"),
    [
        ({"ego": {"x": 0.0, "y": 80.0, "theta": 0.0}}, (100, 100), "needs key 'v'"),
        ({"ego": {"x": np.nan, "y": 80.0, "theta": 0.0, "v": 1.0}}, (100, 100), "finite"),
        (
            {"ego": {"x": 0.0, "y": 80.0, "theta": 0.0, "v": 1.0, "path": np.zeros((3, 3))}},
            (100, 100),
            "shape",
        ),  # fmt: skip
        ({}, (5, 100), "size"),
    ],
)
def test_render_frame_rejects_bad_input(nominal, vehicles, size, match):
    with pytest.raises(ValueError, match=match):
        render_frame(nominal[0], vehicles, None, 0.0, size=size)


def test_headless_lazy_import_and_viewer():
    """`import gtp_env` does not import pygame; frames and the window work with no display."""
    code = textwrap.dedent(
        """
        import sys
        import gtp_env, gtp_env.render.frame, gtp_env.render.plots, gtp_env.render.video
        assert "pygame" not in sys.modules, "pygame imported eagerly"
        from gtp_env.config import load_scenario
        from gtp_env.render.frame import HumanViewer, render_frame
        cfg = load_scenario("nominal")
        v = {"ego": {"x": 1.75, "y": 75.0, "theta": 1.5708, "v": 5.0}}
        frame = render_frame(cfg, v, 3.0, 1.0, size=(200, 160))
        assert frame.shape == (160, 200, 3)
        viewer = HumanViewer(fps=None)
        assert viewer.show(frame) and viewer.is_open
        viewer.close()
        assert not viewer.show(frame)
        print("ok")
        """
    )
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["SDL_VIDEODRIVER"] = "dummy"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True,
                         text=True, timeout=120)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("ok")


# --------------------------------------------------------------------------- #
# plots
# --------------------------------------------------------------------------- #


def test_gtc_over_time_matches_payoffs(nominal):
    cfg, payoffs, ego, opp = nominal
    g = plots.gtc_over_time(ego, opp)
    assert g.shape == ego.t.shape
    assert np.all(g >= 0)
    assert g.min() == pytest.approx(payoffs.min_gtc[0, 0], abs=1e-9)
    t_crit, g_min = plots.critical_instant(ego, opp)
    assert t_crit == pytest.approx(payoffs.t_min_gtc[0, 0])
    assert g_min == 0.0  # the nominal case collides


def test_plot_trajectories(nominal):
    cfg, _p, ego, opp = nominal
    t_impact, _ = plots.critical_instant(ego, opp)
    fig = plots.plot_trajectories(cfg, ego, opp, t_impact, title="nominal")
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    gids = {line.get_gid() for line in ax.get_lines()}
    assert {"path_ego", "path_opponent"} <= gids
    zones = [p for p in ax.patches if str(p.get_gid()).startswith("zone_")]
    assert len(zones) == 4  # fill + outline per vehicle
    assert ax.get_aspect() == 1.0
    assert ax.get_title() == "nominal"
    x0, x1 = ax.get_xlim()
    assert x1 - x0 == pytest.approx(44.0)


# Points around a fast car (10 m/s: D = 21.95 m ahead; 2.15 m behind, 1.15 m across) in
# its frame (along, across) [m]: inside and just outside the zone the payoff tests, on
# every side. The old symmetric ellipse (D on both sides) covered the rear points at -5 m.
ZONE_POINTS_INSIDE = [(10.0, 0.0), (0.0, 1.08), (-2.07, 0.0), (-2.05, 0.3), (18.0, 0.5)]
ZONE_POINTS_OUTSIDE = [(23.0, 0.0), (2.0, 1.3), (-1.0, 1.3), (-2.35, 0.0), (-5.0, 0.0),
                       (-12.0, 0.3)]  # fmt: skip


def _zone_scene(v: float = 10.0):
    """A car on the ego's approach lane at 10 m/s heading north-east, and the world points
    of ZONE_POINTS_* with the payoff's verdict (ellipse_value > 0) for each."""
    from gtp_env.geometry import ellipse_value, rear_semi_axis, safety_zone_axes

    cfg = load_scenario("default")
    body = cfg.ego.vehicle
    x, y, th = 1.75, 60.0, 1.2
    D, d = safety_zone_axes(body.length, body.width, v, cfg.safety.ttc, cfg.safety.d_safe)
    rear = rear_semi_axis(body.length, cfg.safety.d_safe)
    c, s = np.cos(th), np.sin(th)
    pts = np.array(ZONE_POINTS_INSIDE + ZONE_POINTS_OUTSIDE)
    world = np.stack([x + c * pts[:, 0] - s * pts[:, 1], y + s * pts[:, 0] + c * pts[:, 1]], 1)
    inside = ellipse_value(world[None], x, y, th, D, d, semi_major_rear=rear)[0] > 0
    expected = np.r_[
        np.ones(len(ZONE_POINTS_INSIDE), bool), np.zeros(len(ZONE_POINTS_OUTSIDE), bool)
    ]
    np.testing.assert_array_equal(inside, expected)  # the payoff's own verdict
    return cfg, {"x": x, "y": y, "theta": th, "v": v}, world, inside


def test_frame_draws_the_zone_the_payoff_tests():
    """A world point the frame tints as the ego's zone is inside the zone for the payoff
    (ellipse_value with the rear semi-axis), and a point just outside is left untinted, on
    every side of a fast car (behind it: 0.2 m past the rear semi-axis)."""
    cfg, car, world, inside = _zone_scene()
    size, view = (1200, 1200), 40.0  # 30 px/m
    centre = (car["x"] + 5.5 * np.cos(car["theta"]), car["y"] + 5.5 * np.sin(car["theta"]))
    kw = {"size": size, "view_width": view, "centre": centre, "text": False}
    zones = render_frame(cfg, {"ego": car}, None, 0.0, safety_zones=True, **kw).astype(int)
    bare = render_frame(cfg, {"ego": car}, None, 0.0, safety_zones=False, **kw).astype(int)
    scale = size[0] / view
    for (px, py), want in zip(world, inside, strict=True):
        r = int(round(size[1] / 2 - (py - centre[1]) * scale))
        c = int(round(size[0] / 2 + (px - centre[0]) * scale))
        tinted = bool(np.abs(zones[r, c] - bare[r, c]).sum() > 6)
        assert tinted == want, ((px, py), want, zones[r, c], bare[r, c])


def test_figure_draws_the_zone_the_payoff_tests():
    """The trajectories figure's zone patch contains exactly the points the payoff finds
    inside the zone (the same points as the frame test)."""
    from matplotlib.path import Path as MplPath

    from gtp_env.model.rollout import Trajectory

    cfg, car, world, inside = _zone_scene()
    one = lambda val: np.full((1, 3), float(val))  # noqa: E731
    tr = Trajectory(
        t=np.arange(3) * 0.05, s=one(0), v=one(car["v"]), a=one(0), x=one(car["x"]),
        y=one(car["y"]), theta=one(car["theta"]), xc=one(car["x"]), yc=one(car["y"]),
        thetac=one(car["theta"]), kappa=one(0), feasible=np.ones(1, bool),
        max_abs_kappa=np.zeros(1), stop_skipped=np.zeros(1, bool), route="left",
        approach="south", vehicle=cfg.ego.vehicle,
    )  # fmt: skip
    far = Trajectory(**{**tr.__dict__, "x": one(-60.0), "y": one(200.0), "cache": {}})
    fig = plots.plot_trajectories(cfg, tr, far, 0.05, ghost_every=0)
    (patch,) = [p for p in fig.axes[0].patches if p.get_gid() == "zone_ego"]
    drawn = MplPath(patch.get_xy()).contains_points(world)
    np.testing.assert_array_equal(drawn, inside)


def test_plot_gtc_has_threshold_and_minimum(nominal):
    cfg, _p, ego, opp = nominal
    g = plots.gtc_over_time(ego, opp)
    fig = plots.plot_gtc(ego.t, g, cfg.safety.g_crit, t_mark=8.4, stops=[(3.0, 4.0)])
    (ax,) = fig.axes
    lines = {line.get_gid(): line for line in ax.get_lines()}
    assert {"gtc", "g_crit", "gtc_min", "t_mark"} <= set(lines)
    assert np.allclose(lines["g_crit"].get_ydata(), cfg.safety.g_crit)
    np.testing.assert_allclose(lines["gtc"].get_ydata(), g)
    assert lines["gtc_min"].get_ydata()[0] == pytest.approx(g.min())
    assert any(p.get_gid() == "stop" for p in ax.patches)
    assert any(t.get_text().startswith("G_crit") for t in ax.get_legend().get_texts())
    lin = plots.plot_gtc(ego.t, g, 1.0, yscale="linear")
    assert lin.axes[0].get_yscale() == "linear"
    with pytest.raises(ValueError):
        plots.plot_gtc(ego.t, g[:-1], 1.0)


def test_plot_speeds_and_stop_intervals():
    cfg = load_scenario("case2")
    scene = initial_scene(cfg, 0)
    s = scene.nominal("ego")
    s[4], s[5] = 8.0, 3.0  # cruise 8 m/s, wait 3 s at the line
    _p, ego, opp = evaluate(scene, s, scene.nominal("opponent"))
    stops = plots.stop_intervals(ego)
    assert len(stops) == 1
    t1, t2 = stops[0]
    assert t2 - t1 == pytest.approx(3.0, abs=0.11)
    assert plots.stop_intervals(opp) == []
    fig = plots.plot_speeds(ego, opp, stops={"ego": stops}, v_max=cfg.safety.v_max)
    (ax,) = fig.axes
    lines = {line.get_gid(): line for line in ax.get_lines()}
    np.testing.assert_allclose(lines["v_ego"].get_ydata(), ego.v[0])
    np.testing.assert_allclose(lines["v_opponent"].get_ydata(), opp.v[0])
    assert "v_max" in lines
    assert sum(p.get_gid() == "stop" for p in ax.patches) == 1


def test_plots_into_existing_axes(nominal):
    cfg, _p, ego, opp = nominal
    fig = Figure(figsize=(8, 3))
    a, b = fig.subplots(1, 2)
    assert plots.plot_trajectories(cfg, ego, opp, 8.0, ax=a) is fig
    assert plots.plot_gtc(ego.t, plots.gtc_over_time(ego, opp), 1.0, ax=b) is fig
    assert len(fig.axes) == 2


def test_save_figure_atomic(tmp_path, nominal):
    cfg, _p, ego, opp = nominal
    fig = plots.plot_gtc(ego.t, plots.gtc_over_time(ego, opp), cfg.safety.g_crit)
    out = plots.save_figure(fig, tmp_path / "sub" / "gtc.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    plots.save_figure(fig, tmp_path / "sub" / "gtc.svg")
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["gtc.png", "gtc.svg"]
    with pytest.raises(ValueError, match="unsupported figure format"):
        plots.save_figure(fig, tmp_path / "gtc.jpeg")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sub"]


# --------------------------------------------------------------------------- #
# video
# --------------------------------------------------------------------------- #


def _frames(n: int, h: int = 48, w: int = 64) -> list[np.ndarray]:
    """n distinct frames: a bright square moving to the right on a gradient."""
    base = np.zeros((h, w, 3), dtype=np.uint8)
    base[..., 2] = np.linspace(0, 200, w, dtype=np.uint8)[None, :]
    out = []
    for i in range(n):
        f = base.copy()
        f[10:20, 2 + 3 * i : 12 + 3 * i] = (250, 40, 40)
        out.append(f)
    return out


def _read(path: Path) -> np.ndarray:
    """All frames of a GIF (imageio) or MP4 (the ffmpeg binary), (N, H, W, 3)."""
    if path.suffix == ".mp4":
        # decode with the ffmpeg binary directly: imageio-ffmpeg's reader leaks its pipes
        import imageio_ffmpeg

        cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-i", str(path), "-f", "rawvideo",
               "-pix_fmt", "rgb24", "-"]  # fmt: skip
        out = subprocess.run(cmd, capture_output=True, check=True, timeout=60)
        w, h = map(int, re.search(rb"Video: .*?, (\d+)x(\d+)", out.stderr).groups())
        return np.frombuffer(out.stdout, np.uint8).reshape(-1, h, w, 3)
    import imageio.v3 as iio

    return iio.imread(path, index=None)[..., :3]


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_write_video_roundtrip(tmp_path, suffix):
    frames = _frames(12)
    path = write_video(iter(frames), tmp_path / f"clip{suffix}", fps=10)
    back = _read(path)
    assert back.shape[0] == 12
    assert back.shape[1:3] == (48, 64)
    err = np.abs(back[..., :3].astype(int) - np.stack(frames).astype(int)).mean()
    assert err < 6.0
    assert [p.name for p in tmp_path.iterdir()] == [f"clip{suffix}"]  # no temp file left


def test_write_video_pads_odd_sizes_for_mp4(tmp_path):
    path = write_video(_frames(4, h=33, w=51), tmp_path / "odd.mp4", fps=5)
    back = _read(path)
    assert back.shape[:3] == (4, 34, 52)


@pytest.mark.parametrize(
    ("frames", "match"),
    [
        ([np.zeros((8, 8, 3), dtype=np.float32)], "uint8"),
        ([np.zeros((8, 8), dtype=np.uint8)], r"\(H, W, 3\)"),
        ([np.zeros((8, 8, 4), dtype=np.uint8)], r"\(H, W, 3\)"),
        ([np.zeros((8, 8, 3), np.uint8), np.zeros((8, 10, 3), np.uint8)], "same size"),
        ([], "no frames"),
        ([[[0, 0, 0]]], "numpy array"),
    ],
)
@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_write_video_rejects_bad_frames(tmp_path, frames, match, suffix):
    with pytest.raises(ValueError, match=match):
        write_video(frames, tmp_path / f"bad{suffix}")
    assert list(tmp_path.iterdir()) == []


def test_write_video_rejects_bad_suffix_and_fps(tmp_path):
    with pytest.raises(ValueError, match="unsupported video format"):
        write_video(_frames(2), tmp_path / "clip.avi")
    with pytest.raises(ValueError, match="fps"):
        write_video(_frames(2), tmp_path / "clip.gif", fps=0)
    assert list(tmp_path.iterdir()) == []


def test_write_video_keeps_old_file_on_error(tmp_path):
    path = tmp_path / "clip.gif"
    write_video(_frames(3), path)
    before = path.read_bytes()
    with pytest.raises(ValueError):
        write_video([*_frames(2), np.zeros((4, 4, 3), np.uint8)], path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["clip.gif"]


class _FakeParallelEnv:
    """Just enough of the PettingZoo parallel API for record_episode."""

    render_mode = "rgb_array"

    def __init__(self, n_steps: int = 5):
        self.n_steps = n_steps
        self.possible_agents = ["ego", "opponent"]
        self.agents: list[str] = []
        self._t = 0

    def reset(self, seed=None, options=None):
        self.agents = list(self.possible_agents)
        self._t = 0
        return {a: np.zeros(2) for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions):
        assert set(actions) == set(self.agents)
        self._t += 1
        done = self._t >= self.n_steps
        obs = {a: np.full(2, self._t) for a in self.agents}
        rew = {a: 1.0 for a in self.agents}
        term = {a: done for a in self.agents}
        trunc = {a: False for a in self.agents}
        infos = {a: {"t": self._t} for a in self.agents}
        if done:
            self.agents = []
        return obs, rew, term, trunc, infos

    def render(self):
        return _frames(self.n_steps + 1)[self._t]


def test_record_episode_with_a_minimal_env(tmp_path):
    env = _FakeParallelEnv(n_steps=5)
    rec = record_episode(env, lambda obs, infos: {a: 0 for a in obs}, tmp_path / "ep.gif", fps=5)
    assert isinstance(rec, RecordedEpisode)
    assert (rec.n_steps, rec.n_frames) == (5, 6)
    assert rec.returns == {"ego": 5.0, "opponent": 5.0}
    assert _read(rec.path).shape[0] == 6
    env.render_mode = "human"
    with pytest.raises(ValueError, match="rgb_array"):
        record_episode(env, lambda o, i: {}, tmp_path / "x.gif")


def test_record_episode_with_the_real_env(tmp_path):
    import gtp_env

    make = getattr(gtp_env, "parallel_env", None)
    if make is None:
        pytest.skip("gtp_env.parallel_env is not available yet")
    env = make(render_mode="rgb_array")
    try:
        space = {a: env.action_space(a) for a in env.possible_agents}
        rec = record_episode(env, lambda obs, infos: {a: np.zeros(space[a].shape, space[a].dtype)
                                                      for a in obs}, tmp_path / "ep.mp4", fps=4)  # fmt: skip
    finally:
        env.close()
    assert rec.n_frames == rec.n_steps + 1 >= 2
    assert _read(rec.path).shape[0] == rec.n_frames


def test_render_survives_pygame_quit(nominal):
    from gtp_env.render import frame as render

    cfg, _p, ego, opp = nominal
    a = render_frame(cfg, _vehicles(ego, opp, 150), 3.0, 7.5, size=(200, 200))
    render._pygame().quit()  # e.g. an env's close(); cached fonts die with it
    b = render_frame(cfg, _vehicles(ego, opp, 150), 3.0, 7.5, size=(200, 200))
    np.testing.assert_array_equal(a, b)
