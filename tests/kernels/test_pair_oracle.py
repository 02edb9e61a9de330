"""Both pair kernels against a direct, unoptimized evaluation of the safety zones (eqs. 10-12).

The compiled kernel (:mod:`gtp_env.kernels.pair`) and its numpy reference
(:mod:`gtp_env.model.pair_reference`) skip the instants where, by a centre-distance bound,
no vertex can be inside an ellipse. A test of one against the other cannot see a bound
both get wrong; these tests hold each to the direct evaluation instead: every vertex of the
other box at every instant through :func:`gtp_env.geometry.ellipse_value` with the rear
semi-axis, no pruning. Regression: until the fix, both kernels' reach was ``D + r`` (the
front semi-axis), shorter than the rear semi-axis ``L/2 + d_safe`` below
``d_safe / TTC`` = 0.1 m/s, so a corner just behind a (nearly) stopped car was skipped
(the direct value 0.13 reported as 0 in :func:`test_corner_behind_a_stopped_car`).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gtp_env.config import load_scenario
from gtp_env.geometry import box_corners, ellipse_value, gap_to_collision, rear_semi_axis
from gtp_env.model.payoff import payoff_matrix
from gtp_env.model.rollout import Trajectory, time_grid
from gtp_env.model.scene import evaluate, initial_scene
from gtp_env.model.strategy import TAU, V_C, action_to_strategy, agent_bounds

CFG = load_scenario("default")
WIDE = load_scenario("default", safety={"d_safe": 0.5})
"""A wider margin: its rear semi-axis (2.45 m) reaches past the boxes' touching distance
(4.34 m between centres), so only the ellipse bound keeps the compiled kernel's blocks of
instants (with d_safe = 0.2 m the collision test keeps them too, until a first contact)."""
VEH = CFG.ego.vehicle
TTC = CFG.safety.ttc
R_CIRC = 0.5 * math.hypot(VEH.length, VEH.width)  # circumradius [m]
KERNELS = ("compiled", "numpy")


def axes(cfg) -> tuple[float, float]:
    """The rear and lateral semi-axes of the zone [m] (eq. 12 and the rear choice)."""
    return rear_semi_axis(VEH.length, cfg.safety.d_safe), 0.5 * VEH.width + cfg.safety.d_safe


def trajectories(x, y, theta, v, *, route="left", approach="south") -> Trajectory:
    """A batch of (N, T) poses and speeds as a Trajectory (world = canonical frame)."""
    x, y, theta, v = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (x, y, theta, v))
    n, T = x.shape
    zeros = np.zeros((n, T))
    return Trajectory(
        t=time_grid(T, CFG.time.dt), s=zeros, v=v, a=zeros, x=x, y=y, theta=theta,
        xc=x, yc=y, thetac=theta, kappa=zeros, feasible=np.ones(n, bool),
        max_abs_kappa=np.zeros(n), stop_skipped=np.zeros(n, bool), route=route,
        approach=approach, vehicle=VEH,
    )  # fmt: skip


def _direct(ego: Trajectory, opp: Trajectory, cfg=CFG) -> tuple[np.ndarray, np.ndarray]:
    """Both players' ellipse values (N, M, T): the largest over the other box's vertices."""
    rear, minor = axes(cfg)
    ce = box_corners(ego.x, ego.y, ego.theta, VEH.length, VEH.width)  # (N, T, 4, 2)
    co = box_corners(opp.x, opp.y, opp.theta, VEH.length, VEH.width)  # (M, T, 4, 2)
    De = 0.5 * VEH.length + TTC * ego.v  # eq. 12
    Do = 0.5 * VEH.length + TTC * opp.v
    ze = ellipse_value(co[None], ego.x[:, None], ego.y[:, None], ego.theta[:, None],
                       De[:, None], minor, semi_major_rear=rear)  # (N, M, T, 4)  # fmt: skip
    zo = ellipse_value(ce[:, None], opp.x[None], opp.y[None], opp.theta[None], Do[None],
                       minor, semi_major_rear=rear)  # fmt: skip
    return ze.max(axis=3), zo.max(axis=3)


def direct_zones(ego: Trajectory, opp: Trajectory, cfg=CFG) -> tuple[np.ndarray, np.ndarray]:
    """Both players' safety-zone violations (N, M), every vertex at every instant."""
    ze, zo = _direct(ego, opp, cfg)
    return np.maximum(ze.max(axis=2), 0.0), np.maximum(zo.max(axis=2), 0.0)


