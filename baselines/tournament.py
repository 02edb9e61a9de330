"""The tournament: every ego policy against every opponent, over the same seeded scenes.

::

    gtp-udrive evaluate --ego gtp,ppo,sac,nominal,gap_acceptance \\
        --opponent nominal,gap_acceptance,gtp,ppo --episodes 200 --seeds 3 --out DIR

Agents (``--ego`` / ``--opponent``, comma-separated):

- registered agents (:func:`agents.resolve.registered_names`): ``gtp``, ``nominal``,
  ``gap_acceptance``, ...;
- shipped models (:data:`agents.resolve.MODEL_ALIASES`): ``ppo``, ``sac``
  (as ego: trained against ``nominal``; as opponent: the self-play model of the
  same algorithm, since an ego policy drives the left-turn route only),
  ``ppo_gtp``, ``sac_gtp`` (ego trained against ``gtp``), ``ppo_selfplay``,
  ``sac_selfplay`` (either role), ``dqn`` (ego on the discrete lattice); the file
  is ``models/<algo>_<mode>_...zip`` of the tournament's mode;
- any model file: ``label=path/to/model.zip`` (or just the path);
- an RLlib checkpoint folder (``gtp-udrive train --backend rllib``): ``rllib:path``,
  ``label=path`` or the folder's path. Model files and checkpoints are pickles: only
  load files you trust.

**[choice: tournament-mode]** **Mode**: ``--mode one_shot`` (default) is the paper's static game:
both players commit to a whole strategy from the initial scene, one step per
episode; fast, and the best-response gap is exact to the search's resolution.
``--mode receding`` re-decides every 0.5 s (the ``gtp`` agent then solves at
every decision: give it ``--gtp-budget-ms``); the best-response gap is not
defined there and is reported as NaN.

Scenes: seed ``k`` of ``--seeds`` draws ``--episodes`` scene seeds from
``SeedSequence([base_seed, k])``; every pair plays the same scenes. Work is
split into chunks of scenes over a ``spawn`` process pool (``--workers``, 2 by
default; one torch thread each), or over Ray actors (``--backend ray``, locally or on
the cluster ``--ray-address`` names: :mod:`baselines.tournament_ray`); inside a worker, one-shot decisions of the
deterministic ``gtp`` agent and best responses to the same opponent strategy
are computed once per scene and reused across pairs (exact, see
:class:`agents.cached.CachedAgent`). A chunk's play: :mod:`baselines.tournament_play`.

**Training seeds** (``--training-seeds``): seed ``k`` then also plays training seed ``k``
(by seed number) of every shipped model that ships its training seeds beside it
(``models/<name>/seeds/``, :func:`agents.resolve.training_seed_models`), so each seed is a
draw of both the scenes and the learner, and the CIs cover the spread over training
seeds; the other agents play the same model in every seed.

Every argument and agent is checked (agents built once) before anything is played.
Outputs in ``--out`` (written only once every episode was played, each
atomically): ``results.csv`` (one row per
pair, each metric's mean over seeds and its 95% CI half-width),
``results.md`` (the same as a Markdown table), ``episodes.csv`` (every
episode), ``heatmap_<metric>.png`` (ego x opponent, per metric),
``payoff_scatter.png`` (mean payoff of each player per pair) and
``tournament.json`` (arguments, command, agent files, wall time). Metrics:
:mod:`baselines.metrics`; tables and figures: :mod:`baselines.tournament_report`.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import numbers
import os
import shlex
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.resolve import resolve_agent
from baselines import tournament_play
from baselines.tournament_report import render, write_files

MODES = ("one_shot", "receding")
"""The game's modes: the paper's static game, or a new decision every 0.5 s."""
BACKENDS = ("processes", "ray")
"""Where the chunks are played: a spawn process pool on this machine, or Ray actors."""


INT_OPTIONS: dict[str, tuple[str, int]] = {
    "episodes": ("--episodes", 1),
    "seeds": ("--seeds", 1),
    "workers": ("--workers", 1),
    "br_budget": ("--br-budget", 0),
    "base_seed": ("--base-seed", 0),
    "chunk": ("--chunk", 1),
}
"""Integer arguments of :func:`run_tournament`: name -> (command-line option, minimum)."""


def _check_int(name: str, value: Any) -> int:
    """``value`` of argument ``name`` (:data:`INT_OPTIONS`) as an int, or a ValueError."""
    from gtp_env.checks import check_int

    option, minimum = INT_OPTIONS[name]
    return check_int(f"{option} ({name})", value, minimum)


def _check_options(
    mode: str,
    gtp_budget_ms: Any,
    ints: Mapping[str, Any],
    backend: str = "processes",
    ray_address: str | None = None,
) -> str:
    """Validate the arguments of :func:`run_tournament`; the canonical mode name.

    Raises:
        ValueError: naming the option, the bad value and what was expected.
    """
    for name, value in ints.items():
        _check_int(name, value)
    if backend not in BACKENDS:
        raise ValueError(f"--backend (backend) must be one of {BACKENDS}, got {backend!r}")
    if ray_address is not None and backend != "ray":
        raise ValueError(f"--ray-address ({ray_address!r}) needs --backend ray")
    canonical = {"oneshot": "one_shot"}.get(mode, mode)
    if canonical not in MODES:
        raise ValueError(f"--mode (mode) must be one of {MODES}, got {mode!r}")
    if gtp_budget_ms is not None and not (
        isinstance(gtp_budget_ms, numbers.Real) and 0 < gtp_budget_ms < math.inf
    ):
        raise ValueError(
            "--gtp-budget-ms (gtp_budget_ms) must be a finite number > 0 [ms] "
            f"(None: solve to convergence), got {gtp_budget_ms!r}"
        )
    return canonical


def _resolve_all(names: Sequence[str], role: str, mode: str) -> list[dict[str, Any]]:
    """The agent specs of one role (:func:`resolve_agent`), with unique labels."""
    option = "--ego (egos)" if role == "ego" else "--opponent (opponents)"
    if isinstance(names, str) or len(names) == 0:
        raise ValueError(f"{option} must be a non-empty list of agent names, got {names!r}")
    specs = [resolve_agent(n, role, mode) for n in names]
    labels = [s["label"] for s in specs]
    if len(set(labels)) != len(labels):
        raise ValueError(f"duplicate {role} labels {labels}; use label=path.zip")
    return specs


def _check_training_seeds(specs: Sequence[Mapping[str, Any]], seeds: int) -> list[str]:
    """The labels of the agents whose training seeds ``--training-seeds`` plays: each
    shipped model that ships its training seeds (:func:`agents.resolve.training_seed_models`).

    Raises:
        ValueError: no agent ships training seeds, or one ships fewer than ``seeds``.
    """
    varied = [s for s in specs if s.get("training_seeds")]
    if not varied:
        raise ValueError(
            "--training-seeds: none of the agents ships its training seeds (a shipped "
            f"model's models/<name>/seeds/); agents: {[s['label'] for s in specs]}"
        )
    for s in varied:
        if len(s["training_seeds"]) < seeds:
            raise ValueError(
                f"--training-seeds: agent {s['label']!r} ships {len(s['training_seeds'])} "
                f"training seeds, fewer than --seeds ({seeds}); use --seeds "
                f"{len(s['training_seeds'])} or fewer"
            )
    return list(dict.fromkeys(s["label"] for s in varied))


def _make_out(out: Path) -> None:
    """Create the output folder ``out`` (before anything is played).

    Raises:
        ValueError: ``out`` cannot be created or is not writable.
    """
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValueError(
            f"--out (out_dir): cannot create the folder {str(out)!r} ({err.strerror or err})"
        ) from err
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"--out (out_dir): the folder {str(out)!r} is not writable")


def _play(
    setup: dict[str, Any],
    tasks: list,
    workers: int,
    bar: Any,
    backend: str = "processes",
    ray_address: str | None = None,
) -> list[dict[str, Any]]:
    """Every task's episode records: on ``workers`` Ray actors (``backend="ray"``), in this
    process (``workers == 1``; it must have run :func:`~baselines.tournament_play.setup_worker`)
    or over a spawn pool of ``workers`` processes."""
    records: list[dict[str, Any]] = []
    if backend == "ray":
        from baselines.tournament_ray import play_on_ray

        return play_on_ray(setup, tasks, workers, bar, ray_address)
    if workers == 1:
        for task in tasks:
            res = tournament_play.run_chunk(task)
            records += res
            bar.update(len(res))
        return records
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(workers, initializer=tournament_play.init_worker, initargs=(setup,)) as pool:
        for res in pool.imap_unordered(tournament_play.run_chunk, tasks):
            records += res
            bar.update(len(res))
    return records


def run_tournament(
    egos: Sequence[str],
    opponents: Sequence[str],
    episodes: int = 200,
    seeds: int = 3,
    out_dir: str | os.PathLike = "tournament",
    *,
    mode: str = "one_shot",
    scenario: str = "default",
    workers: int = 2,
    br_budget: int = 256,
    gtp_budget_ms: float | None = None,
    base_seed: int = 0,
    chunk: int = 10,
    progress: bool = True,
    command: str | None = None,
    backend: str = "processes",
    ray_address: str | None = None,
    training_seeds: bool = False,
) -> dict[str, Any]:
    """Play every ego against every opponent and write the outputs (module docstring).

    Every argument and agent is checked before anything is played, and the output
    files are written only once every episode was played (each atomically).

    Args:
        egos, opponents: agent names (see the module docstring).
        episodes: scenes per seed (>= 1).
        seeds: seeds (independent sets of scenes, >= 1); the CIs are over these.
        out_dir: output folder (created if needed; must not be a file).
        mode: ``"one_shot"`` or ``"receding"``.
        scenario: scenario name or YAML path.
        workers: worker processes (>= 1; 1: in this process), or Ray actors.
        br_budget: samples of the best-response search (>= 0; 0: skip the gap).
        gtp_budget_ms: per-solve budget of the ``gtp`` agent [ms] (> 0; None: to convergence).
        base_seed: seed of the scene seeds (>= 0).
        chunk: scenes per task (>= 1).
        progress: show a progress bar.
        command: the command line to record (None: ``sys.argv``).
        backend: ``"processes"`` (a spawn pool on this machine) or ``"ray"`` (Ray actors).
        ray_address: the Ray cluster of ``backend="ray"`` (None: a local Ray session).
        training_seeds: seed ``k`` also plays training seed ``k`` of every shipped model
            that ships its training seeds (:func:`_check_training_seeds`), so the CIs
            cover training seeds as well as scenes; the other agents play as they are.

    Returns:
        ``{"rows": per-pair aggregates, "files": written file names, "wall_time_s": ...}``.

    Raises:
        ValueError: a bad argument, agent or scenario, or ``out_dir`` is a file.
        FileNotFoundError: a model file does not exist.
    """
    from tqdm.auto import tqdm

    from gtp_env.checks import check_out_dir
    from gtp_env.config import load_scenario

    t0 = time.perf_counter()
    ints = {
        "episodes": episodes,
        "seeds": seeds,
        "workers": workers,
        "br_budget": br_budget,
        "base_seed": base_seed,
        "chunk": chunk,
    }
    mode = _check_options(mode, gtp_budget_ms, ints, backend, ray_address)
    load_scenario(scenario)  # a bad scenario fails here, not in a worker
    ego_specs = _resolve_all(egos, "ego", mode)
    opp_specs = _resolve_all(opponents, "opponent", mode)
    varied = _check_training_seeds(ego_specs + opp_specs, seeds) if training_seeds else []
    out = check_out_dir(out_dir)
    gtp_kwargs = {} if gtp_budget_ms is None else {"budget_ms": float(gtp_budget_ms)}
    setup = {
        "egos": ego_specs,
        "opponents": opp_specs,
        "mode": mode,
        "scenario": scenario,
        "br_budget": int(br_budget),
        "gtp_kwargs": gtp_kwargs,
        "training_seeds": bool(training_seeds),
    }
    if workers == 1 and backend == "processes":
        tournament_play.setup_worker(setup)  # the agents, built (and checked) once here
    else:  # one clear error here, not one per pool worker
        for k in range(seeds if training_seeds else 1):
            tournament_play.build_all(setup, k if training_seeds else None)
    _make_out(out)
    scene_seeds = {
        k: np.random.SeedSequence([base_seed, k]).generate_state(episodes).tolist()
        for k in range(seeds)
    }
    tasks = [
        (k, [(i, scene_seeds[k][i]) for i in range(j, min(j + chunk, episodes))])
        for k in range(seeds)
        for j in range(0, episodes, chunk)
    ]
    n_pairs = len(ego_specs) * len(opp_specs)
    bar = tqdm(total=n_pairs * episodes * seeds, desc="tournament", unit="ep", disable=not progress)
    records = _play(setup, tasks, workers, bar, backend, ray_address)
    bar.close()

    # ---------------------------------------------------------------- aggregate, write
    header = (
        f"Tournament: {mode} mode, scenario {scenario!r}, {episodes} episodes x {seeds} seeds "
        f"per pair; mean ± 95% CI over seeds (Student's t). Lower Q is better.\n\n"
    )
    if varied:
        header += (
            f"Seed k also plays training seed k of {', '.join(varied)}: the CIs cover "
            "their training seeds as well as the scenes.\n\n"
        )
    rows, files = render(
        records,
        n_pairs * episodes * seeds,
        [s["label"] for s in ego_specs],
        [s["label"] for s in opp_specs],
        header,
    )
    wall = time.perf_counter() - t0
    meta = {
        "command": command or shlex.join([sys.executable, *sys.argv]),
        "cwd": os.getcwd(),
        "egos": ego_specs,
        "opponents": opp_specs,
        "episodes": episodes,
        "seeds": seeds,
        "mode": mode,
        "scenario": scenario,
        "workers": workers,
        "backend": backend,
        "ray_address": ray_address,
        "br_budget": br_budget,
        "gtp_budget_ms": gtp_budget_ms,
        "training_seeds": varied,
        "base_seed": base_seed,
        "chunk": chunk,
        "wall_time_s": round(wall, 2),
        "files": [*files, "tournament.json"],
        "cpu_count": os.cpu_count(),
    }
    files["tournament.json"] = (json.dumps(meta, indent=2) + "\n").encode()
    write_files(out, files)
    return {"rows": rows, "files": meta["files"], "wall_time_s": wall, "out_dir": str(out)}


def build_parser(prog: str = "gtp-udrive evaluate") -> argparse.ArgumentParser:
    """The arguments of ``gtp-udrive evaluate`` (= ``python -m baselines.tournament``)."""
    p = argparse.ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--ego",
        default="gtp,ppo,sac,nominal,gap_acceptance",
        help="comma-separated ego agents (names, shipped models, label=path.zip)",
    )
    p.add_argument(
        "--opponent",
        default="nominal,gap_acceptance,gtp,ppo",
        help="comma-separated opponent agents",
    )
    p.add_argument("--episodes", type=int, default=200, help="scenes per seed")
    p.add_argument("--seeds", type=int, default=3, help="seeds (sets of scenes); CIs are over them")
    p.add_argument("--out", default="tournament", help="output folder")
    p.add_argument(
        "--mode",
        choices=("one_shot", "oneshot", "receding"),
        default="one_shot",
        help="one_shot (the paper's static game, default) or receding",
    )
    p.add_argument("--scenario", default="default", help="scenario name or YAML path")
    p.add_argument("--workers", type=int, default=2, help="worker processes (or Ray actors)")
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="processes",
        help="processes (a spawn pool on this machine, the default) or ray (Ray actors)",
    )
    p.add_argument(
        "--ray-address",
        default=None,
        help="with --backend ray: an existing Ray cluster (host:port or auto; default: a "
        "local Ray session)",
    )
    p.add_argument(
        "--br-budget",
        type=int,
        default=256,
        help="samples of the ego's best-response search (0: no gap)",
    )
    p.add_argument(
        "--gtp-budget-ms",
        type=float,
        default=None,
        help="per-solve time budget of the gtp agent [ms] (default: to convergence)",
    )
    p.add_argument("--base-seed", type=int, default=0, help="seed of the scene seeds")
    p.add_argument("--chunk", type=int, default=10, help="scenes per worker task")
    p.add_argument(
        "--training-seeds",
        action="store_true",
        help="seed k also plays training seed k of every shipped model that ships its "
        "training seeds (models/<name>/seeds/): CIs over training seeds and scenes",
    )
    p.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``gtp-udrive evaluate``; prints the Markdown table."""
    a = build_parser().parse_args(argv)
    res = run_tournament(
        a.ego.split(","),
        a.opponent.split(","),
        a.episodes,
        a.seeds,
        a.out,
        mode=a.mode,
        scenario=a.scenario,
        workers=a.workers,
        br_budget=a.br_budget,
        gtp_budget_ms=a.gtp_budget_ms,
        base_seed=a.base_seed,
        chunk=a.chunk,
        progress=a.progress,
        backend=a.backend,
        ray_address=a.ray_address,
        training_seeds=a.training_seeds,
    )
    print((Path(res["out_dir"]) / "results.md").read_text(encoding="utf-8"))
    print(f"wrote {', '.join(res['files'])} to {res['out_dir']} in {res['wall_time_s']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
