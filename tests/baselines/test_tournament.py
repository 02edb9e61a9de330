"""The tournament's outputs, and its metrics on hand-made episodes."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gtp_env
from baselines.metrics import METRICS, aggregate, ego_clear_time, episode_metrics, mean_ci
from baselines.tournament import run_tournament
from baselines.tournament_play import play_episode
from gtp_env.config import load_scenario
from gtp_env.model.rollout import Trajectory
from gtp_env.model.scene import Scene, VehicleState, evaluate, initial_scene
from gtp_env.model.strategy import TAU, V_C, WAYPOINTS, agent_bounds, strategy_to_action

REPO = Path(__file__).resolve().parents[2]


class Fixed:
    """Plays one fixed strategy (strategy units) as a normalized action."""

    def __init__(self, strategy):
        self.strategy = np.asarray(strategy, dtype=float)

    def reset(self, seed=None):
        pass

    def act(self, observation, info):
        low, high = agent_bounds(info["scene"].config, info["agent"])
        return np.clip(strategy_to_action(self.strategy, low, high), -1, 1).astype(np.float32)


class Nominal:
    def reset(self, seed=None):
        pass

    def act(self, observation, info):
        return Fixed(info["scene"].nominal(info["agent"])).act(observation, info)


# --------------------------------------------------------------------------- metrics


def test_known_collision_nominal_scenario():
    """Paper's nominal case: both nominal, they collide; the ego never 'clears'."""
    env = gtp_env.parallel_env("nominal", mode="one_shot")
    ep = play_episode(env, Nominal(), Nominal(), 0)
    m = ep["metrics"]
    assert m["collision"] == 1.0 and m["min_gtc"] == 0.0
    assert m["safety_violation"] == 1.0
    assert m["clear_time"] == env.cfg.time.horizon  # censored: a collision never clears
    assert m["stop"] == 0.0 and math.isnan(m["stop_time"])
    assert m["Q_ego"] > 100  # the penalty lambda max(C, 0)


def test_known_stop_interval_and_clear_time():
    """The ego stops at the line and waits tau = 2 s; far opponent: no interaction."""
    cfg = load_scenario(
        "default", ego={"distance": 20.0, "speed": 6.0}, opponent={"distance": 130.0, "speed": 8.0}
    )
    env = gtp_env.parallel_env(cfg, mode="one_shot")
    scene = initial_scene(cfg, 0)
    wait = scene.nominal("ego")
    wait[V_C], wait[TAU] = 8.0, 2.0
    ep = play_episode(env, Fixed(wait), Nominal(), 0)
    m = ep["metrics"]
    assert m["stop"] == 1.0
    # stopped from the first instant at rest to the last: the wait, to one time step
    assert m["stop_time"] == pytest.approx(2.0, abs=cfg.time.dt + 1e-9)
    assert m["collision"] == 0.0 and m["min_gtc"] == 100.0 and m["safety_violation"] == 0.0
    assert 0.0 < m["clear_time"] < cfg.time.horizon
    # going without the wait clears sooner, by about the wait
    go = wait.copy()
    go[TAU] = 0.0
    m_go = play_episode(env, Fixed(go), Nominal(), 0)["metrics"]
    assert m_go["stop"] == 0.0 and m_go["clear_time"] < m["clear_time"] - 1.5


def _traj(v: np.ndarray, dt: float, cfg) -> Trajectory:
    """A hand-made straight approach (never reaching the box) with speeds ``v``."""
    t = np.arange(v.size) * dt
    s = -60.0 + np.concatenate([[0.0], np.cumsum(v[:-1] * dt)])
    z = np.zeros((1, v.size))
    veh = cfg.ego.vehicle
    return Trajectory(
        t=t,
        s=s[None],
        v=v[None],
        a=z,
        x=z + 1.75,
        y=s[None] + 80.0,
        theta=z + np.pi / 2,
        xc=z + 1.75,
        yc=s[None] + 80.0,
        thetac=z + np.pi / 2,
        kappa=z,
        feasible=np.array([True]),
        max_abs_kappa=np.zeros(1),
        stop_skipped=np.array([False]),
        route="left",
        approach="south",
        vehicle=veh,
    )