def old_reach_misses(ego: Trajectory, opp: Trajectory, cfg=CFG) -> tuple[np.ndarray, np.ndarray]:
    """Per player (N, M): the pairs whose violation the old reach ``D + r`` understated,
    the instants it skipped holding a larger value than those it tested (a property of the
    data: the cases a test must contain to catch the old bound)."""
    d = np.hypot(ego.x[:, None] - opp.x[None], ego.y[:, None] - opp.y[None])  # (N, M, T)
    out = []
    for val, D in zip(_direct(ego, opp, cfg), (ego.v[:, None], opp.v[None]), strict=True):
        seen = d < 0.5 * VEH.length + TTC * D + R_CIRC
        full = np.maximum(val.max(axis=2), 0.0)
        old = np.maximum(np.where(seen, val, 0.0).max(axis=2), 0.0)
        out.append(full > old + 1e-6)
    return out[0], out[1]


def test_corner_behind_a_stopped_car():
    """A corner 2.0 m straight behind a stopped car's centre is inside its zone (rear
    semi-axis 2.15 m): direct value 1 - (2 / 2.15)^2 = 0.135 in both kernels."""
    alpha = math.atan2(VEH.width, VEH.length)  # the front-left corner's angle off the heading
    heading = math.pi / 2 - alpha  # that corner points north, at the ego's rear
    cx, cy = 1.75, 81.0 - 2.0
    ox, oy = cx - R_CIRC * math.cos(math.pi / 2), cy - R_CIRC * math.sin(math.pi / 2)
    ego = trajectories([[1.75]], [[81.0]], [[math.pi / 2]], [[0.0]])
    opp = trajectories([[ox]], [[oy]], [[heading]], [[0.0]])
    expected = 1.0 - (2.0 / axes(CFG)[0]) ** 2
    assert direct_zones(ego, opp)[0][0, 0] == pytest.approx(expected, abs=1e-12)
    assert old_reach_misses(ego, opp)[0][0, 0]
    for kernel in KERNELS:
        pay = payoff_matrix(ego, opp, CFG, kernel=kernel)
        assert pay.ego.safety_zone[0, 0] == pytest.approx(expected, abs=1e-12), kernel


def _near_boundary(rng, n, cfg):
    """n points ``(u, w)`` [m] near a slow car's zone boundary, in its frame: half at angles
    all around it (behind, beside, ahead), half within 0.3 rad of straight behind (where
    the rear semi-axis reaches farthest), at 0.85-1.05 times the zone's radius that way."""
    phi = np.where(np.arange(n) % 2 == 0, rng.uniform(-math.pi, math.pi, n),
                   math.pi + rng.uniform(-0.3, 0.3, n))  # fmt: skip
    rho = rng.uniform(0.85, 1.05, n)
    rear, minor = axes(cfg)
    u = rho * np.cos(phi) * np.where(np.cos(phi) >= 0, 0.5 * VEH.length, rear)
    return u, rho * np.sin(phi) * minor


def _box_at(rng, px, py, towards):
    """Pose (x, y, theta) of boxes with a random corner at the world points ``(px, py)``,
    turned so that the direction from the box centre to that corner is ``towards`` [rad]
    (NaN: a random turn)."""
    offsets = box_corners(0.0, 0.0, 0.0, VEH.length, VEH.width)  # (4, 2), heading 0
    ang = np.arctan2(offsets[:, 1], offsets[:, 0])[rng.integers(0, 4, px.shape)]
    theta = np.where(np.isnan(towards), rng.uniform(-math.pi, math.pi, px.shape), towards - ang)
    return px - R_CIRC * np.cos(theta + ang), py - R_CIRC * np.sin(theta + ang), theta


