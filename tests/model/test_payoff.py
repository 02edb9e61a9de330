"""Payoffs (eqs. 6-16): hand-computed terms, batch vs loop vs brute force, the nominal collision."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtp_env.config import load_scenario
from gtp_env.geometry import box_corners, corners_in_box, ellipse_value, gap_to_collision
from gtp_env.model.payoff import payoff_matrix
from gtp_env.model.rollout import Trajectory
from gtp_env.model.scene import evaluate, initial_scene
from gtp_env.model.strategy import action_to_strategy, agent_bounds

CFG = load_scenario("default")
VEH = CFG.ego.vehicle
T = CFG.time.n_steps + 1
t_grid = CFG.time.grid


def make_traj(x, y, theta, v, *, xc=None, yc=None, thetac=None, route="left",
              approach="south", max_abs_kappa=0.0, feasible=True) -> Trajectory:  # fmt: skip
    """A one-row trajectory held at constant values over the grid (world = canonical by default)."""

    def row(val):
        return np.broadcast_to(np.asarray(val, dtype=float), (1, T)).copy()

    x, y, theta, v = row(x), row(y), row(theta), row(v)
    return Trajectory(
        t=t_grid, s=np.zeros((1, T)), v=v, a=np.zeros((1, T)), x=x, y=y, theta=theta,
        xc=x if xc is None else row(xc), yc=y if yc is None else row(yc),
        thetac=theta if thetac is None else row(thetac), kappa=np.zeros((1, T)),
        feasible=np.array([feasible]), max_abs_kappa=np.array([max_abs_kappa]),
        stop_skipped=np.array([False]), route=route, approach=approach, vehicle=VEH,
    )  # fmt: skip


# Lane centre of the approach; LANE_Y on the approach, BOX_Y inside the conflict zone.
LANE_X, LANE_Y, BOX_Y = CFG.road.lane_width / 2, 40.0, CFG.road.R + 1.0


def test_hand_computed_efficiency_and_safety():
    # ego held in the conflict zone at 5 m/s, opponent 7 m ahead on the same heading
    ego = make_traj(LANE_X, BOX_Y, math.pi / 2, 5.0)
    opp = make_traj(LANE_X, BOX_Y + 7.0, math.pi / 2, 0.0)
    pay = payoff_matrix(ego, opp, CFG)
    gtc = 7.0 - VEH.length
    assert pay.min_gtc[0, 0] == pytest.approx(gtc)
    assert not pay.collision[0, 0]
    assert pay.ego.I_safe[0, 0] == pytest.approx(math.exp(-gtc / CFG.safety.g_crit))
    assert pay.ego.I_eff[0, 0] == pytest.approx((13.0 - 5.0) / 13.0)
    assert pay.opponent.I_eff[0, 0] == pytest.approx(1.0)
    # ego's ellipse: D = L/2 + TTC v = 1.95 + 10, d = 0.95 + 0.2; nearest opponent vertices
    D, d = VEH.length / 2 + 2.0 * 5.0, VEH.width / 2 + 0.2
    along, lat = 7.0 - VEH.length / 2, VEH.width / 2
    zone = 1 - (along**2 / D**2 + lat**2 / d**2)
    assert zone > 0
    assert pay.ego.safety_zone[0, 0] == pytest.approx(zone)
    # the opponent stands still, the ego behind it: its zone behind is L/2 + d_safe = 2.15 m
    assert pay.opponent.safety_zone[0, 0] == 0.0
    # eq. 13, 15, 16
    assert pay.ego.penalty[0, 0] == pytest.approx(1e3 * zone)
    f = 0.5 * pay.ego.I_safe[0, 0] + 0.5 * pay.ego.I_eff[0, 0]
    assert pay.ego.Q[0, 0] == pytest.approx(f + 1e3 * zone)
    assert pay.opponent.Q[0, 0] == pytest.approx(0.5 * pay.ego.I_safe[0, 0] + 0.5)


def test_oncoming_cars_on_their_lanes_do_not_interact():
    """I_safe's window: both in the conflict zone; passing 1.6 m apart on the approach is normal."""
    ego = make_traj(LANE_X, LANE_Y, math.pi / 2, 10.0)
    opp = make_traj(-LANE_X, LANE_Y, -math.pi / 2, 10.0, xc=LANE_X, yc=LANE_Y,
                    thetac=math.pi / 2)  # fmt: skip
    pay = payoff_matrix(ego, opp, CFG)
    assert pay.min_gtc[0, 0] == 100.0 and np.isnan(pay.t_min_gtc[0, 0])
    assert pay.ego.I_safe[0, 0] < 1e-40 and not pay.collision[0, 0]
    assert pay.ego.safety_zone[0, 0] == 0.0  # lateral offset 2.55 m > d = 1.15 m


