"""The compiled step pieces (gtp_env.kernels.step) equal the model functions they stand for."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gtp_env
from gtp_env.config import load_scenario
from gtp_env.envs.observation import zone_distance
from gtp_env.geometry import box_corners, corners_in_box, gap_to_collision, gap_to_collision_poses
from gtp_env.kernels import step as kernels
from gtp_env.kernels.gap import gap_to_collision_pose

CFG = load_scenario("default")
LW, R = CFG.road.lane_width, CFG.road.R


def test_gap_kernel_equals_the_corner_sat():
    """The one closed form of GTC (kernels.gap), scalar and as a ufunc, against the direct
    SAT on box corners (an independent oracle)."""
    rng = np.random.default_rng(3)
    n = 4000
    xa, ya, xb, yb = (rng.uniform(-8, 8, n) for _ in range(4))
    ta, tb = rng.uniform(-np.pi, np.pi, (2, n))
    la, wa, lb, wb = rng.uniform(1.0, 5.0, (4, n))
    ref = gap_to_collision(box_corners(xa, ya, ta, la, wa), box_corners(xb, yb, tb, lb, wb))
    poses = gap_to_collision_poses(xa, ya, np.cos(ta), np.sin(ta), la, wa,
                                   xb, yb, np.cos(tb), np.sin(tb), lb, wb)  # fmt: skip
    got = np.array([
        gap_to_collision_pose(xa[i], ya[i], math.cos(ta[i]), math.sin(ta[i]), la[i] / 2, wa[i] / 2,
                         xb[i], yb[i], math.cos(tb[i]), math.sin(tb[i]), lb[i] / 2, wb[i] / 2)
        for i in range(n)
    ])  # fmt: skip
    assert (ref == 0).any() and (ref > 0).any()
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(poses, got)


def test_first_contact_finds_the_first_touching_instant():
    buf_a = np.zeros((9, 12))
    buf_b = np.zeros((9, 12))
    buf_a[2] = np.arange(12.0)  # a drives east along y = 0 at 1 m per point
    buf_b[2] = 11.0  # b waits at x = 11
    gtc = np.empty(12)
    hit = kernels.first_contact(buf_a, buf_b, 2, 12, 2.0, 1.0, 2.0, 1.0, gtc)
    # centres 4 m apart (two half-lengths) touch: point 7, the 6th of the chunk
    assert hit == 5
    np.testing.assert_allclose(gtc[:hit], 11.0 - np.arange(2.0, 7.0) - 4.0)
    assert kernels.first_contact(buf_a, buf_b, 0, 4, 2.0, 1.0, 2.0, 1.0, gtc) == -1


@pytest.mark.parametrize("seed", range(5))
def test_zone_scan_equals_corners_in_box(seed):
    rng = np.random.default_rng(seed)
    n = 200
    buf = np.zeros((9, n))
    # a wandering pose through and around the intersection box
    buf[5] = np.cumsum(rng.normal(0, 0.6, n)) * 0.3
    buf[6] = R - 10 + np.linspace(0, 25, n) + rng.normal(0, 0.3, n)
    buf[7] = np.pi / 2 + np.cumsum(rng.normal(0, 0.05, n))
    length, width = 3.9, 1.6
    corners = box_corners(buf[5], buf[6], buf[7], length, width)
    occupied = corners_in_box(corners, LW, R)
    entered = cleared = False
    for lo in range(0, n, 7):
        hi = min(lo + 7, n)
        entered, cleared, inside, dist = kernels.zone_scan(
            buf, lo, hi, length / 2, width / 2, LW, R, entered, cleared
        )
        ref_entered = occupied[:hi].any()
        first = int(np.argmax(occupied)) if ref_entered else hi
        assert entered == ref_entered
        assert cleared == bool((~occupied[first:hi]).any())
        assert inside == bool(occupied[hi - 1])
        assert dist == pytest.approx(zone_distance(corners[hi - 1], LW, R), abs=1e-12)


def test_env_observations_equal_build_observation():
    """The environment's one-call observations (kernels.observation_pair) equal
    gtp_env.envs.observation.build_observation of each agent's view, along episodes."""
    import gtp_env
    from gtp_env.envs.observation import VehicleView, build_observation
    from gtp_env.envs.state import signed_zone_distance

    env = gtp_env.parallel_env()
    rng = np.random.default_rng(4)
    for episode in range(4):
        obs, _ = env.reset(seed=episode)
        while True:
            views = {}
            for a in ("ego", "opponent"):
                tr = env._tracks[a]
                s, v, x, y, th, xc, yc, thc, _ = tr.point()
                views[a] = VehicleView(
                    xc=xc, yc=yc, thetac=thc, x=x, y=y, theta=th, v=v, s=s,
                    length=tr.vehicle.length,
                    committed=env.scene.vehicle(a).waypoints is not None,
                    zone_distance=signed_zone_distance(tr),
                )  # fmt: skip
            t = env.scene.time
            np.testing.assert_array_equal(
                obs["ego"], build_observation(views["ego"], views["opponent"], env.cfg, t)
            )
            np.testing.assert_array_equal(
                obs["opponent"], build_observation(views["opponent"], views["ego"], env.cfg, t)
            )
            if not env.agents:
                break
            obs, *_ = env.step({a: rng.uniform(-1, 1, 6) for a in env.agents})