def test_hand_made_stop_interval_exact():
    cfg = load_scenario("default")
    dt = cfg.time.dt
    v = np.full(241, 5.0)
    v[40:101] = 0.0  # stopped from t = 2.00 s to t = 5.00 s
    v[150:161] = 0.0  # and again 7.50 s .. 8.00 s
    traj = _traj(v, dt, cfg)
    terms = {"collision": False, "safety_zone": 0.0, "min_gtc": 100.0, "Q": 0.3}
    m = episode_metrics(traj, traj, terms, terms, cfg)
    assert m["stop"] == 1.0 and m["stop_time"] == pytest.approx(3.0 + 0.5)
    assert m["clear_time"] == cfg.time.horizon  # never entered the box: censored
    v0 = np.concatenate([[0.0, 0.0], np.full(239, 5.0)])  # starts at rest: not a stop
    m0 = episode_metrics(_traj(v0, dt, cfg), traj, terms, terms, cfg)
    assert m0["stop"] == 0.0


def test_clear_time_censoring():
    cfg = load_scenario("default")
    traj = _traj(np.full(241, 5.0), cfg.time.dt, cfg)
    assert ego_clear_time(traj, cfg) == cfg.time.horizon
    assert ego_clear_time(traj, cfg, collision=True) == cfg.time.horizon


def test_receding_clear_time_is_censored_at_the_episode_duration():
    """Regression (issue 17): receding episodes run past the horizon T_h to the episode
    duration, so a receding ego that never clears is censored there, not at T_h."""
    assert ego_clear_time(_traj(np.full(241, 5.0), 0.05, load_scenario("default")),
                          load_scenario("default"), censor_at=30.0) == 30.0  # fmt: skip
    stopped = Fixed(np.r_[load_scenario("default").strategy_boxes["left"].nominal, 0.0, 0.0])
    env = gtp_env.parallel_env(mode="receding")
    ep = play_episode(env, stopped, Nominal(), 0)
    assert ep["outcome"] == "timeout"
    assert ep["metrics"]["clear_time"] == env.cfg.time.episode_duration == 30.0
    assert env.scene.time == pytest.approx(30.0)
    one_shot = play_episode(gtp_env.parallel_env(mode="one_shot"), stopped, Nominal(), 0)
    assert one_shot["metrics"]["clear_time"] == env.cfg.time.horizon  # one-shot: T_h


def test_aggregate_mean_and_ci_over_seeds():
    recs = []
    for seed, vals in enumerate([[0.0, 1.0], [1.0, 1.0], [0.0, 0.0]]):
        for i, c in enumerate(vals):
            recs.append(
                {
                    "ego": "a",
                    "opponent": "b",
                    "seed": seed,
                    "episode": i,
                    "collision": c,
                    "min_gtc": float(10 * seed + i),
                    "stop_time": math.nan if c else 1.0,
                }
            )
    (row,) = aggregate(recs, metrics=("collision", "min_gtc_p5", "stop_time"))
    seed_means = np.array([0.5, 1.0, 0.0])
    assert row["episodes"] == 6 and row["seeds"] == 3
    assert row["collision"] == pytest.approx(0.5)
    assert row["collision_ci95"] == pytest.approx(4.303 * seed_means.std(ddof=1) / math.sqrt(3))
    p5 = [np.percentile([10 * s, 10 * s + 1], 5) for s in range(3)]
    assert row["min_gtc_p5"] == pytest.approx(np.mean(p5))
    # stop time: NaN episodes skipped; seed 1 has no stop at all -> mean over 2 seeds
    assert row["stop_time"] == pytest.approx(1.0)
    assert mean_ci([2.0]) == (2.0, pytest.approx(math.nan, nan_ok=True), 1)


# --------------------------------------------------------------------------- tournament


