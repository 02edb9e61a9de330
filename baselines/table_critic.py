"""A safety critic fitted on saved payoff tables, taught where it is unsure, cross-validated.

:mod:`baselines.safety_critic` builds a critic's data by playing every lattice row of each
scene of a DQN run (its pool and a few thousand more scenes). A payoff table of
:mod:`baselines.lattice_oracle` (``--save``) holds the same data for any number of scenes:
each row's Q and collision against the opponent's answer, and the scene's first
observation. This module fits the critic (:func:`baselines.safety_critic.fit_critic`, the
same MLP and training) on such tables and attaches it to discrete models (issue 18,
``dqn_gtp_shielded``'s fourth stage, docs/rl.md).

::

    # scenes the critic of the tables is unsure of (no row below 0.005), solved into a table
    python -m baselines.table_critic mine --tables t26.npz t27.npz --candidates 1000000 \\
        --stream 28 --models models/dqn_oneshot_vs_gtp_capped/seeds/seed0.zip \\
        --exclude heldout25.npz --out m28.npz
    # the threshold: a critic fitted on all tables but one (and on every --train-also
    # table), each model played under it on the one left out
    python -m baselines.table_critic cv --tables t26.npz t27.npz --train-also m28.npz \\
        --models models/dqn_oneshot_vs_gtp_capped/seeds/seed*.zip
    # ... and the shield's penalty with it (a fitted Q-network's q - penalty p)
    python -m baselines.table_critic cv --tables t26.npz t27.npz --thresholds 0.005 \\
        --penalties 0,30,100,300 --models runs/q6/seed*.zip
    # a critic per model on every table, attached: <out>/<model stem>_shielded.zip
    python -m baselines.table_critic fit --tables t26.npz t27.npz --train-also m28.npz \\
        --threshold 0.005 --models models/dqn_oneshot_vs_gtp_capped/seeds/seed*.zip --out runs/crit

``mine`` is active learning for the critic. Its unsafe picks sit in the few scenes where
it finds no row clearly safe (the other car's answer flips between going first and
yielding), and more scenes drawn at random do not teach it those. So ``mine`` draws many
candidate scenes (their first observations only, about 0.1 ms each), keeps those where
the critic of the tables gives no row a probability below ``--below`` and solves only
those. Each critic's torch seed is its model's training seed (a ``seed<k>`` file name,
else 0). Tables must share one lattice, the models' own, and hold disjoint scenes.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.safety import UNSAFE_Q, SafetyCritic, check_penalty, shielded_rows, unsafe_rows

THRESHOLDS = (0.001, 0.002, 0.005, 0.01, 0.02, 0.05)
"""The thresholds :func:`cross_validate` compares by default."""


def load_tables(paths: Sequence[str | Path]) -> list[dict[str, np.ndarray]]:
    """The payoff tables of ``paths``, checked to share one lattice and no scene."""
    if not paths:
        raise ValueError("give at least one payoff table")
    tables, seen = [], {}
    for path in paths:
        with np.load(path) as f:
            table = {k: f[k] for k in f.files}
        missing = {"obs", "Q", "collision", "seeds", "lattice"} - set(table)
        if missing:
            raise ValueError(f"{path} lacks {sorted(missing)}: rebuild it with lattice_oracle")
        if tables and str(table["lattice"]) != str(tables[0]["lattice"]):
            raise ValueError(f"{path} has another lattice than {paths[0]}")
        for s in set(table["seeds"].tolist()):  # a table may draw a scene twice
            if s in seen:
                raise ValueError(f"scene {s} is in both {seen[s]} and {path}")
            seen[s] = path
        tables.append(table)
    return tables


def model_seed(path: str | Path) -> int:
    """The training seed in a model's file name (``seed<k>.zip``, ``..._seed<k>/model.zip``),
    else 0."""
    for name in (Path(path).stem, Path(path).parent.name):
        m = re.search(r"seed(\d+)$", name)
        if m:
            return int(m[1])
    return 0


def load_dqn(model_path: str | Path, table: dict[str, np.ndarray]) -> Any:
    """The DQN of ``model_path`` as an :class:`agents.sb3_agent.SB3Agent`; ValueError for
    another algorithm or a model trained on another lattice than ``table``'s."""
    from agents.sb3_agent import SB3Agent
    from baselines.table_play import check_lattice

    agent = SB3Agent(model_path)
    if agent.algo != "DQN":
        raise ValueError(f"{model_path} is a {agent.algo}; a safety critic shields a DQN")
    check_lattice(str(model_path), agent, table)
    return agent