@pytest.mark.parametrize(
    ("seed", "cfg"),
    [pytest.param(k, c, id=f"d_safe={c.safety.d_safe}-seed{k}")
     for k, c in ((0, CFG), (1, CFG), (2, CFG), (3, WIDE), (4, WIDE))],
)  # fmt: skip
def test_slow_and_stopped_cars_every_side(seed, cfg):
    """Stopped, crawling and moving ego cars (0-8 m/s, one pose) against boxes with a
    corner near a slow car's zone, behind, beside and ahead of it, on both sides of its
    boundary: half with the ego's zone tested, half with the (slow) opponent's zone
    around an ego corner; half of the boxes turned with their centre beyond the corner,
    the placement the old reach missed. Both kernels' zones and collision flags equal the
    direct evaluation, and the data holds pairs the old reach understated for each player."""
    rng = np.random.default_rng(seed)
    h = rng.uniform(-math.pi, math.pi)
    ve = np.array([0.0, 0.0, 0.02, 0.05, 0.09, 0.1, 0.3, 2.0, 8.0])[:, None]
    n, half = ve.shape[0], 60
    ego = trajectories(np.full((n, 1), 1.75), np.full((n, 1), 81.0), np.full((n, 1), h), ve)
    radial = lambda k: np.where(rng.random(k) < 0.5, np.nan, 0.0)  # noqa: E731
    # the ego's zone: an opponent corner near its boundary (at rest: D = L/2)
    u, w = _near_boundary(rng, half, cfg)
    c, s_ = math.cos(h), math.sin(h)
    px, py = 1.75 + c * u - s_ * w, 81.0 + s_ * u + c * w
    # half with the centre beyond the corner: corner -> ego centre is the centre -> corner way
    x1, y1, t1 = _box_at(rng, px, py, radial(half) + np.arctan2(81.0 - py, 1.75 - px))
    # the opponent's zone (a slow opponent): an ego corner near its boundary
    k = rng.integers(0, 4, half)
    q = box_corners(1.75, 81.0, h, VEH.length, VEH.width)[k]  # (half, 2)
    u, w = _near_boundary(rng, half, cfg)
    out = np.arctan2(q[:, 1] - 81.0, q[:, 0] - 1.75)  # the ego corner's direction
    # turned so that the owner's centre -> corner direction points away from the ego centre
    t2 = np.where(np.isnan(radial(half)), rng.uniform(-math.pi, math.pi, half),
                  out - np.arctan2(w, u) + math.pi)  # fmt: skip
    x2 = q[:, 0] - (np.cos(t2) * u - np.sin(t2) * w)
    y2 = q[:, 1] - (np.sin(t2) * u + np.cos(t2) * w)
    vo = np.where(rng.random(2 * half) < 0.5, 0.0, rng.uniform(0.0, 0.1, 2 * half))
    opp = trajectories(np.r_[x1, x2][:, None], np.r_[y1, y2][:, None], np.r_[t1, t2][:, None],
                       vo[:, None])  # fmt: skip
    ze, zo = direct_zones(ego, opp, cfg)
    miss_e, miss_o = old_reach_misses(ego, opp, cfg)
    assert miss_e.sum() >= 3 and miss_o.sum() >= 3
    ce = box_corners(ego.x, ego.y, ego.theta, VEH.length, VEH.width)
    co = box_corners(opp.x, opp.y, opp.theta, VEH.length, VEH.width)
    hit = (gap_to_collision(ce[:, None], co[None]) <= 0.0).any(axis=2)
    for kernel in KERNELS:
        pay = payoff_matrix(ego, opp, cfg, kernel=kernel)
        np.testing.assert_allclose(pay.ego.safety_zone, ze, rtol=0, atol=1e-9, err_msg=kernel)
        np.testing.assert_allclose(pay.opponent.safety_zone, zo, rtol=0, atol=1e-9,
                                   err_msg=kernel)  # fmt: skip
        np.testing.assert_array_equal(pay.collision, hit, err_msg=kernel)


