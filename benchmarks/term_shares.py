"""Where each payoff term matters: its share of Q (eq. 15) in play and at the equilibria.

Q = w_safe I_safe + w_eff I_eff + lambda max(C, 0) (eqs. 13, 15, 16), with C the largest
of the constraint terms. Each evaluation's Q is split into the parts of the terms
:data:`TERMS`: ``w_safe I_safe`` to ``I_safe``, ``w_eff I_eff`` to ``I_eff``, and the
penalty to the constraint term that sets C (safety zone, lane boundary, off-road,
curvature excess, infeasible path). Three sets of evaluations, both players' Q each:

- ``tournament``: the one-shot tournament's scenes (the scene seeds of ``gtp-udrive
  evaluate``, base seed 0) played by the standard agents (the README's pairs
  ``--ego gtp,ppo,sac,nominal,gap_acceptance --opponent nominal,gap_acceptance,gtp,ppo``),
  the executed payoff of every episode (``info["payoff_terms"]``);
- ``shipped``: the fast solver's equilibrium of the shipped scenarios ``case1`` and
  ``case2`` (``nominal`` starts as ``case1`` does);
- ``random``: its equilibrium of ``--scenes`` default scenes (seeds from
  ``--first-scene``; no choice of this script was made on them).

At every equilibrium, also what rules out each player's deviations: its payoff over a
grid of deviations (the equilibrium's and the nominal waypoints x cruise speeds 0-13 m/s
x waits 0-6 s) against the other's equilibrium strategy, and for each deviation worse
than the equilibrium the term whose part of Q rose most. And case 1's waypoints check:
the ego's equilibrium speed plan on the nominal waypoints.

Writes ``term_shares.json`` (every evaluation's terms and the aggregates),
``term_shares.md`` (the tables of ``docs/fidelity.md``) and ``term_shares.png`` into
``--out``::

    PYTHONPATH=. python benchmarks/term_shares.py --out runs/term_shares

``--episodes 20 --seeds 1 --scenes 5`` is a quick run; ``--report term_shares.json``
recomputes the tables and the figure of a saved run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from agents import solve
from baselines.tournament_play import OTHER_SEED, build_all
from gtp_env.config import ScenarioConfig, load_scenario
from gtp_env.io import atomic_path
from gtp_env.model.scene import Scene, evaluate, initial_scene
from gtp_env.model.strategy import TAU, V_C, WAYPOINTS

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import cpu_model  # noqa: E402 (a sibling script)

TERMS = (
    "I_safe",
    "I_eff",
    "safety_zone",
    "lane_boundary",
    "off_road",
    "curvature_excess",
    "infeasible",
)
"""The terms Q is split into, in table order."""
PENALTY_TERMS = TERMS[2:]
"""The constraint terms of C (eq. 16): the penalty goes to the one that sets C."""
STANDARD_EGOS = ("gtp", "ppo", "sac", "nominal", "gap_acceptance")
STANDARD_OPPONENTS = ("nominal", "gap_acceptance", "gtp", "ppo")
DEVIATION_V_C = np.arange(0.0, 13.0 + 1e-9, 0.5)
"""Cruise speeds of the deviation grid [m/s]."""
DEVIATION_TAU = np.array([0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0])
"""Waits of the deviation grid [s]."""
NEVER_SHARED = 100.0
"""min GTC when the vehicles never occupy the box together [m]
(:data:`gtp_env.model.pair_reference.NO_INTERACTION_GTC`)."""


# --------------------------------------------------------------------------- #
# Splitting Q
# --------------------------------------------------------------------------- #


def parts(terms: Mapping[str, float], cfg: ScenarioConfig) -> dict[str, float]:
    """Each term's part of Q (:data:`TERMS`; they sum to Q up to rounding).

    Args:
        terms: one player's payoff terms (``Payoffs.terms`` or ``info["payoff_terms"]``).
        cfg: the scenario (weights, lambda, the infeasible violation).
    """
    pay = cfg.payoff
    out = dict.fromkeys(TERMS, 0.0)
    out["I_safe"] = pay.w_safe * float(terms["I_safe"])
    out["I_eff"] = pay.w_eff * float(terms["I_eff"])
    values = {k: float(terms[k]) for k in PENALTY_TERMS[:-1]}
    values["infeasible"] = pay.infeasible_violation if terms["infeasible"] else 0.0
    top = max(values, key=values.__getitem__)  # first in TERMS order on ties
    out[top] = float(terms["penalty"])
    return out


def _record(terms: Mapping[str, float], cfg: ScenarioConfig, **labels: Any) -> dict[str, Any]:
    row = {**labels, "Q": float(terms["Q"]), "min_gtc": float(terms["min_gtc"])}
    row["collision"] = bool(terms["collision"])
    row.update({f"part_{k}": v for k, v in parts(terms, cfg).items()})
    row.update({k: float(terms[k]) for k in TERMS})
    return row


MEAN_SHARE_MIN_Q = 1e-6
"""Evaluations with a smaller Q are left out of the mean share: at V_max the whole of a
Q of 1e-44 is I_safe's exp(-100), a share that says nothing."""