def test_hand_computed_collision():
    ego = make_traj(LANE_X, BOX_Y, math.pi / 2, 0.0)
    opp = make_traj(LANE_X + 1.0, BOX_Y + 1.0, 0.3, 0.0)
    pay = payoff_matrix(ego, opp, CFG)
    assert pay.collision[0, 0] and pay.min_gtc[0, 0] == 0.0
    assert pay.t_min_gtc[0, 0] == 0.0
    assert pay.ego.I_safe[0, 0] == 1.0


def test_hand_computed_lane_boundary():
    far = make_traj(60.0, -200.0, 0.0, 0.0, xc=-LANE_X, yc=LANE_Y, thetac=math.pi / 2)
    ego = make_traj(LANE_X + 0.7, LANE_Y, math.pi / 2, 0.0)
    pay = payoff_matrix(ego, far, CFG)
    # closest point on the edge x = l is 1.05 m to the side; d = 1.15 m (eq. 12)
    assert pay.ego.lane_boundary[0, 0] == pytest.approx(1 - (1.05 / 1.15) ** 2)
    assert pay.ego.C[0, 0] == pytest.approx(1 - (1.05 / 1.15) ** 2)


def test_hand_computed_off_road_and_curvature():
    far = make_traj(60.0, -200.0, 0.0, 0.0, xc=-LANE_X, yc=LANE_Y, thetac=math.pi / 2)
    R = CFG.road.R
    # inside the box near its south-west corner: one corner 0.45 m west of the road
    ego = make_traj(-3.0, R + 0.5, math.pi / 2, 0.0, max_abs_kappa=0.36)
    pay = payoff_matrix(ego, far, CFG)
    assert pay.ego.off_road[0, 0] == pytest.approx(0.45)
    assert pay.ego.curvature_excess[0, 0] == pytest.approx(0.36 / 0.3 - 1)
    assert pay.ego.lane_boundary[0, 0] == 0.0
    assert pay.ego.C[0, 0] == pytest.approx(0.45)


def test_infeasible_path_gets_the_maximal_finite_penalty():
    far = make_traj(60.0, -200.0, 0.0, 0.0, xc=-LANE_X, yc=LANE_Y, thetac=math.pi / 2)
    ego = make_traj(LANE_X, LANE_Y, math.pi / 2, 0.0, feasible=False)
    pay = payoff_matrix(ego, far, CFG)
    assert pay.ego.infeasible[0, 0]
    assert pay.ego.penalty[0, 0] == pytest.approx(1e3 * CFG.payoff.infeasible_violation)
    assert np.isfinite(pay.ego.Q[0, 0])


