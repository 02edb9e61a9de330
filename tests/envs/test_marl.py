"""The multi-agent RL libraries take the PettingZoo env as it is (issue 17).

- TorchRL's ``PettingZooWrapper``: ``check_env_specs`` and a 100-step rollout in both
  modes, with and without ``return_state=True``, on ``infos="numeric"`` (the infos a
  tensor library stacks: fixed keys, shapes and numeric dtypes from ``reset`` on);
- SuperSuit + stable-baselines3 PPO with one policy shared by both agents: one rollout and
  its update, seeded around SuperSuit's missing ``seed`` (``PPO(seed=...)`` and
  ``venv.reset(seed=...)`` both call ``ConcatVecEnv.seed``, which does not exist).

The RLlib route has its own tests (``tests/baselines/test_rllib_train.py``).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import supersuit as ss
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.utils import set_random_seed
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import check_env_specs

import gtp_env
from gtp_env.envs.infos import OUTCOMES, PAYOFF_TERMS
from gtp_env.envs.state import STATE_DIM

MODES = ("one_shot", "receding")
LOG_REWARD_MIN = -float(np.log1p(1.0e4)) - 1.0
"""Below every log1p reward: the largest payoff is about 1e4 (an infeasible path)."""


def _torchrl_env(mode: str, return_state: bool) -> PettingZooWrapper:
    with warnings.catch_warnings():  # "PettingZoo in TorchRL is tested using version 1.24.3"
        warnings.filterwarnings("ignore", message="PettingZoo in TorchRL is tested")
        return PettingZooWrapper(
            gtp_env.parallel_env(mode=mode, infos="numeric", reward_transform="log1p"),
            return_state=return_state,
            seed=0,
        )


@pytest.mark.parametrize("return_state", [False, True], ids=["obs", "state"])
@pytest.mark.parametrize("mode", MODES)
def test_torchrl_wrapper_checks_its_specs_and_rolls_out(mode, return_state):
    torch.manual_seed(0)
    env = _torchrl_env(mode, return_state)
    check_env_specs(env, seed=0)
    td = env.rollout(100, break_when_any_done=False)
    assert td.batch_size == torch.Size([100])
    assert env.group_map == {"ego": ["ego"], "opponent": ["opponent"]}
    for agent in ("ego", "opponent"):
        obs = td["next", agent, "observation"]
        assert obs.shape == (100, 1, 16) and obs.dtype == torch.float32
        reward = td["next", agent, "reward"]
        assert torch.isfinite(reward).all() and (reward <= 0).all()
        assert (reward >= LOG_REWARD_MIN).all()  # the env's log1p transform
        info = td["next", agent, "info"]
        assert info["payoff"].shape == (100, 1, len(PAYOFF_TERMS))
        assert info["strategy"].shape == (100, 1, 6)
        done = td["next", agent, "done"].reshape(100)
        outcome = info["outcome"].reshape(100).long()
        # an outcome exactly when the episode ended; its code names it (OUTCOMES)
        assert done.any() and ((outcome > 0) == done).all()
        assert set(outcome[done].tolist()) <= set(range(1, len(OUTCOMES)))
        assert (info["has_payoff"].reshape(100)[done] == 1).all()
        q = info["payoff"][..., PAYOFF_TERMS.index("Q")].reshape(100)
        raw = info["raw_reward"].reshape(100)
        torch.testing.assert_close(raw[done], -q[done])  # the terminal reward is -Q
        if mode == "one_shot":
            assert done.all()
    if return_state:
        state = td["next", "state"]
        assert state.shape == (100, STATE_DIM) and state.dtype == torch.float32
        space = env._env.state_space
        assert all(space.contains(s.numpy()) for s in state)
        # the clock entry: 0 at every reset, growing within a receding episode
        assert (td["state"][0, -1] == 0.0).item()
    else:
        assert "state" not in td.keys()


def test_torchrl_rollouts_are_seeded():
    a = _torchrl_env("receding", True)
    b = _torchrl_env("receding", True)
    torch.manual_seed(1)
    ta = a.rollout(30, break_when_any_done=False)
    torch.manual_seed(1)
    tb = b.rollout(30, break_when_any_done=False)
    assert (ta == tb).all()


def _supersuit_ppo(mode: str) -> tuple[PPO, object]:
    """SuperSuit's parameter-sharing route: both agents are rows of one SB3 VecEnv, one
    PPO policy acts for both; one rollout of 32 steps x 4 rows and its update."""
    env = gtp_env.parallel_env(mode=mode, reward_transform="log1p")
    venv = ss.pettingzoo_env_to_vec_env_v1(env)
    venv = ss.concat_vec_envs_v1(venv, 2, num_cpus=0, base_class="stable_baselines3")
    set_random_seed(0)  # not PPO(seed=0): it calls the missing ConcatVecEnv.seed
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, device="cpu")
    venv.venv.reset(seed=0)  # the ConcatVecEnv: seeds its envs 0 and 1
    model.learn(128)
    return model, venv


@pytest.mark.parametrize("mode", MODES)
def test_supersuit_sb3_parameter_sharing_rollout(mode):
    model, venv = _supersuit_ppo(mode)
    assert venv.num_envs == 4 and model.num_timesteps == 128  # 2 envs x 2 agents
    rewards = model.rollout_buffer.rewards
    assert rewards.shape == (32, 4) and (rewards <= 0).all() and (rewards >= LOG_REWARD_MIN).all()
    if mode == "one_shot":  # every step ends an episode: every reward is -log(1 + Q) < 0
        assert (rewards < 0).all()
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert obs.shape == (4, 16) and action.shape == (4, 6)
    # seeded as above, a second run learns the same policy
    again, _ = _supersuit_ppo(mode)
    for p, q in zip(model.policy.parameters(), again.policy.parameters(), strict=True):
        assert torch.equal(p, q)