def aggregate(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Per term: its share of the summed Q, its mean share of each evaluation's Q (those
    with Q >= :data:`MEAN_SHARE_MIN_Q`), and the share of evaluations where it is above 0
    (I_safe: above its never-shared value exp(-100 m / G_crit), i.e. min GTC < 100 m)."""
    q = np.array([r["Q"] for r in rows])
    gtc = np.array([r["min_gtc"] for r in rows])
    big = q >= MEAN_SHARE_MIN_Q
    out: dict[str, Any] = {"n": len(rows), "Q_mean": float(q.mean()) if len(q) else None}
    for k in TERMS:
        part = np.array([r[f"part_{k}"] for r in rows])
        raw = np.array([r[k] for r in rows])
        above = gtc < NEVER_SHARED if k == "I_safe" else raw > 0.0
        out[k] = {
            "share_of_total": float(part.sum() / q.sum()) if q.sum() > 0 else None,
            "mean_share": float(np.mean(part[big] / q[big])) if big.any() else None,
            "nonzero": float(np.mean(above)) if len(q) else None,
        }
    out["never_shared"] = float(np.mean(gtc >= NEVER_SHARED)) if len(gtc) else None
    out["collision"] = float(np.mean([r["collision"] for r in rows])) if len(rows) else None
    return out


# --------------------------------------------------------------------------- #
# The sets
# --------------------------------------------------------------------------- #


def tournament_rows(
    egos: Sequence[str], opponents: Sequence[str], episodes: int, seeds: int, base_seed: int
) -> list[dict[str, Any]]:
    """Both players' executed terms in every one-shot episode of the tournament's scenes
    (the scene seeds, agent seeds and agents of ``gtp-udrive evaluate``)."""
    import gtp_env
    from agents.resolve import resolve_agent

    setup = {
        "egos": [resolve_agent(n, "ego", "one_shot") for n in egos],
        "opponents": [resolve_agent(n, "opponent", "one_shot") for n in opponents],
        "mode": "one_shot",
        "gtp_kwargs": {},
    }
    ego_agents, opp_agents = build_all(setup)
    cfg = load_scenario("default")
    envs: dict[tuple[str, str], Any] = {}
    rows = []
    bar = tqdm(total=len(ego_agents) * len(opp_agents) * episodes * seeds, desc="tournament")
    for k in range(seeds):
        scene_seeds = np.random.SeedSequence([base_seed, k]).generate_state(episodes).tolist()
        for i, scene_seed in enumerate(scene_seeds):
            for e_label, ego in ego_agents.items():
                for o_label, opp in opp_agents.items():
                    types = tuple(getattr(a, "action_type", "continuous") for a in (ego, opp))
                    if types not in envs:
                        action_type = {"ego": types[0], "opponent": types[1]}
                        envs[types] = gtp_env.parallel_env(
                            "default", mode="one_shot", action_type=action_type
                        )
                    env = envs[types]
                    obs, infos = env.reset(seed=int(scene_seed))
                    ego.reset(seed=int(scene_seed))
                    opp.reset(seed=int(scene_seed) ^ OTHER_SEED)
                    while env.agents:
                        act = {
                            "ego": ego.act(obs["ego"], infos["ego"]),
                            "opponent": opp.act(obs["opponent"], infos["opponent"]),
                        }
                        obs, _, _, _, infos = env.step(act)
                    for agent in ("ego", "opponent"):
                        labels = {"set": "tournament", "ego": e_label, "opponent": o_label}
                        labels.update({"seed": k, "episode": i, "player": agent})
                        rows.append(_record(infos[agent]["payoff_terms"], cfg, **labels))
                    bar.update()
    bar.close()
    return rows


def _deviations(scene: Scene, agent: str, eq_strategy: np.ndarray) -> np.ndarray:
    """The deviation grid of ``agent`` (module docstring), (K, 6)."""
    rows = []
    for wp in (eq_strategy[WAYPOINTS], scene.nominal(agent)[WAYPOINTS]):
        for v in DEVIATION_V_C:
            for t in DEVIATION_TAU:
                s = np.empty(6)
                s[WAYPOINTS], s[V_C], s[TAU] = wp, v, t
                rows.append(s)
    return np.array(rows)


def equilibrium_rows(
    name: str, scene: Scene, set_name: str
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], dict[str, Any]]:
    """The terms of both players at the fast solver's equilibrium of ``scene``, what rules
    out their deviations (one row per deviation worse than the equilibrium: the term whose
    part rose most), and the equilibrium itself."""
    cfg = scene.config
    eq = solve(scene)
    pay, _, _ = evaluate(scene, eq.ego[None], eq.opponent[None])
    rows, deciding = [], []
    for agent in ("ego", "opponent"):
        base = parts(pay.terms(agent), cfg)
        rows.append(_record(pay.terms(agent), cfg, set=set_name, scene=name, player=agent))
        devs = _deviations(scene, agent, eq.ego if agent == "ego" else eq.opponent)
        if agent == "ego":
            dev_pay, _, _ = evaluate(scene, devs, eq.opponent[None])
        else:
            dev_pay, _, _ = evaluate(scene, eq.ego[None], devs)
        q_eq = float(pay.player(agent).Q[0, 0])
        for d in range(len(devs)):
            ij = (d, 0) if agent == "ego" else (0, d)
            terms = dev_pay.terms(agent, *ij)
            if terms["Q"] <= q_eq + 1e-9:
                continue
            rise = {k: v - base[k] for k, v in parts(terms, cfg).items()}
            top = max(rise, key=rise.__getitem__)
            deciding.append(
                {"set": set_name, "scene": name, "player": agent, "term": top,
                 "dQ": terms["Q"] - q_eq}
            )  # fmt: skip
    info = {
        "scene": name,
        "J": float(eq.J),
        "ego": eq.ego.tolist(),
        "opponent": eq.opponent.tolist(),
        "Q": {a: float(pay.player(a).Q[0, 0]) for a in ("ego", "opponent")},
        "min_gtc": float(pay.min_gtc[0, 0]),
        "collision": bool(pay.collision[0, 0]),
    }
    return rows, deciding, info


def aggregates(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """:func:`aggregate` of each set of the report."""
    sets = {
        "tournament": [r for r in rows if r["set"] == "tournament"],
        "tournament, no collision": [
            r for r in rows if r["set"] == "tournament" and not r["collision"]
        ],
        "shipped equilibria": [r for r in rows if r["set"] == "shipped"],
        "random equilibria": [r for r in rows if r["set"] == "random"],
    }
    return {k: aggregate(v) for k, v in sets.items()}


def deciding_table(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Per term: the share of the worse deviations it decides, and their median dQ."""
    out: dict[str, Any] = {"n": len(rows)}
    for k in TERMS:
        dq = [r["dQ"] for r in rows if r["term"] == k]
        out[k] = {
            "share": len(dq) / len(rows) if rows else None,
            "median_dQ": float(np.median(dq)) if dq else None,
        }
    return out