def test_pairwise_sum_equals_numpy_to_the_last_bit():
    rng = np.random.default_rng(5)
    for n in [1, 7, 8, 9, 127, 128, 129, 241, 1000, 2049]:
        a = rng.uniform(0.0, 20.0, n) ** 3
        assert kernels._pairwise_sum(a, n) == np.add.reduce(a[None, :], axis=1)[0]


@pytest.mark.parametrize("mode", ["one_shot", "receding"])
def test_pair_payoff_equals_payoff_matrix_of_the_executed_trajectories(mode):
    """Every info term of the env equals payoff_matrix of the tracks' trajectories,
    exactly: nominal play (collisions) and random actions (curvature violations)."""
    from gtp_env.envs.parallel import UnprotectedLeftTurnParallelEnv
    from gtp_env.envs.single import ScenarioNominalPolicy
    from gtp_env.model.payoff import payoff_matrix

    env = UnprotectedLeftTurnParallelEnv(mode=mode)
    nominal = ScenarioNominalPolicy()
    rng = np.random.default_rng(11)
    seen = set()
    for ep in range(200 if mode == "one_shot" else 40):  # one-shot: many near misses
        obs, infos = env.reset(seed=ep)
        while env.agents:
            if ep % 2:
                acts = {a: nominal.act(obs[a], infos[a]) for a in env.agents}
            else:
                scale = 1.0 if ep % 4 == 0 else 0.05
                acts = {a: (rng.uniform(-1, 1, 6) * scale).astype(np.float32) for a in env.agents}
            obs, _, _, _, infos = env.step(acts)
        if mode == "one_shot":  # the whole-horizon paths' terms count (Track.trajectory)
            paths = {a: env._path(a, np.array(infos[a]["strategy"])) for a in infos}
            traj = {a: env._tracks[a].trajectory(path=paths[a]) for a in infos}
        else:
            traj = env.trajectories()
        ref = payoff_matrix(traj["ego"], traj["opponent"], env.cfg)
        for a in ("ego", "opponent"):
            want = ref.terms(a)
            if math.isnan(want["t_min_gtc"]):
                want["t_min_gtc"] = None
            assert infos[a]["payoff_terms"] == want
            seen.add((want["collision"], want["t_min_gtc"] is None, 0 < want["I_safe"] < 1,
                      want["penalty"] > 0))  # fmt: skip
    assert len(seen) >= 4  # collisions, near misses, no interaction, violations: exercised
    assert any(near and not hit for hit, _, near, _ in seen)


def test_payoff_terms_in_infos_are_read_only_and_copy_free():
    """DummyVecEnv deep-copies infos at every step: the terms are returned as they are,
    cannot be changed in place, and pickle (SubprocVecEnv) to an equal dict."""
    import copy
    import pickle

    from gtp_env.envs.parallel import UnprotectedLeftTurnParallelEnv

    env = UnprotectedLeftTurnParallelEnv(mode="one_shot")
    env.reset(seed=0)
    _, _, _, _, infos = env.step({a: np.zeros(6, dtype=np.float32) for a in env.agents})
    terms = infos["ego"]["payoff_terms"]
    assert copy.deepcopy(infos)["ego"]["payoff_terms"] is terms
    with pytest.raises(TypeError, match="read-only"):
        terms["Q"] = 0.0
    with pytest.raises(TypeError, match="read-only"):
        terms.update(Q=0.0)
    clone = pickle.loads(pickle.dumps(terms))
    assert clone == terms and type(clone) is type(terms)
    mutable = dict(terms)
    mutable["Q"] = -1.0
    assert terms["Q"] != -1.0


def test_track_extend_refuses_points_past_its_buffer():
    env = gtp_env.parallel_env(mode="one_shot")
    env.reset(seed=0)
    track = env._tracks["ego"]
    path = env._path("ego", env.scene.nominal("ego"))
    with pytest.raises(ValueError, match="do not fit in the track's 241 points"):
        track.extend(path, 10.0, 0.0, 241)  # the start point is taken: 240 fit
    assert track.extend(path, 10.0, 0.0, 240) is False
