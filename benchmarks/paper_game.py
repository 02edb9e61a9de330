"""The paper's literal game on case 1: do the junction points alone avoid the collision?

The 4-D game (``strategy_space: waypoints``: each player picks W_p = (x2, y2, x3, y3) only;
both cruise at their initial 13 m/s and never wait) from case 1's initial conditions:

1. the paper's algorithm (nested PSO, ``mode="reference"``, default settings, seed 0)
   solves it; its pair is certified (:func:`agents.equilibrium_gap`) and played in the
   one-shot environment, which draws the figures ``gtp-udrive simulate`` draws
   (trajectories at the critical instant or impact, gap to collision, speeds);
2. a direct look at the whole waypoint box: --pairs x --pairs seeded uniform waypoint
   pairs of both players (payoff bimatrix): the share that collide, the largest gap to
   collision and the smallest safety-zone violation among them; and the ego's best
   response (certificate search) to the opponent's nominal waypoints;
3. the same scene in the default 6-D game (fast mode) for comparison.

Writes ``summary.json`` and the figures into --out (default ``docs/paper_game``), atomically.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from agents import equilibrium_gap, solve
from agents.gtp.certificate import best_response_search
from gtp_env.config import AGENTS, load_scenario
from gtp_env.io import atomic_path
from gtp_env.model.metrics import episode_summary
from gtp_env.model.payoff import NO_INTERACTION_GTC, payoff_matrix
from gtp_env.model.scene import evaluate, initial_scene, rollout_agent
from gtp_env.model.strategy import action_to_strategy, agent_bounds, strategy_to_action


def played(cfg, eq, out: Path | None) -> dict:
    """The pair played in the one-shot environment: its summary (and figures in ``out``)."""
    import gtp_env
    from gtp_env.render.plots import (
        gtc_over_time,
        plot_gtc,
        plot_speeds,
        plot_trajectories,
        save_figure,
    )

    env = gtp_env.parallel_env(cfg, mode="one_shot")
    env.reset(seed=0)
    actions = {
        a: strategy_to_action(eq.strategy(a), *agent_bounds(cfg, a)).astype(np.float32)
        for a in AGENTS
    }
    env.step(actions)
    tr = env.trajectories()
    ego, opp = tr["ego"], tr["opponent"]
    pay = payoff_matrix(ego, opp, cfg)
    summary = episode_summary(ego, opp, pay, cfg)
    env.close()
    if out is not None:
        t_mark = summary["t_collision"] if summary["collision"] else summary["t_min_gtc"]
        label = "t_impact" if summary["collision"] else "t_crit"
        t_mark = 0.0 if t_mark is None else t_mark
        stops = {a: [tuple(x) for x in summary["stops"][a]] for a in AGENTS}
        title = f"{cfg.name}, 4-D game, nested PSO: {label} = {t_mark:.2f} s"
        save_figure(plot_trajectories(cfg, ego, opp, t_mark, title=title), out / "trajectories.png")
        save_figure(
            plot_gtc(ego.t, gtc_over_time(ego, opp), cfg.safety.g_crit, t_mark=t_mark,
                     stops=stops, mark_label=label),
            out / "gtc.png",
        )  # fmt: skip
        save_figure(plot_speeds(ego, opp, stops=stops, v_max=cfg.safety.v_max), out / "speeds.png")
    keep = ("collision", "t_collision", "min_gtc", "t_min_gtc")
    return {k: summary[k] for k in keep if k in summary}


def answer(scene, eq, budget: int) -> dict:
    """A solve's pair, its certified J and its payoff terms."""
    cert = equilibrium_gap(scene, eq.ego, eq.opponent, budget=budget)
    return {
        "ego": [round(float(v), 4) for v in eq.ego],
        "opponent": [round(float(v), 4) for v in eq.opponent],
        "own_J": eq.J,
        "certified_J": cert.J,
        "certified_gaps": cert.gaps,
        "wall_time_s": round(eq.wall_time, 2),
        "terms": {a: {k: round(float(v), 4) for k, v in eq.terms[a].items()} for a in AGENTS},
    }