def _random_scene_batches(seed, n, m):
    rng = np.random.default_rng(seed)
    scene = initial_scene(CFG, rng)
    lo_e, hi_e = agent_bounds(CFG, "ego")
    lo_o, hi_o = agent_bounds(CFG, "opponent")
    se = action_to_strategy(rng.uniform(-1, 1, (n, 6)), lo_e, hi_e)
    so = action_to_strategy(rng.uniform(-1, 1, (m, 6)), lo_o, hi_o)
    se[: n // 2, :4] = scene.nominal("ego")[:4]  # feasible paths in half the rows
    return scene, se, so


NAMES = ("Q", "f", "penalty", "C", "I_safe", "I_eff", "safety_zone", "lane_boundary",
         "off_road", "curvature_excess", "infeasible")  # fmt: skip


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batch_equals_per_pair_loop(seed):
    scene, se, so = _random_scene_batches(seed, 6, 5)
    pay, ego, opp = evaluate(scene, se, so)
    for i in range(6):
        for j in range(5):
            one = payoff_matrix(ego.take([i]), opp.take([j]), CFG)
            assert one.min_gtc[0, 0] == pytest.approx(pay.min_gtc[i, j], abs=1e-12)
            np.testing.assert_equal(one.t_min_gtc[0, 0], pay.t_min_gtc[i, j])
            for agent in ("ego", "opponent"):
                a, b = one.player(agent), pay.player(agent)
                for k in NAMES:
                    assert getattr(a, k)[0, 0] == pytest.approx(getattr(b, k)[i, j], abs=1e-12)


def test_pruned_pair_terms_equal_brute_force():
    """The centre-distance pruning must not change min GTC or the safety-zone terms."""
    rng = np.random.default_rng(7)
    cfg = load_scenario("default", ego={"distance": [10, 40], "speed": [3, 9]},
                        opponent={"distance": [15, 50], "speed": [3, 9]})  # fmt: skip
    interacting = []
    for _ in range(4):
        scene = initial_scene(cfg, rng)
        se = action_to_strategy(rng.uniform(-1, 1, (8, 6)), *agent_bounds(cfg, "ego"))
        so = action_to_strategy(rng.uniform(-1, 1, (8, 6)), *agent_bounds(cfg, "opponent"))
        se[:, :4] = scene.nominal("ego")[:4]
        pay, ego, opp = evaluate(scene, se, so)
        ce = box_corners(ego.x, ego.y, ego.theta, VEH.length, VEH.width)  # (N, T, 4, 2)
        co = box_corners(opp.x, opp.y, opp.theta, VEH.length, VEH.width)
        gtc = gap_to_collision(ce[:, None], co[None, :])  # (N, M, T)
        np.testing.assert_array_equal(pay.collision, (gtc <= 0).any(axis=2))
        zone = lambda c: corners_in_box(c, CFG.road.lane_width, CFG.road.R)  # noqa: E731
        window = zone(ce)[:, None, :] & zone(co)[None, :, :]
        gtc = np.where(window, gtc, np.inf)
        expected = np.where(window.any(axis=2), gtc.min(axis=2), 100.0)
        np.testing.assert_allclose(pay.min_gtc, expected, atol=1e-9)
        gtc = np.where(window, gtc, 100.0)
        # the reported instant holds the minimum (ties between equal gaps may pick either)
        k = np.rint(np.nan_to_num(pay.t_min_gtc) / CFG.time.dt).astype(int)
        at_t = np.take_along_axis(gtc, k[:, :, None], axis=2)[:, :, 0]
        np.testing.assert_allclose(at_t, gtc.min(axis=2), atol=1e-9)
        De = VEH.length / 2 + 2.0 * ego.v
        rear = VEH.length / 2 + 0.2
        ze = ellipse_value(co[None, :], ego.x[:, None], ego.y[:, None], ego.theta[:, None],
                           De[:, None], 1.15, semi_major_rear=rear).max(axis=(2, 3))  # fmt: skip
        np.testing.assert_allclose(pay.ego.safety_zone, np.maximum(ze, 0), atol=1e-9)
        Do = VEH.length / 2 + 2.0 * opp.v
        zo = ellipse_value(ce[:, None], opp.x[None, :], opp.y[None, :], opp.theta[None, :],
                           Do[None, :], 1.15, semi_major_rear=rear).max(axis=(2, 3))  # fmt: skip
        np.testing.assert_allclose(pay.opponent.safety_zone, np.maximum(zo, 0), atol=1e-9)
        interacting.append(pay.collision.any() or pay.ego.safety_zone.any())
    assert any(interacting)  # the test saw pairs that do interact


def test_nominal_scenario_collides():
    cfg = load_scenario("nominal")
    scene = initial_scene(cfg, 0)
    pay, _, _ = evaluate(scene, scene.nominal("ego"), scene.nominal("opponent"))
    assert pay.collision[0, 0]
    assert pay.ego.Q[0, 0] > 100 and pay.opponent.Q[0, 0] > 100


def test_mismatched_time_grids_raise():
    scene = initial_scene(CFG, 0)
    _, ego, opp = evaluate(scene, scene.nominal("ego"), scene.nominal("opponent"))
    from gtp_env.model.scene import rollout_agent

    short = rollout_agent(scene, "opponent", scene.nominal("opponent"), n_steps=10)
    with pytest.raises(ValueError, match="share one time grid"):
        payoff_matrix(ego, short, CFG)


@pytest.mark.parametrize(
    ("bad", "message"),
    [(np.full(6, np.inf), "must be finite"), (np.zeros((2, 3)), "must have shape"),
     (np.array([0.4, 83.8, -5.0, 85.25, 5.0, -1.0]), "tau = -1 lies outside")],
)  # fmt: skip
def test_evaluate_rejects_bad_strategies(bad, message):
    scene = initial_scene(CFG, 0)
    with pytest.raises(ValueError, match=message):
        evaluate(scene, bad, scene.nominal("opponent"))


@pytest.mark.parametrize("seed", [0, 5])
def test_compiled_kernel_equals_numpy_path(seed):
    scene, se, so = _random_scene_batches(seed, 24, 20)
    from gtp_env.model.scene import rollout_agent

    ego, opp = rollout_agent(scene, "ego", se), rollout_agent(scene, "opponent", so)
    a = payoff_matrix(ego, opp, CFG, kernel="compiled")
    b = payoff_matrix(ego, opp, CFG, kernel="numpy")
    np.testing.assert_allclose(a.min_gtc, b.min_gtc, atol=1e-9)
    for agent in ("ego", "opponent"):
        np.testing.assert_allclose(a.player(agent).Q, b.player(agent).Q, atol=1e-8)
        np.testing.assert_allclose(a.player(agent).safety_zone, b.player(agent).safety_zone,
                                   atol=1e-9)  # fmt: skip


@pytest.mark.parametrize("seed", [0, 3])
def test_pair_kernel_block_skip_is_exact(seed, monkeypatch):
    """The compiled pair kernel, which skips the blocks of instants its bounds rule out,
    gives bit for bit the terms of the same loop run over every instant (plain Python)."""
    from gtp_env.kernels import pair as pair_kernel

    scene, se, so = _random_scene_batches(seed, 6, 5)
    calls = []
    compiled = pair_kernel._compiled
    monkeypatch.setattr(pair_kernel, "_compiled", lambda *a: (calls.append(a), compiled(*a)))
    evaluate(scene, se, so)
    (args,) = calls
    inputs, fast = args[:24], args[24:]

    def no_bounds(x, y, D, far, zone, r_other, block, out):  # every block is looped over
        out[:] = (-np.inf, np.inf, -np.inf, np.inf, np.inf, 1.0)

    monkeypatch.setattr(pair_kernel, "_block_bounds", no_bounds)
    slow = tuple(np.empty_like(a) for a in fast)
    pair_kernel._pair_kernel(*inputs, *slow)
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_array_equal(a, b)
    assert fast[2].shape == (6, 5)


@pytest.mark.parametrize("seed", [0, 4])
def test_payoff_against_equals_the_matrix_column(seed):
    """One player's Q against the other's one trajectory is the payoff matrix's, bit for bit."""
    from gtp_env.model.payoff import payoff_against
    from gtp_env.model.scene import rollout_agent

    scene, se, so = _random_scene_batches(seed, 8, 8)
    ego, opp = rollout_agent(scene, "ego", se), rollout_agent(scene, "opponent", so)
    for j in (0, 5):
        one = opp.take(slice(j, j + 1))
        np.testing.assert_array_equal(payoff_against("ego", ego, one, CFG),
                                      payoff_matrix(ego, one, CFG).ego.Q[:, 0])  # fmt: skip
    for i in (1, 6):
        one = ego.take(slice(i, i + 1))
        np.testing.assert_array_equal(payoff_against("opponent", opp, one, CFG),
                                      payoff_matrix(one, opp, CFG).opponent.Q[0, :])  # fmt: skip


def test_unknown_kernel_raises():
    scene = initial_scene(CFG, 0)
    _, ego, opp = evaluate(scene, scene.nominal("ego"), scene.nominal("opponent"))
    with pytest.raises(ValueError, match="kernel must be"):
        payoff_matrix(ego, opp, CFG, kernel="gpu")


def test_own_terms_kernel_equals_geometry_functions():
    """The compiled lane/off-road/zone pass equals the validated geometry functions."""
    from gtp_env.geometry import lane_boundary_value, off_road_distance
    from gtp_env.geometry.frames import APPROACH_ANGLE
    from gtp_env.kernels.own_terms import own_terms
    from gtp_env.model.scene import rollout_agent

    cfg = load_scenario("default", ego={"distance": [5, 30], "speed": [2, 9]},
                        opponent={"distance": [5, 30], "speed": [2, 9]})  # fmt: skip
    rng = np.random.default_rng(4)
    for agent in ("ego", "opponent"):
        scene = initial_scene(cfg, rng)
        s = action_to_strategy(rng.uniform(-1, 1, (12, 6)), *agent_bounds(cfg, agent))
        tr = rollout_agent(scene, agent, s)
        D = VEH.length / 2 + 2.0 * tr.v
        phi = APPROACH_ANGLE[tr.approach]
        lane, off, zone, cos_w, sin_w = own_terms(
            tr.xc, tr.yc, tr.thetac, D, 1.15, VEH.length, VEH.width, CFG.road.lane_width,
            CFG.road.R, tr.route, phi,
        )  # fmt: skip
        # the world heading's cosine and sine, by rotation of the canonical one's
        np.testing.assert_allclose(cos_w, np.cos(tr.theta), rtol=0, atol=1e-15)
        np.testing.assert_allclose(sin_w, np.sin(tr.theta), rtol=0, atol=1e-15)
        ref_lane = lane_boundary_value(tr.xc, tr.yc, tr.thetac, D, 1.15, tr.route,
                                       CFG.road.lane_width, CFG.road.R).max(axis=1)  # fmt: skip
        corners = box_corners(tr.xc, tr.yc, tr.thetac, VEH.length, VEH.width)
        np.testing.assert_allclose(lane, ref_lane, atol=1e-9)
        np.testing.assert_allclose(off, off_road_distance(corners, CFG.road.lane_width,
                                                          CFG.road.R).max(axis=1), atol=1e-9)  # fmt: skip
        np.testing.assert_array_equal(zone, corners_in_box(corners, CFG.road.lane_width,
                                                           CFG.road.R))  # fmt: skip
        assert zone.any()


def test_safety_zone_reaches_ahead_only():
    """[choice] TTC * v stretches the zone ahead; behind the centre it is L/2 + d_safe."""
    ahead = make_traj(LANE_X, BOX_Y + 7.0, math.pi / 2, 0.0)
    behind = make_traj(LANE_X, BOX_Y - 7.0, math.pi / 2, 0.0)
    ego = make_traj(LANE_X, BOX_Y, math.pi / 2, 5.0)
    assert payoff_matrix(ego, ahead, CFG).ego.safety_zone[0, 0] > 0
    assert payoff_matrix(ego, behind, CFG).ego.safety_zone[0, 0] == 0.0
    # 2 m behind: the nearest vertices are 0.05 m behind the rear bumper, inside 2.15 m
    close = make_traj(LANE_X, BOX_Y - VEH.length - 0.05, math.pi / 2, 0.0)
    along, lat, rear = VEH.length / 2 + 0.05, VEH.width / 2, VEH.length / 2 + 0.2
    expected = 1 - along**2 / rear**2 - lat**2 / 1.15**2
    assert payoff_matrix(ego, close, CFG).ego.safety_zone[0, 0] == pytest.approx(max(expected, 0))


def test_payoff_lower_bound_never_exceeds_q():
    """payoff_lower_bound (speed profiles and paths only) is at most Q for any opponent,
    collisions, curvature violations and infeasible paths included; where neither the
    safety zone, the lane nor the road edge is violated, it misses only w_safe I_safe."""
    from gtp_env.model.payoff import payoff_lower_bound

    rng = np.random.default_rng(8)
    quiet_pairs = 0
    for seed in range(6):
        scene = initial_scene(CFG, seed)
        ego = action_to_strategy(rng.uniform(-1, 1, (40, 6)), *agent_bounds(CFG, "ego"))
        opp = action_to_strategy(rng.uniform(-1, 1, (8, 6)), *agent_bounds(CFG, "opponent"))
        pay, te, to = evaluate(scene, ego, opp)
        for agent, tr, p in (("ego", te, pay.ego), ("opponent", to, pay.opponent)):
            bound = payoff_lower_bound(tr.v, tr.max_abs_kappa, tr.feasible,
                                       CFG.player(agent).vehicle, CFG)  # fmt: skip
            bound = bound[:, None] if agent == "ego" else bound[None, :]
            assert np.all(p.Q >= bound)
            quiet = (p.safety_zone == 0) & (p.lane_boundary == 0) & (p.off_road == 0)
            gap = (p.Q - bound)[quiet] - CFG.payoff.w_safe * p.I_safe[quiet]
            np.testing.assert_allclose(gap, 0.0, atol=1e-12)
            quiet_pairs += int(quiet.sum())
    assert quiet_pairs > 50
