"""``gtp-udrive simulate``: play two agents in a scenario and write the paper's figures.

Runs one episode of the PettingZoo environment (one-shot by default: the
paper's static game, both strategies chosen at t = 0 and the whole crossing
rolled out; ``--mode receding`` re-decides every 0.5 s) and writes to ``--out``:

- ``trajectories.png``: both paths with the boxes and safety ellipses at the
  impact instant (collision) or the critical instant (smallest gap), as the
  paper's figures 4a, 4b and 5a;
- ``gtc.png``: the gap to collision over time against G_crit (figures 4c, 5b);
- ``speeds.png``: both speed profiles, stops shaded;
- ``summary.json``: ``collision``, ``t_collision``, ``min_gtc``, ``t_min_gtc``,
  ``stops`` (per agent), ``conflict_zone`` (per agent), ``J`` (eq. 5 of the
  played strategies, certified by :func:`agents.equilibrium_gap`; in receding mode
  the strategies of the first decision), times in seconds. Every file is written
  atomically.

Agents: registered names (``gtp``, ``nominal``, ``gap_acceptance``, ...), shipped
models (``ppo``, ``sac``, ...) or a stable-baselines3 model file ``path.zip``, resolved
by :mod:`agents.resolve` (:func:`make_player`). Bad arguments are refused before any work.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

AGENTS = ("ego", "opponent")
MODES = ("one_shot", "receding")


def _check_count(value: Any, name: str, what: str) -> int:
    """``value`` as an int if it is an integer >= 0, else a ValueError naming the option."""
    from gtp_env.checks import check_int

    return check_int(f"{name} (--{name.replace('_', '-')})", value, 0, what=what)


def check_seed(seed: Any) -> int:
    """The episode seed, refused unless an integer >= 0 (gymnasium's rule)."""
    return _check_count(seed, "seed", "the episode seed")


def check_certify_budget(budget: Any) -> int:
    """The J certificate's budget, refused unless an integer >= 0."""
    return _check_count(
        budget, "certify_budget", "samples per player of the J certificate, 0 skips it"
    )


def make_player(text: str, role: str, mode: str) -> Any:
    """The agent ``text`` names for ``role``: a registered name, a shipped model or a ``.zip``
    model file (:func:`agents.resolve.resolve_agent`, as the tournament resolves it).

    Raises:
        ValueError: unknown name, or ``sb3`` without a model path.
        FileNotFoundError: the model file does not exist.
    """
    from agents.resolve import MODEL_AGENT, build_agent, resolve_agent

    if text.strip() == MODEL_AGENT:
        raise ValueError(
            f"agent {MODEL_AGENT!r} ({role}) needs a model path; give the .zip path instead, "
            f"e.g. --{role} models/ppo_oneshot_vs_nominal.zip"
        )
    return build_agent(resolve_agent(text, role, mode))


def simulate(
    scenario: str,
    ego: str | None = None,
    opponent: str | None = None,
    out: str | Path = "out",
    mode: str = "one_shot",
    seed: int = 0,
    certify_budget: int = 1024,
) -> dict[str, Any]:
    """Play ``ego`` against ``opponent`` in ``scenario`` and write figures and summary.

    Args:
        scenario: scenario name or YAML path.
        ego, opponent: agents (:func:`make_player`: registered names such as gtp,
            nominal, gap_acceptance, shipped models, ``.zip`` model paths); None takes
            the scenario's ``players``.
        out: output folder (created; refused up front if it exists as a file).
        mode: ``"one_shot"`` or ``"receding"``.
        seed: episode seed, >= 0 (initial conditions sampled from ranges, agents seeded).
        certify_budget: samples per player of the J certificate, >= 0 (0: skip J).

    Returns:
        The summary dict (also written to ``summary.json``).

    Raises:
        ValueError: a bad argument (ConfigError: a bad scenario), before any work.
    """
    import gtp_env
    from agents.gtp.certificate import equilibrium_gap
    from gtp_env.checks import check_out_dir
    from gtp_env.config import load_scenario
    from gtp_env.envs.lattice import players_lattice
    from gtp_env.io import atomic_path
    from gtp_env.model.metrics import episode_summary
    from gtp_env.model.payoff import payoff_matrix
    from gtp_env.render.plots import (
        gtc_over_time,
        plot_gtc,
        plot_speeds,
        plot_trajectories,
        save_figure,
    )

    seed, certify_budget = check_seed(seed), check_certify_budget(certify_budget)
    if mode not in MODES:
        raise ValueError(f"mode (--mode) must be one of {MODES}, got {mode!r}")
    out = check_out_dir(out)
    cfg = load_scenario(scenario)
    names = {"ego": ego or cfg.players["ego"], "opponent": opponent or cfg.players["opponent"]}
    players = {a: make_player(names[a], a, mode) for a in AGENTS}
    types = {a: getattr(players[a], "action_type", "continuous") for a in AGENTS}
    env = gtp_env.parallel_env(cfg, mode=mode, action_type=types, lattice=players_lattice(players))
    obs, infos = env.reset(seed=seed)
    scene0 = env.scene
    for n, a in enumerate(AGENTS):
        players[a].reset(seed=seed + n)
    first: dict[str, np.ndarray] = {}
    t0 = time.perf_counter()
    decisions = 0
    while env.agents:
        actions = {a: players[a].act(obs[a], infos[a]) for a in env.agents}
        obs, _, _, _, infos = env.step(actions)
        if not first:  # the strategies applied at the first decision
            first = {a: np.asarray(infos[a]["strategy"], dtype=float) for a in AGENTS}
        decisions += 1
    wall = time.perf_counter() - t0
    trajs = env.trajectories()
    ego_t, opp_t = trajs["ego"], trajs["opponent"]
    pay = payoff_matrix(ego_t, opp_t, cfg)
    summary = episode_summary(ego_t, opp_t, pay, cfg)
    summary["J"] = None
    if certify_budget:
        summary["J"] = equilibrium_gap(
            scene0, first["ego"], first["opponent"], budget=certify_budget
        ).J
    summary.update(
        {
            "scenario": cfg.name,
            "mode": mode,
            "seed": seed,
            "agents": names,
            "Q": {a: float(pay.player(a).Q[0, 0]) for a in AGENTS},
            "strategies": {a: [round(float(v), 4) for v in first[a]] for a in AGENTS},
            "decisions": decisions,
            "wall_time_s": round(wall, 3),
        }
    )

    out.mkdir(parents=True, exist_ok=True)
    t_mark = summary["t_collision"] if summary["collision"] else summary["t_min_gtc"]
    label = "t_impact" if summary["collision"] else "t_crit"
    stops = {a: [tuple(x) for x in summary["stops"][a]] for a in AGENTS}
    title = f"{cfg.name}: {names['ego']} (ego) vs {names['opponent']} (opponent), {label} = {t_mark:.2f} s"
    save_figure(plot_trajectories(cfg, ego_t, opp_t, t_mark, title=title), out / "trajectories.png")
    gtc = gtc_over_time(ego_t, opp_t)
    save_figure(
        plot_gtc(ego_t.t, gtc, cfg.safety.g_crit, t_mark=t_mark, stops=stops, mark_label=label),
        out / "gtc.png",
    )
    save_figure(plot_speeds(ego_t, opp_t, stops=stops, v_max=cfg.safety.v_max), out / "speeds.png")
    with atomic_path(out / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=2) + "\n")
    env.close()
    return summary


def describe(summary: dict[str, Any]) -> str:
    """One paragraph a person reads: what happened in the episode."""
    s, lines = summary, []
    lines.append(
        f"{s['scenario']} ({s['agents']['ego']} vs {s['agents']['opponent']}, {s['mode']}):"
    )
    if s["collision"]:
        lines.append(f"  collision at t = {s['t_collision']:.2f} s")
    else:
        lines.append(
            f"  no collision; smallest gap {s['min_gtc']:.2f} m at t = {s['t_min_gtc']:.2f} s"
        )
    for a in AGENTS:
        zone = s["conflict_zone"][a]
        z = (
            f"in the conflict zone {zone[0]:.2f}-{zone[1]:.2f} s"
            if zone
            else "never in the conflict zone"
        )
        st = ", ".join(f"{x:.2f}-{y:.2f} s" for x, y in s["stops"][a]) or "none"
        lines.append(f"  {a:8s}: {z}; stops: {st}; Q = {s['Q'][a]:.4f}")
    if s["J"] is not None:
        lines.append(f"  J of the played strategies (certified, eq. 5): {s['J']:.2e}")
    return "\n".join(lines)