def waypoint_sample(scene, pairs: int, seed: int) -> dict:
    """Seeded uniform waypoints of both players (the 4-D box), every pair's payoff."""
    rng = np.random.default_rng(seed)
    traj = {}
    for a in AGENTS:
        low, high = agent_bounds(scene.config, a)
        traj[a] = rollout_agent(scene, a, action_to_strategy(rng.uniform(-1, 1, (pairs, 6)),
                                                             low, high))  # fmt: skip
    pay = payoff_matrix(traj["ego"], traj["opponent"], scene.config)
    interacting = pay.min_gtc < NO_INTERACTION_GTC
    worst_zone = np.maximum(pay.ego.safety_zone, pay.opponent.safety_zone)
    worst_C = np.maximum(pay.ego.C, pay.opponent.C)  # every constraint of C(s), eq. 16
    return {
        "pairs": pairs * pairs,
        "collision_share": float(pay.collision.mean()),
        "pairs_feasible_for_both": int((worst_C <= 0).sum()),
        "smallest_worst_C": float(worst_C.min()),
        "share_feasible_ego": float((pay.ego.C <= 0).mean()),
        "share_feasible_opponent": float((pay.opponent.C <= 0).mean()),
        "largest_min_gtc_m": float(pay.min_gtc[interacting].max()) if interacting.any() else None,
        "share_sharing_the_box": float(interacting.mean()),
        "smallest_zone_violation": float(worst_zone.min()),
        "share_without_zone_violation": float((worst_zone <= 0).mean()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/paper_game", help="folder of summary and figures")
    parser.add_argument("--pairs", type=int, default=1024, help="waypoint samples per player")
    parser.add_argument("--budget", type=int, default=2048, help="certificate samples per player")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    cfg4 = load_scenario("case1", strategy_space="waypoints")
    scene4 = initial_scene(cfg4, 0)
    summary: dict = {"scenario": "case1", "strategy_space": "waypoints"}

    print("1. the 4-D game by the nested PSO (reference mode) ...", flush=True)
    ref = solve(scene4, mode="reference", seed=0)
    summary["reference_4d"] = {**answer(scene4, ref, args.budget), **played(cfg4, ref, out)}
    print(json.dumps(summary["reference_4d"], indent=1), flush=True)

    print("2. the waypoint box directly ...", flush=True)
    summary["waypoint_sample"] = waypoint_sample(scene4, args.pairs, seed=0)
    nominal = scene4.nominal("opponent")
    br, q, _ = best_response_search(scene4, "ego", nominal, budget=8 * args.budget)
    pay, ego, opp = evaluate(scene4, br, nominal)
    s = episode_summary(ego, opp, pay, cfg4)
    summary["ego_best_response_to_nominal"] = {
        "ego": [round(float(v), 4) for v in br], "Q": q, "collision": s["collision"],
        "min_gtc": s["min_gtc"], "safety_zone": float(pay.ego.safety_zone[0, 0]),
    }  # fmt: skip
    print(json.dumps({k: summary[k] for k in ("waypoint_sample", "ego_best_response_to_nominal")},
                     indent=1), flush=True)  # fmt: skip

    print("3. the same scene in the 6-D game (fast mode) ...", flush=True)
    cfg6 = load_scenario("case1")
    scene6 = initial_scene(cfg6, 0)
    fast = solve(scene6)
    summary["fast_6d"] = {**answer(scene6, fast, args.budget), **played(cfg6, fast, None)}
    print(json.dumps(summary["fast_6d"], indent=1), flush=True)

    with atomic_path(out / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=1) + "\n")
    print(f"wrote {out}/summary.json and the figures")


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"total {time.perf_counter() - t0:.0f} s")