def waypoints_check(scene: Scene) -> dict[str, Any]:
    """Case 1: the ego's equilibrium speed plan (v_c, tau) on the nominal waypoints against
    the opponent's equilibrium strategy, beside the equilibrium itself."""
    eq = solve(scene)
    moved = eq.ego.copy()
    moved[WAYPOINTS] = scene.nominal("ego")[WAYPOINTS]
    out = {"ego_equilibrium": eq.ego.tolist(), "ego_nominal_waypoints": moved.tolist()}
    for key, s in (("equilibrium", eq.ego), ("nominal_waypoints", moved)):
        pay, _, _ = evaluate(scene, s[None], eq.opponent[None])
        t = pay.terms("ego")
        out[key] = {k: t[k] for k in ("Q", "I_safe", "I_eff", "safety_zone", "penalty",
                                      "min_gtc", "collision")}  # fmt: skip
    return out


# --------------------------------------------------------------------------- #
# Report
# --------------------------------------------------------------------------- #

_NAMES = {
    "I_safe": "I_safe (eq. 9)",
    "I_eff": "I_eff (eq. 6)",
    "safety_zone": "safety zone (eqs. 10-12)",
    "lane_boundary": "lane boundary",
    "off_road": "off-road",
    "curvature_excess": "curvature excess",
    "infeasible": "infeasible path",
}


