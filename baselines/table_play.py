"""Play discrete one-shot policies on a saved payoff table: many thousand scenes in seconds.

Against a deterministic opponent a one-shot episode is fixed by the scene and the ego's
lattice row, so a table of :mod:`baselines.lattice_oracle` (every row's Q and collision
from each scene, against the opponent's cached answer) gives every policy's episode
without playing it: the policy picks its row from the scene's first observation, and
the table gives that row's outcome, exactly the env's. This is how issue 18's one-shot
DQN was judged on 20,000 held-out scenes (a tournament would solve each scene again).

::

    python -m baselines.table_play runs/h18m/heldout22_table.npz \\
        dqn_gtp dqn_gtp_capped shielded=runs/h18m/x_seed1/model.zip --out runs/h18m/play.json

A policy whose safety critic falls back on a model-based rule where it refuses every row
(:mod:`agents.fallback`; ``--fallback`` sets it for every shielded model) reads the scene:
each scene is rebuilt from its seed by resetting the table's env (its first observation
checked against the table's), and played one observation at a time as before.

Per policy: mean and median Q, the share of collisions and of unsafe rows (a payoff above
:data:`agents.safety.UNSAFE_Q`), the regret to each scene's best row, and the table's
reference ego (GTP-UDrive by default) on the same scenes, with the ratio of mean Qs.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.safety import UNSAFE_Q


def table_scenes(table: Mapping[str, np.ndarray]) -> Iterator[Any]:
    """Each scene of ``table`` (:class:`gtp_env.model.scene.Scene`), rebuilt from its seed by
    resetting the one-shot discrete env of the table's lattice (what
    :mod:`baselines.lattice_oracle` played).

    Raises:
        ValueError: the env's first observation of a seed is not the table's (another
            scenario or env version than the table's).
    """
    import gymnasium

    import gtp_env  # noqa: F401  (registers the ids)
    from baselines.lattice_oracle import DISCRETE_ONE_SHOT

    lattice = json.loads(str(table["lattice"])) if "lattice" in table else None
    env = gymnasium.make(DISCRETE_ONE_SHOT, opponent="nominal", lattice=lattice).unwrapped
    for seed, obs in zip(table["seeds"], table["obs"], strict=True):
        o, info = env.reset(seed=int(seed))
        if not np.array_equal(o, obs):
            raise ValueError(
                f"the env's first observation of seed {int(seed)} is not the table's: "
                "the scene cannot be rebuilt (another scenario or env version)"
            )
        yield info["scene"]


def table_rows(agent: Any, table: Mapping[str, np.ndarray]) -> np.ndarray:
    """The row ``agent`` picks from each scene's first observation, (N,) int; an agent that
    reads the scene (its ``needs_scene``) gets it in ``info["scene"]``, rebuilt by
    :func:`table_scenes`."""
    n_rows = table["Q"].shape[1]
    rows = np.empty(len(table["obs"]), int)
    scenes = table_scenes(table) if getattr(agent, "needs_scene", False) else None
    for i, obs in enumerate(table["obs"]):
        agent.reset(seed=int(table["seeds"][i]))
        info: dict[str, Any] = {"agent": "ego"}
        if scenes is not None:
            info["scene"] = next(scenes)
        row = agent.act(obs, info)
        if not isinstance(row, int | np.integer) or not 0 <= row < n_rows:
            raise ValueError(
                f"{agent!r} played {row!r}: expected a row index of the table's {n_rows}"
            )
        rows[i] = row
    return rows


def row_scores(rows: np.ndarray, table: Mapping[str, np.ndarray]) -> dict[str, float]:
    """Mean and median Q, collision and unsafe shares, regret and the reference's Q."""
    i = np.arange(len(rows))
    q = table["Q"][i, rows]
    best = table["Q"].min(axis=1)
    ref = table["reference_Q"]
    out = {
        "scenes": int(len(rows)),
        "Q_mean": float(q.mean()),
        "Q_median": float(np.median(q)),
        "collisions": int(table["collision"][i, rows].sum()),
        "unsafe": int((q > UNSAFE_Q).sum()),
        "regret_mean": float((q - best).mean()),
        "regret_median": float(np.median(q - best)),
        "oracle_Q_mean": float(best.mean()),
    }
    if np.isfinite(ref).all():
        out |= {
            "reference_Q_mean": float(ref.mean()),
            "ratio_to_reference": float(q.mean() / ref.mean()),
            "gap_to_reference_mean": float((q - ref).mean()),
        }
    return out


def check_lattice(label: str, agent: Any, table: Mapping[str, np.ndarray]) -> None:
    """Refuse a model trained on another lattice than the table's (its rows mean other
    strategies)."""
    from gtp_env.envs.lattice import agent_spec

    if "lattice" not in table:
        raise ValueError("the table does not say its lattice: rebuild it with lattice_oracle")
    spec = agent_spec(json.loads(str(table["lattice"])), "ego")
    if spec != agent.lattice_spec:
        raise ValueError(
            f"{label} was trained on the lattice {agent.lattice_spec}, the table has {spec}"
        )


def plot_tails(
    payoffs: Mapping[str, np.ndarray], reference: np.ndarray | None, path: str | Path
) -> None:
    """The share of scenes with a payoff above each Q (log-log), one line per ego: the
    tail that carries a mean Q, and where each ego's collisions start."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gtp_env.io import atomic_path

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    lines = dict(payoffs)
    if reference is not None and np.isfinite(reference).all():
        lines["reference (GTP-UDrive)"] = reference
    for label, q in lines.items():
        q = np.sort(np.asarray(q))
        share = 1.0 - np.arange(len(q)) / len(q)
        ax.step(q, share, where="post", label=f"{label} (mean {q.mean():.3f})")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.axvline(UNSAFE_Q, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("payoff Q of the scene (lower is better)")
    ax.set_ylabel("share of scenes with a payoff >= Q")
    ax.set_title(f"per-scene payoffs, {len(q):,} scenes")
    ax.legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)


def _load_agent(text: str, fallback: str | None = None) -> tuple[str, Any]:
    from agents.resolve import resolve_agent
    from agents.sb3_agent import SB3Agent

    spec = resolve_agent(text, "ego", "one_shot")
    if spec["kind"] != "model":
        raise ValueError(
            f"{text!r}: table_play plays stable-baselines3 model files, not {spec['kind']}"
        )
    agent = SB3Agent(spec["path"])
    if fallback is not None and agent.safety is not None:
        agent = SB3Agent(spec["path"], fallback=fallback)
    if not agent.discrete:
        raise ValueError(f"{text!r} is a continuous policy; a payoff table holds lattice rows")
    return spec["label"], agent


def main(argv: Sequence[str] | None = None) -> int:
    from baselines.run_folder import write_json

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("table", help="a payoff table (.npz of baselines.lattice_oracle --save)")
    p.add_argument("egos", nargs="+", help="discrete models: alias, path.zip or label=path.zip")
    p.add_argument("--out", default=None, help="write the scores here (.json)")
    p.add_argument("--plot", default=None, help="draw the payoffs' tails here (.png)")
    p.add_argument(
        "--fallback",
        default=None,
        help="play every model with a safety critic with this fallback (agents.fallback: "
        "min_p, pool_equilibrium; default: each model's own)",
    )
    a = p.parse_args(argv)
    try:
        if a.fallback is not None:
            from agents.fallback import check_fallback

            check_fallback(a.fallback)
        with np.load(a.table) as f:
            table = {k: f[k] for k in f.files}
        missing = {"obs", "Q", "collision", "seeds", "reference_Q"} - set(table)
        if missing:
            raise ValueError(f"{a.table} lacks {sorted(missing)}: rebuild it with lattice_oracle")
        scores: dict[str, Any] = {"table": a.table}
        payoffs: dict[str, np.ndarray] = {}
        for text in a.egos:
            label, agent = _load_agent(text, a.fallback)
            check_lattice(label, agent, table)
            rows = table_rows(agent, table)
            scores[label] = row_scores(rows, table)
            payoffs[label] = table["Q"][np.arange(len(rows)), rows]
            print(label, json.dumps(scores[label]), flush=True)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if a.out:
        write_json(Path(a.out), scores)
    if a.plot:
        plot_tails(payoffs, table["reference_Q"], a.plot)
        print(f"wrote {a.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