def q_values(agent: Any, obs: np.ndarray) -> np.ndarray:
    """A DQN agent's (:func:`load_dqn`) Q-values of every row for observations ``obs``
    (N, d): (N, K)."""
    import torch

    with torch.no_grad():
        return agent.model.q_net(torch.as_tensor(np.asarray(obs, np.float32))).numpy()


def _stack(tables: Sequence[dict[str, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    obs = np.concatenate([t["obs"] for t in tables])
    unsafe = np.concatenate([unsafe_rows(t["Q"], t["collision"]) for t in tables])
    return obs, unsafe


def fit_on_tables(
    tables: Sequence[dict[str, np.ndarray]], seed: int, threshold: float, epochs: int
) -> SafetyCritic:
    """A critic (the ego label: a collision or Q > UNSAFE_Q) on every scene of ``tables``."""
    from baselines.safety_critic import fit_critic

    obs, unsafe = _stack(tables)
    return fit_critic(
        obs,
        unsafe,
        epochs=epochs,
        seed=seed,
        threshold=threshold,
        info={"scenes": len(obs), "label": "Q > 1 or a collision, from payoff tables"},
    )


def scores(rows: np.ndarray, table: dict[str, np.ndarray]) -> dict[str, float]:
    """:func:`baselines.table_play.row_scores` of one row per scene, with the mean Q of the
    safe picks (NaN if none is)."""
    from baselines.table_play import row_scores

    q = table["Q"][np.arange(len(rows)), rows]
    safe = q <= UNSAFE_Q
    return row_scores(rows, table) | {
        "Q_mean_safe": float(q[safe].mean()) if safe.any() else float("nan")
    }


def _mean_of_numbers(values: Sequence[float]) -> float:
    """The mean of the values that are not NaN (NaN if none is)."""
    kept = [v for v in values if not np.isnan(v)]
    return float(np.mean(kept)) if kept else float("nan")


def cv_key(threshold: float, penalty: float = 0.0) -> str:
    """The key of a threshold [-] and penalty [value units] in :func:`cross_validate`'s
    scores: ``"0.005"``, or ``"0.005@100"`` with a penalty."""
    return str(threshold) if penalty == 0 else f"{threshold}@{penalty:g}"


def cross_validate(
    tables: Sequence[dict[str, np.ndarray]],
    models: Sequence[str | Path],
    thresholds: Sequence[float] = THRESHOLDS,
    epochs: int | None = None,
    train_also: Sequence[dict[str, np.ndarray]] = (),
    penalties: Sequence[float] = (0.0,),
) -> dict[str, Any]:
    """Leave one table out: a critic per model fitted on the other tables (and on
    ``train_also``, never left out: e.g. a table of :func:`mine`), the model played under it
    on the left-out table at every threshold and shield penalty
    (:attr:`agents.safety.SafetyCritic.penalty`: ``argmax q - penalty p`` among the rows let
    through; ``q`` the model's Q-values).

    Returns:
        ``{"folds": [...], "total": {key: {"Q_mean", "unsafe", "collisions",
        "Q_mean_safe"}}, "chosen": threshold, "chosen_penalty": penalty}``, keyed by
        :func:`cv_key`; the chosen pair has the fewest unsafe picks, and of those the
        lowest mean Q.
    """
    from baselines.safety_critic import EPOCHS

    if len(tables) < 2:
        raise ValueError(f"cross-validation needs at least 2 tables, got {len(tables)}")
    penalties = [check_penalty(x) for x in penalties] or [0.0]
    pairs = [(t, x) for x in penalties for t in thresholds]
    folds = []
    agents = {str(path): load_dqn(path, tables[0]) for path in models}
    for i, held in enumerate(tables):
        rest = [t for j, t in enumerate(tables) if j != i] + list(train_also)
        for path in models:
            critic = fit_on_tables(rest, model_seed(path), max(thresholds), epochs or EPOCHS)
            q = q_values(agents[str(path)], held["obs"])
            p = critic.unsafe_probability(held["obs"])
            unshielded = scores(q.argmax(axis=1), held)
            by_key = {cv_key(t, x): scores(shielded_rows(q, p, t, x), held) for t, x in pairs}
            folds.append({"table": i, "model": str(path), "unshielded": unshielded, **by_key})
    total = {}
    for t, x in pairs:
        rows = [f[cv_key(t, x)] for f in folds]
        total[cv_key(t, x)] = {
            "Q_mean": float(np.mean([r["Q_mean"] for r in rows])),
            "unsafe": int(sum(r["unsafe"] for r in rows)),
            "collisions": int(sum(r["collisions"] for r in rows)),
            "Q_mean_safe": _mean_of_numbers([r["Q_mean_safe"] for r in rows]),
        }
    chosen = min(pairs, key=lambda tx: (total[cv_key(*tx)]["unsafe"], total[cv_key(*tx)]["Q_mean"]))
    return {"folds": folds, "total": total, "chosen": chosen[0], "chosen_penalty": chosen[1]}


def shield_models(
    tables: Sequence[dict[str, np.ndarray]],
    models: Sequence[str | Path],
    out_dir: str | Path,
    threshold: float,
    epochs: int | None = None,
    table_paths: Sequence[str] = (),
    penalty: float = 0.0,
) -> list[Path]:
    """A critic per model on all ``tables``, attached (:func:`baselines.safety_critic.attach`)
    as ``<out_dir>/<stem>_shielded.zip``, with ``<stem>_shielded_critic.json`` beside it (the
    critic's scenes and figures). ``penalty``: :attr:`agents.safety.SafetyCritic.penalty`."""
    import dataclasses
    import time

    from baselines.run_folder import write_json
    from baselines.safety_critic import EPOCHS, attach

    out = []
    scene_seeds = np.concatenate([t["seeds"] for t in tables]).tolist()
    _, unsafe = _stack(tables)
    for path in models:
        load_dqn(path, tables[0])  # a DQN of the tables' lattice
        t0 = time.perf_counter()
        critic = fit_on_tables(tables, model_seed(path), threshold, epochs or EPOCHS)
        critic = dataclasses.replace(critic, penalty=penalty)
        fit_s = time.perf_counter() - t0
        stem = Path(path).stem if Path(path).stem != "model" else Path(path).parent.name
        target = attach(path, critic, Path(out_dir) / f"{stem}_shielded.zip")
        write_json(
            Path(out_dir) / f"{stem}_shielded_critic.json",
            {
                "model": str(path),
                "shielded": str(target),
                "tables": list(table_paths),
                "scenes": len(scene_seeds),
                "unsafe_share": float(unsafe.mean()),
                "threshold": threshold,
                "penalty": critic.penalty,
                "epochs": epochs or EPOCHS,
                "seed": model_seed(path),
                "fit_s": round(fit_s, 1),
                "scene_seeds": scene_seeds,
            },
        )
        out.append(target)
    return out


MINE_BELOW = 0.005
"""``mine`` keeps the candidate scenes where no row's unsafe probability is below this."""


def unsure_scenes(
    critic: SafetyCritic,
    lattice: Any,
    candidates: int,
    stream: int,
    below: float = MINE_BELOW,
    progress: bool = False,
) -> list[int]:
    """Scene seeds, of ``candidates`` drawn from ``np.random.default_rng([stream, 0])``, in
    which ``critic`` finds no row with an unsafe probability below ``below``."""
    import gymnasium
    from tqdm.auto import tqdm

    import gtp_env  # noqa: F401  (registers the envs)
    from baselines.lattice_oracle import DISCRETE_ONE_SHOT

    if candidates < 1:
        raise ValueError(f"candidates must be >= 1, got {candidates!r}")
    if not 0.0 < below <= 1.0:
        raise ValueError(f"below must be in (0, 1], got {below!r}")
    seeds = np.random.default_rng([stream, 0]).integers(0, 2**31 - 1, candidates)
    env = gymnasium.make(DISCRETE_ONE_SHOT, opponent="nominal", lattice=lattice)
    kept: list[int] = []
    starts = range(0, candidates, 10_000)  # the first observation needs no opponent
    for start in tqdm(starts, desc="candidates", unit="x10k", disable=not progress):
        chunk = seeds[start : start + 10_000]
        obs = np.stack([env.reset(seed=int(s))[0] for s in chunk])
        unsure = ~(critic.unsafe_probability(obs) < below).any(axis=1)
        kept.extend(int(s) for s in chunk[unsure])
    env.close()
    return list(dict.fromkeys(kept))


def mine(
    tables: Sequence[dict[str, np.ndarray]],
    model: str | Path,
    candidates: int,
    stream: int,
    below: float = MINE_BELOW,
    processes: int = 2,
    epochs: int | None = None,
    progress: bool = True,
    exclude: Sequence[int] = (),
) -> dict[str, np.ndarray]:
    """The payoff table (against ``gtp``, no reference) of the scenes a critic fitted on
    ``tables`` (with ``model``'s seed) is unsure of (:func:`unsure_scenes`), without the
    scenes the tables hold and those of ``exclude`` (e.g. a held-out table's)."""
    from baselines.lattice_oracle import payoff_table
    from baselines.safety_critic import EPOCHS

    load_dqn(model, tables[0])  # a DQN of the tables' lattice
    critic = fit_on_tables(tables, model_seed(model), below, epochs or EPOCHS)
    lattice = json.loads(str(tables[0]["lattice"]))
    known = {int(s) for t in tables for s in t["seeds"].tolist()} | set(map(int, exclude))
    seeds = [
        s
        for s in unsure_scenes(critic, lattice, candidates, stream, below, progress)
        if s not in known
    ]
    if not seeds:
        raise ValueError(f"no scene of {candidates} candidates is unsure at {below}")
    return payoff_table(seeds, lattice, "gtp", None, processes, progress=progress)


def main(argv: Sequence[str] | None = None) -> int:
    from baselines.run_folder import write_json

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("command", choices=("cv", "fit", "mine"))
    p.add_argument("--tables", nargs="+", required=True, help="payoff tables (.npz)")
    p.add_argument("--models", nargs="+", required=True, help="DQN model files (.zip)")
    p.add_argument(
        "--train-also", nargs="*", default=[], help="cv: tables always trained on, never scored"
    )
    p.add_argument("--thresholds", default=",".join(map(str, THRESHOLDS)), help="cv: compared")
    p.add_argument(
        "--penalties", default="0", help="cv: shield penalties compared (comma-separated)"
    )
    p.add_argument("--threshold", type=float, default=None, help="fit: the critic's threshold")
    p.add_argument(
        "--penalty", type=float, default=0.0, help="fit: q - penalty * p among the rows let through"
    )
    p.add_argument("--epochs", type=int, default=None)
    p.add_argument("--candidates", type=int, default=1_000_000, help="mine: scenes drawn")
    p.add_argument("--stream", type=int, default=None, help="mine: seed of the candidates")
    p.add_argument("--below", type=float, default=MINE_BELOW, help="mine: the unsure level")
    p.add_argument("--processes", type=int, default=2, help="mine: solving processes")
    p.add_argument(
        "--exclude", nargs="*", default=[], help="mine: tables whose scenes are never drawn"
    )
    p.add_argument("--no-progress", action="store_true")
    p.add_argument(
        "--out", default=None, help="fit: folder of the shielded models; cv: .json; mine: .npz"
    )
    a = p.parse_args(argv)
    try:
        tables = load_tables([*a.tables, *a.train_also])
        tables, train_also = tables[: len(a.tables)], tables[len(a.tables) :]
        if train_also and a.command != "cv":
            tables = tables + train_also  # fit and mine train on every table
        if a.command == "cv":
            try:
                thresholds = [float(t) for t in a.thresholds.split(",")]
                penalties = [float(x) for x in a.penalties.split(",")]
            except ValueError:
                p.error(
                    f"--thresholds {a.thresholds!r} / --penalties {a.penalties!r}: expected "
                    "comma-separated numbers"
                )
            result = cross_validate(
                tables, a.models, thresholds, a.epochs, train_also, penalties=penalties
            )
            chosen = {k: result[k] for k in ("chosen", "chosen_penalty")}
            print(json.dumps({"total": result["total"], **chosen}, indent=1))
            if a.out:
                write_json(Path(a.out), result)
        elif a.command == "mine":
            if a.stream is None or a.out is None or len(a.models) != 1:
                p.error("mine needs --stream, --out and one model (its seed seeds the critic)")
            from baselines.lattice_oracle import save_table

            held = []
            for path in a.exclude:
                with np.load(path) as f:
                    held.extend(int(x) for x in f["seeds"].tolist())
            table = mine(
                tables,
                a.models[0],
                a.candidates,
                a.stream,
                a.below,
                a.processes,
                a.epochs,
                not a.no_progress,
                held,
            )
            save_table(table, a.out)
            print(f"{len(table['seeds'])} unsure scenes of {a.candidates}: wrote {a.out}")
        else:
            if a.threshold is None or a.out is None:
                p.error("fit needs --threshold and --out")
            for path in shield_models(
                tables,
                a.models,
                a.out,
                a.threshold,
                a.epochs,
                [*a.tables, *a.train_also],
                a.penalty,
            ):
                print(path)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