def _pct(x: float | None, digits: int = 1) -> str:
    if x is None:
        return "-"
    if 0 < abs(x) < 10 ** (-digits - 2):
        return f"{100 * x:.1g}%"
    return f"{100 * x:.{digits}f}%"


def markdown(result: Mapping[str, Any]) -> str:
    """The tables of the report."""
    sets = result["aggregates"]
    cols = list(sets)
    lines = ["Share of Q (summed over the set) / mean share of each Q (Q >= 1e-6) / share of "
             "evaluations where the term is above 0 (I_safe: min GTC < 100 m):", "",
             "| term | " + " | ".join(f"{c} (n = {sets[c]['n']})" for c in cols) + " |",
             "|---|" + "---:|" * len(cols)]  # fmt: skip
    for k in TERMS:
        cells = [
            f"{_pct(sets[c][k]['share_of_total'])} / {_pct(sets[c][k]['mean_share'])} / "
            f"{_pct(sets[c][k]['nonzero'], 0)}"
            for c in cols
        ]
        lines.append(f"| {_NAMES[k]} | " + " | ".join(cells) + " |")
    lines.append("| mean Q | " + " | ".join(f"{sets[c]['Q_mean']:.4g}" for c in cols) + " |")
    lines.append("| min GTC = 100 m (never in the box together) | "
                 + " | ".join(_pct(sets[c]["never_shared"], 0) for c in cols) + " |")  # fmt: skip
    lines.append("| collision | " + " | ".join(_pct(sets[c]["collision"], 0) for c in cols) + " |")
    dec = result["deciding"]
    lines += ["", "What rules out the deviations worse than the equilibrium (share of them / "
              "median dQ of those):", "",
              "| term | " + " | ".join(f"{c} (n = {dec[c]['n']})" for c in dec) + " |",
              "|---|" + "---:|" * len(dec)]  # fmt: skip
    for k in TERMS:
        cells = []
        for c in dec:
            d = dec[c][k]
            dq = "-" if d["median_dQ"] is None else f"{d['median_dQ']:.3g}"
            cells.append(f"{_pct(d['share'])} / {dq}")
        lines.append(f"| {_NAMES[k]} | " + " | ".join(cells) + " |")
    wc = result["case1_waypoints"]
    lines += ["", "Case 1: the ego's equilibrium speed plan on its equilibrium waypoints and "
              "on the nominal ones:", "",
              "| ego waypoints | Q | I_eff | safety zone | min GTC [m] | collision |",
              "|---|---:|---:|---:|---:|---|"]  # fmt: skip
    for key in ("equilibrium", "nominal_waypoints"):
        t = wc[key]
        lines.append(f"| {key.replace('_', ' ')} | {t['Q']:.4f} | {t['I_eff']:.4f} | "
                     f"{t['safety_zone']:.3g} | {t['min_gtc']:.1f} | {t['collision']} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def figure(result: Mapping[str, Any]) -> Any:
    """Stacked bars: each term's mean share of Q per set (left) and the terms that rule out
    the worse deviations at the equilibria (right)."""
    from matplotlib.figure import Figure

    colours = ["#1f4e9c", "#7fa7d9", "#d62728", "#ff9896", "#9467bd", "#8c564b", "#7f7f7f"]
    fig = Figure(figsize=(9.0, 3.8))
    fig.subplots_adjust(left=0.2, right=0.98, top=0.9, bottom=0.3, wspace=0.75)
    panels = (
        (result["aggregates"], "mean_share", "each term's mean share of Q"),
        (result["deciding"], "share", "what rules out a worse deviation"),
    )
    for n, (data, key, title) in enumerate(panels):
        ax = fig.add_subplot(1, 2, n + 1)
        names = list(data)
        left = np.zeros(len(names))
        for k, col in zip(TERMS, colours, strict=True):
            w = np.array([data[c][k][key] or 0.0 for c in names])
            ax.barh(names, w, left=left, color=col, label=_NAMES[k] if n == 0 else None)
            left += w
        ax.set_xlim(0, 1)
        ax.set_title(title, fontsize=10)
        ax.tick_params(labelsize=8)
        ax.invert_yaxis()
    fig.legend(loc="lower center", ncol=4, fontsize=7, frameon=False)
    return fig


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=200, help="tournament scenes per seed")
    p.add_argument("--seeds", type=int, default=3, help="tournament seeds")
    p.add_argument("--scenes", type=int, default=50, help="random default scenes solved")
    p.add_argument("--first-scene", type=int, default=0, help="seed of the first random scene")
    p.add_argument("--egos", default=",".join(STANDARD_EGOS))
    p.add_argument("--opponents", default=",".join(STANDARD_OPPONENTS))
    p.add_argument("--out", type=Path, default=Path("runs/term_shares"))
    p.add_argument("--report", type=Path, default=None,
                   help="a saved term_shares.json: recompute its tables and figure into "
                        "--out without playing")  # fmt: skip
    args = p.parse_args(argv)
    if args.report is not None:
        if not args.report.is_file():
            p.error(f"--report {str(args.report)!r} is not a file; expected a term_shares.json")
        result = json.loads(args.report.read_text())
        result["aggregates"] = aggregates(result["rows"])
        args.out.mkdir(parents=True, exist_ok=True)
        return report(result, args.out)
    for name in ("episodes", "seeds", "scenes"):
        if getattr(args, name) < 1:
            p.error(f"--{name} must be >= 1, got {getattr(args, name)}")
    if args.first_scene < 0:
        p.error(f"--first-scene must be >= 0, got {args.first_scene}")
    if args.out.exists() and not args.out.is_dir():
        p.error(f"--out {str(args.out)!r} is a file; expected a folder")
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

    # ------------------------------------------------------------ tournament
    egos, opps = args.egos.split(","), args.opponents.split(",")
    rows = tournament_rows(egos, opps, args.episodes, args.seeds, base_seed=0)
    # ------------------------------------------------------------ equilibria
    deciding: dict[str, list] = {"shipped": [], "random": []}
    equilibria: dict[str, list] = {"shipped": [], "random": []}
    scenes = [(n, initial_scene(load_scenario(n), 0), "shipped") for n in ("case1", "case2")]
    cfg = load_scenario("default")
    first = args.first_scene
    scenes += [(f"default/{s}", initial_scene(cfg, s), "random")
               for s in range(first, first + args.scenes)]  # fmt: skip
    for name, scene, set_name in tqdm(scenes, desc="equilibria"):
        r, d, info = equilibrium_rows(name, scene, set_name)
        rows += r
        deciding[set_name] += d
        equilibria[set_name].append(info)

    result = {
        "command": " ".join([sys.executable, *sys.argv]),
        "machine": cpu_model(),
        "args": {k: str(v) for k, v in vars(args).items()},
        "aggregates": aggregates(rows),
        "deciding": {
            "shipped equilibria": deciding_table(deciding["shipped"]),
            "random equilibria": deciding_table(deciding["random"]),
        },
        "case1_waypoints": waypoints_check(scenes[0][1]),
        "equilibria": equilibria,
        "rows": rows,
        "wall_time_s": round(time.perf_counter() - t0, 1),
    }
    with atomic_path(args.out / "term_shares.json") as tmp:
        tmp.write_text(json.dumps(result, indent=1) + "\n")
    return report(result, args.out)


def report(result: dict[str, Any], out: Path) -> int:
    """Print the tables and write ``term_shares.md`` and ``term_shares.png`` into ``out``."""
    text = markdown(result)
    print(text)
    with atomic_path(out / "term_shares.md") as tmp:
        tmp.write_text(text)
    from gtp_env.render.plots import save_figure

    save_figure(figure(result), out / "term_shares.png", dpi=150)
    print(f"wrote {out}/term_shares.{{json,md,png}} ({result['wall_time_s']} s of play)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