@settings(max_examples=150, deadline=None)
@given(
    speed=st.sampled_from([0.0, 0.02, 0.05, 0.09]) | st.floats(0.0, 0.5),
    phi=st.floats(math.pi - 0.4, math.pi + 0.4) | st.floats(-math.pi, math.pi),
    rho=st.floats(0.8, 1.1),
    tilt=st.just(0.0) | st.floats(-math.pi, math.pi),
    owner_heading=st.floats(-math.pi, math.pi),
    corner=st.integers(0, 3),
    wide=st.booleans(),
)
def test_one_corner_near_the_zone(speed, phi, rho, tilt, owner_heading, corner, wide):
    """A corner of the other box near a slow car's zone boundary, at angle ``phi`` around
    it (pi: straight behind) and ``rho`` times its radius that way; the box turned by
    ``tilt`` from the placement with its centre beyond the corner: both kernels give the
    direct value (``wide``: with the wider margin of :data:`WIDE`)."""
    cfg = WIDE if wide else CFG
    rear, minor = axes(cfg)
    D = 0.5 * VEH.length + TTC * speed
    u = rho * math.cos(phi) * (D if math.cos(phi) >= 0 else rear)
    w = rho * math.sin(phi) * minor
    c, s = math.cos(owner_heading), math.sin(owner_heading)
    px, py = 1.75 + c * u - s * w, 81.0 + s * u + c * w  # the corner in the world
    offset = box_corners(0.0, 0.0, 0.0, VEH.length, VEH.width)[corner]
    towards = math.atan2(81.0 - py, 1.75 - px) + tilt  # centre -> corner direction
    heading = towards - math.atan2(offset[1], offset[0])
    ox, oy = px - R_CIRC * math.cos(towards), py - R_CIRC * math.sin(towards)
    ego = trajectories([[1.75] * 2], [[81.0] * 2], [[owner_heading] * 2], [[speed] * 2])
    opp = trajectories([[ox] * 2], [[oy] * 2], [[heading] * 2], [[3.0] * 2])
    ze, _ = direct_zones(ego, opp, cfg)
    for kernel in KERNELS:
        got = payoff_matrix(ego, opp, cfg, kernel=kernel).ego.safety_zone[0, 0]
        assert got == pytest.approx(ze[0, 0], abs=1e-9), kernel


@pytest.mark.parametrize("seed", [0, 1])
def test_rolled_out_scenes_with_stops(seed):
    """Real rollouts with close, slow starts: waits at the line and cruise speeds near 0
    (cars that stop on the approach or in the box) against every kind of strategy. Both
    kernels equal the direct evaluation."""
    rng = np.random.default_rng(seed)
    cfg = load_scenario("default", ego={"distance": [5, 25], "speed": [1, 6]},
                        opponent={"distance": [2, 20], "speed": [1, 6]})  # fmt: skip
    scene = initial_scene(cfg, rng)
    se = action_to_strategy(rng.uniform(-1, 1, (16, 6)), *agent_bounds(cfg, "ego"))
    so = action_to_strategy(rng.uniform(-1, 1, (16, 6)), *agent_bounds(cfg, "opponent"))
    se[:8, :4], so[:8, :4] = scene.nominal("ego")[:4], scene.nominal("opponent")[:4]
    se[::2, V_C], so[::2, V_C] = rng.uniform(0.0, 0.3, 8), rng.uniform(0.0, 0.3, 8)
    se[1::4, TAU], so[1::4, TAU] = 3.0, 3.0
    _, ego, opp = evaluate(scene, se, so)
    assert (ego.v < 0.1).any() and (opp.v < 0.1).any()  # slow and stopped cars
    ze, zo = direct_zones(ego, opp, cfg)
    for kernel in KERNELS:
        pay = payoff_matrix(ego, opp, cfg, kernel=kernel)
        np.testing.assert_allclose(pay.ego.safety_zone, ze, rtol=0, atol=1e-9, err_msg=kernel)
        np.testing.assert_allclose(pay.opponent.safety_zone, zo, rtol=0, atol=1e-9,
                                   err_msg=kernel)  # fmt: skip