def test_tournament_writes_every_output(tmp_path):
    out = tmp_path / "t"
    res = run_tournament(
        ["nominal", "cautious"],
        ["gap_acceptance"],
        episodes=3,
        seeds=2,
        out_dir=out,
        workers=2,
        br_budget=32,
        chunk=2,
        progress=False,
    )
    for name in (
        "results.csv",
        "results.md",
        "episodes.csv",
        "tournament.json",
        "payoff_scatter.png",
        "heatmap_collision.png",
        "heatmap_br_gap.png",
    ):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert not list(out.glob(".*tmp*")), "temporary files left behind"
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert [(r["ego"], r["opponent"]) for r in rows] == [
        ("nominal", "gap_acceptance"),
        ("cautious", "gap_acceptance"),
    ]
    assert all(r["episodes"] == "6" and r["seeds"] == "2" for r in rows)
    for m in METRICS:
        assert m in rows[0] and f"{m}_ci95" in rows[0]
    episodes = list(csv.DictReader((out / "episodes.csv").open()))
    assert len(episodes) == 2 * 3 * 2
    # every pair played the same scenes
    scenes = {(e["ego"], e["seed"], e["episode"]): e["scene_seed"] for e in episodes}
    assert all(scenes[("nominal", s, i)] == scenes[("cautious", s, i)] for _, s, i in scenes)
    # one-shot with a budget: every episode's gap is measured, against the opponent's play
    # alone: where both egos met the same opponent strategy in a scene, Q_ego - br_gap (the
    # payoff of the ego's best response) is the same for both
    best = {}
    for e in episodes:
        gap = float(e["br_gap"])
        assert math.isfinite(gap), e
        if gap > 0.0:
            best.setdefault((e["seed"], e["episode"]), []).append(float(e["Q_ego"]) - gap)
    assert any(len(q) == 2 for q in best.values())
    for q in best.values():
        assert max(q) == pytest.approx(min(q), abs=1e-9), q
    meta = json.loads((out / "tournament.json").read_text())
    assert meta["episodes"] == 3 and meta["seeds"] == 2
    assert "| nominal | gap_acceptance |" in (out / "results.md").read_text()
    assert res["rows"][0]["ego"] == "nominal"


def test_tournament_same_results_in_one_or_two_workers(tmp_path):
    kw = dict(episodes=2, seeds=1, br_budget=16, chunk=1, progress=False)
    a = run_tournament(["nominal"], ["aggressive"], out_dir=tmp_path / "a", workers=1, **kw)
    b = run_tournament(["nominal"], ["aggressive"], out_dir=tmp_path / "b", workers=2, **kw)
    for m in ("Q_ego", "Q_opponent", "min_gtc", "br_gap"):
        assert a["rows"][0][m] == pytest.approx(b["rows"][0][m])


@pytest.mark.parametrize("seed", [0, 6])
def test_best_response_gap_against_a_brute_force_best_response(seed):
    """An ego committed to its nominal waypoints has only its speed plan (v_c, tau) left
    to choose: a fine lattice of speed plans (0.025 m/s apart), evaluated by brute force
    against a fixed opponent, finds its best response to well under 1e-3 (an interior
    cruise speed in both scenes). The lattice's best then has gap ~0, a worse plan (the
    worst, which collides, and the median) its payoff above that best, and a payoff below
    the best response's gives 0."""
    from baselines.tournament_play import best_response_gap
    from gtp_env.envs.lattice import build_lattice

    cfg = load_scenario("default")
    start = initial_scene(cfg, seed)
    wp = tuple(start.nominal("ego")[WAYPOINTS])
    scene = Scene(
        config=cfg,
        ego=VehicleState(start.ego.s, start.ego.v, waypoints=wp),
        opponent=start.opponent,
        time=start.time,
    )
    opp = start.nominal("opponent")
    low, high = agent_bounds(cfg, "ego")
    spec = {
        "waypoints": "nominal",
        "v_c": np.linspace(low[V_C], high[V_C], 521).tolist(),
        "tau": [0.0, 0.5, 1.0, 2.0, 4.0],
    }
    plans = build_lattice(cfg, "ego", spec)
    q = evaluate(scene, plans, opp[None])[0].ego.Q[:, 0]
    best = float(q.min())
    assert low[V_C] < plans[q.argmin(), V_C] < high[V_C]  # not a corner of the box

    def gap(q_ego):
        return best_response_gap(scene, q_ego, opp, budget=64)

    assert gap(best) == pytest.approx(0.0, abs=1e-3)
    for other in (float(q.max()), float(np.median(q))):
        assert other - best > 1e-2
        assert gap(other) == pytest.approx(other - best, abs=1e-3)
    assert gap(best - 0.1) == 0.0


def test_evaluate_command_line(tmp_path):
    out = tmp_path / "cli"
    options = "--ego nominal --opponent nominal,cautious --episodes 2 --seeds 1 --workers 1"
    cmd = [sys.executable, "-m", "gtp_udrive", "evaluate", *options.split(), "--out", str(out)]
    cmd += ["--br-budget", "0", "--no-progress"]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "| nominal | cautious |" in res.stdout
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert rows[0]["br_gap"] == ""  # --br-budget 0: no gap
