"""A one-shot game against a fixed opponent, replayed from a payoff table: fast DQN probes.

Against a deterministic opponent the one-shot discrete env is a contextual bandit whose
payoff ``Q[scene, row]`` is fixed; :mod:`baselines.lattice_oracle` tabulates it.
:class:`TableBandit` serves those scenes' observations and payoffs (under the same
``reward_transform`` as the env), so a learner's settings can be compared at several
times the env's rate, with the regret over each scene's best row measured exactly on
another table. Issue 18 chose the one-shot DQN's reward transform this way
(``configs/baselines/dqn.yml``); the shipped models are trained on the env itself.

::

    python -m baselines.table_bandit runs/oracle/train.npz runs/oracle/tune.npz \\
        --steps 300000 --set '{"policy_kwargs": {"net_arch": [128, 128]}}' --reward-transform log_capped
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np

from gtp_env.envs.rewards import check_reward_transform, transform_reward

DQN_SETTINGS: dict[str, Any] = {
    "learning_rate": 5e-4,
    "buffer_size": 100_000,
    "learning_starts": 500,
    "batch_size": 128,
    "train_freq": 4,
    "gradient_steps": 1,
    "target_update_interval": 1000,
    "exploration_fraction": 0.1,
    "exploration_final_eps": 0.02,
    "gamma": 0.99,
    "policy_kwargs": {"net_arch": [128, 128]},
}
"""The probes' DQN settings (``configs/baselines/dqn.yml``'s one-shot ``gtp`` entry); ``--set``
overrides them."""


class TableBandit(gymnasium.Env):
    """Each episode, one scene of the table: its observation, then one row's payoff.

    Args:
        obs: first observations (N, d), float32.
        q: payoffs (N, K): ``q[i, k]`` is Q of row ``k`` in scene ``i``.
        reward_transform: as the env's (``None``, ``"log1p"``, ``"log_capped"``).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, obs: np.ndarray, q: np.ndarray, reward_transform: str | None = None) -> None:
        obs = np.asarray(obs, np.float32)
        q = np.asarray(q, np.float64)
        if obs.ndim != 2 or q.ndim != 2 or len(obs) != len(q) or len(q) == 0:
            raise ValueError(
                f"TableBandit needs obs (N, d) and q (N, K) with N >= 1, got {obs.shape}, {q.shape}"
            )
        self.obs, self.q = obs, q
        self.transform = check_reward_transform(reward_transform)
        self.observation_space = gymnasium.spaces.Box(-1.0, 1.0, obs.shape[1:], np.float32)
        self.action_space = gymnasium.spaces.Discrete(q.shape[1])
        self._scene = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._scene = int(self.np_random.integers(len(self.q)))
        return self.obs[self._scene], {"scene": self._scene}

    def step(self, action: Any):
        raw = -float(self.q[self._scene, int(action)])
        info = {"scene": self._scene, "raw_reward": raw}
        return self.obs[self._scene], transform_reward(self.transform, raw), True, False, info


def regret(
    rows: np.ndarray, q: np.ndarray, reference_q: np.ndarray | None = None
) -> dict[str, float]:
    """Chosen rows against each scene's best: mean and median regret, collisions, and the
    mean Q against the reference's (ratio, gap) when given."""
    chosen = q[np.arange(len(q)), np.asarray(rows, dtype=int)]
    r = chosen - q.min(axis=1)
    out = {
        "mean_Q": float(chosen.mean()),
        "regret_mean": float(r.mean()),
        "regret_median": float(np.median(r)),
        "collision_sized": int(np.sum(chosen > 50.0)),
    }
    if reference_q is not None:
        out["ratio"] = float(chosen.mean() / np.mean(reference_q))
        out["gap"] = float(chosen.mean() - np.mean(reference_q))
    return out


def probe(
    train: dict[str, np.ndarray],
    judge: dict[str, np.ndarray],
    steps: int,
    settings: dict[str, Any] | None = None,
    reward_transform: str | None = "log_capped",
    seed: int = 0,
    reports: int = 10,
) -> list[dict[str, Any]]:
    """Train an SB3 DQN on ``train``'s table; the regret on ``judge``'s every ``steps/reports``."""
    import torch
    from stable_baselines3 import DQN
    from stable_baselines3.common.vec_env import DummyVecEnv

    torch.set_num_threads(1)
    if steps < reports or reports < 1:
        raise ValueError(f"steps ({steps}) must be >= reports ({reports}) >= 1")
    hp = {**DQN_SETTINGS, **(settings or {})}
    venv = DummyVecEnv([lambda: TableBandit(train["obs"], train["Q"], reward_transform)] * 2)
    venv.seed(seed)
    model = DQN("MlpPolicy", venv, seed=seed, device="cpu", **hp)
    out, t0 = [], time.perf_counter()
    for _ in range(reports):
        model.learn(steps // reports, reset_num_timesteps=False)
        rows = model.predict(judge["obs"], deterministic=True)[0]
        row = {"steps": model.num_timesteps, "wall_s": time.perf_counter() - t0}
        row.update(regret(rows, judge["Q"], judge.get("reference_Q")))
        out.append(row)
    return out


def _load(path: str) -> dict[str, np.ndarray]:
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("train", help="table to train on (.npz of baselines.lattice_oracle)")
    p.add_argument("judge", help="table to measure the regret on")
    p.add_argument("--steps", type=int, default=300_000)
    p.add_argument("--pool", type=int, default=None, help="the first N scenes of train only")
    p.add_argument("--reward-transform", default="log_capped")
    p.add_argument("--set", default="{}", help="DQN settings over DQN_SETTINGS, as JSON")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    try:
        settings = json.loads(a.set)
    except json.JSONDecodeError as e:
        p.error(f"--set {a.set!r} is not JSON: {e}")
    train, judge = _load(a.train), _load(a.judge)
    if train["Q"].shape[1] != judge["Q"].shape[1]:
        p.error(
            f"the tables have {train['Q'].shape[1]} and {judge['Q'].shape[1]} rows: one lattice"
        )
    if a.pool is not None:
        train = {k: v[: a.pool] for k, v in train.items()}
    for row in probe(train, judge, a.steps, settings, a.reward_transform, a.seed):
        print(json.dumps({k: round(v, 5) if isinstance(v, float) else v for k, v in row.items()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
