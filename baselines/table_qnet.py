"""A DQN's Q-network fitted offline on payoff tables: every row's reward, seen at once.

A one-shot episode against a deterministic opponent is a contextual bandit: the scene's
first observation, one lattice row, one reward. DQN learns it from the one row it played
per episode. A payoff table of :mod:`baselines.lattice_oracle` (``--save``) holds the
env's outcome of *every* row of each scene, so the same Q-network can be fitted by plain
regression on all of them (full-information feedback; no TD update is needed, the
episode has one step). Issue 18, the one-shot learner's fifth stage (``qnet_gtp``,
docs/rl.md): on the same 53,262 scenes its safety critic learns from, a net fitted so picks
safe rows whose mean Q is 1.06x GTP-UDrive's where the DQN trained by SB3 picks 1.08x.

::

    python -m baselines.table_qnet --tables t26.npz t27.npz m28.npz \\
        --like models/dqn_oneshot_vs_gtp_capped/seeds/seed0.zip --seed 0 --out runs/q/seed0.zip
    python -m baselines.table_critic fit --tables t26.npz t27.npz m28.npz --threshold 0.005 \\
        --penalty 100 --models runs/q/seed0.zip --out runs/q/shielded

- **Target**: each row's reward under the DQN's own ``log_capped`` transform,
  ``-log(1 + min(Q, 5) / 0.01)`` (:func:`gtp_env.envs.rewards.log_capped_payoff`), so the
  fitted net's values are on the DQN's scale.
- **Loss**: squared error, each *unsafe* row (Q > :data:`agents.safety.UNSAFE_Q` or a
  collision) weighted 0.1 against a safe row's 1. At full weight their large targets take
  the net's capacity from the differences of a few percent between safe rows that decide
  the pick (1.08x GTP-UDrive's mean Q on the validation tables, the DQN's figure); at 0 the
  net knows nothing of them and ranks a row the critic wrongly lets through as a good one
  (a collision in 10,000 scenes of base seed 34 for every seed); 0.1 keeps both (1.06x).
- **Net**: an MLP on the observation standardized by the tables' mean and spread, the
  standardization folded into its first layer when it is written as a DQN
  (:func:`write_dqn`), so every player of SB3 models (``agents.SB3Agent``, the tournament,
  :mod:`baselines.table_play`) plays it unchanged.
- Deterministic for a given ``seed`` (one torch thread).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.safety import unsafe_rows

HIDDEN = (256, 256, 256)
"""Hidden layers of the fitted net (the DQN's 128 x 128, fitted on the safe rows alone,
picked rows at 1.08x GTP-UDrive's mean Q on the validation tables, this one at 1.05x)."""
EPOCHS = 150
"""Passes over the tables (the validation picks still improved from 100 to 150)."""
LEARNING_RATE = 1e-3
"""Adam's step, annealed to 0 over the epochs (cosine)."""
BATCH = 256
"""Scenes per gradient step."""
UNSAFE_WEIGHT = 0.1
"""Weight of an unsafe row's squared error against a safe row's 1 (module docstring)."""


def row_targets(q: np.ndarray, collision: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each row's ``log_capped`` reward (N, K) and the mask of its safe rows (N, K)."""
    from gtp_env.envs.rewards import LOG_CAPPED_CAP, LOG_CAPPED_FLOOR

    q = np.asarray(q, np.float64)
    reward = -np.log1p(np.minimum(q, LOG_CAPPED_CAP) / LOG_CAPPED_FLOOR)
    return reward.astype(np.float32), ~unsafe_rows(q, collision)


def fit_qnet(
    obs: np.ndarray,
    q: np.ndarray,
    collision: np.ndarray,
    *,
    hidden: Sequence[int] = HIDDEN,
    epochs: int = EPOCHS,
    lr: float = LEARNING_RATE,
    unsafe_weight: float = UNSAFE_WEIGHT,
    seed: int = 0,
    progress: bool = False,
) -> tuple[Any, np.ndarray, np.ndarray]:
    """A torch MLP ``standardized obs (N, d) -> reward of each row (N, K)``, fitted on every
    row (an unsafe one at ``unsafe_weight``), with the mean and spread (d,) it
    standardizes by (:func:`baselines.safety_critic.train_mlp`)."""
    import torch

    from baselines.safety_critic import train_mlp

    obs = np.asarray(obs, np.float32)
    if obs.ndim != 2 or np.shape(q) != np.shape(collision) or len(q) != len(obs):
        raise ValueError(
            f"obs (N, d), Q and collision (N, K) expected, got {obs.shape}, "
            f"{np.shape(q)}, {np.shape(collision)}"
        )
    if epochs < 1:
        raise ValueError(f"epochs must be >= 1, got {epochs!r}")
    if not (np.isfinite(unsafe_weight) and unsafe_weight >= 0.0):
        raise ValueError(f"unsafe_weight must be a number >= 0, got {unsafe_weight!r}")
    if not hidden or any(int(h) < 1 for h in hidden):
        raise ValueError(f"hidden must be layer widths >= 1, got {list(hidden)!r}")
    target, safe = row_targets(q, collision)
    if not safe.any():
        raise ValueError("the tables have no safe row to fit")
    mean, spread = obs.mean(axis=0), obs.std(axis=0) + 1e-6
    y = torch.from_numpy(target)
    w = torch.from_numpy(np.where(safe, 1.0, unsafe_weight).astype(np.float32))

    def loss(out: Any, b: Any) -> Any:
        return (((out - y[b]) ** 2) * w[b]).sum() / w[b].sum().clamp(min=1.0)

    net = train_mlp(
        (obs - mean) / spread,
        [obs.shape[1], *hidden, target.shape[1]],
        loss,
        epochs=epochs,
        lr=lr,
        seed=seed,
        batch=BATCH,
        progress=progress,
    )
    return net, mean, spread


def fold_standardization(net: Any, mean: np.ndarray, spread: np.ndarray) -> Any:
    """``net((x - mean) / spread)`` as one MLP of raw ``x``: the first layer rescaled."""
    import copy

    import torch

    folded = copy.deepcopy(net)
    first = folded[0]
    with torch.no_grad():
        w = first.weight / torch.as_tensor(spread, dtype=first.weight.dtype)
        first.bias -= w @ torch.as_tensor(mean, dtype=w.dtype)
        first.weight.copy_(w)
    return folded


def _refuse_shielded(model: Any, like: str | Path) -> None:
    if getattr(model, "safety_critic", None) is not None:
        raise ValueError(f"{like} carries a safety critic: give the DQN without it")


def write_dqn(like: str | Path, net: Any, hidden: Sequence[int], out: str | Path) -> Path:
    """The DQN of ``like`` (its spaces, lattice and settings) with its Q-network (and
    target) replaced by ``net`` (a :func:`baselines.safety_critic.mlp` of raw
    observations), saved atomically."""
    from stable_baselines3 import DQN

    from gtp_env.io import atomic_path

    out = Path(out)
    if out.suffix != ".zip":
        raise ValueError(f"the model's path must end in .zip, got {out}")
    model = DQN.load(like, device="cpu")
    _refuse_shielded(model, like)
    n_in, n_out = model.observation_space.shape[0], model.action_space.n
    if net[0].in_features != n_in or net[-1].out_features != n_out:
        raise ValueError(
            f"the net maps {net[0].in_features} -> {net[-1].out_features}, the model "
            f"{like} observes {n_in} and has {n_out} actions"
        )
    model.policy_kwargs = {**model.policy_kwargs, "net_arch": list(map(int, hidden))}
    model._setup_model()  # the policy with the net's layers (and an empty buffer)
    model.num_timesteps, model._n_updates = 0, 0  # fitted offline: no DQN step of its own
    for q in (model.q_net, model.q_net_target):
        q.q_net.load_state_dict(net.state_dict())
    with atomic_path(out) as tmp:
        model.save(tmp, exclude=["replay_buffer"])
    return out


def main(argv: Sequence[str] | None = None) -> int:
    from baselines.run_folder import write_json
    from baselines.table_critic import load_dqn, load_tables

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tables", nargs="+", required=True, help="payoff tables (.npz)")
    p.add_argument("--like", required=True, help="a DQN of the tables' lattice (.zip)")
    p.add_argument("--seed", type=int, default=0, help="torch seed of the fit")
    p.add_argument("--hidden", default=",".join(map(str, HIDDEN)), help="layer widths")
    p.add_argument("--epochs", type=int, default=EPOCHS)
    p.add_argument("--lr", type=float, default=LEARNING_RATE)
    p.add_argument(
        "--unsafe-weight", type=float, default=UNSAFE_WEIGHT, help="an unsafe row's loss weight"
    )
    p.add_argument("--out", required=True, help="the fitted DQN (.zip); a .json beside it")
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    try:
        try:
            hidden = [int(h) for h in a.hidden.split(",")]
        except ValueError:
            p.error(f"--hidden {a.hidden!r}: expected comma-separated layer widths")
        tables = load_tables(a.tables)
        _refuse_shielded(load_dqn(a.like, tables[0]).model, a.like)  # before the fit
        obs = np.concatenate([t["obs"] for t in tables])
        q = np.concatenate([t["Q"] for t in tables])
        collision = np.concatenate([t["collision"] for t in tables])
        t0 = time.perf_counter()
        net, mean, spread = fit_qnet(
            obs,
            q,
            collision,
            hidden=hidden,
            epochs=a.epochs,
            lr=a.lr,
            unsafe_weight=a.unsafe_weight,
            seed=a.seed,
            progress=not a.no_progress,
        )
        fit_s = time.perf_counter() - t0
        out = write_dqn(a.like, fold_standardization(net, mean, spread), hidden, a.out)
        write_json(
            out.with_suffix(".json"),
            {
                "model": str(out),
                "like": str(a.like),
                "tables": list(a.tables),
                "scenes": len(obs),
                "hidden": hidden,
                "epochs": a.epochs,
                "lr": a.lr,
                "unsafe_weight": a.unsafe_weight,
                "seed": a.seed,
                "fit_s": round(fit_s, 1),
            },
        )
        print(f"fitted on {len(obs)} scenes in {fit_s:.0f} s: wrote {out}")
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
