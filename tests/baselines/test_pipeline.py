"""The pipelined one-shot training: the transitions and the model of FlatVecEnv + PPO, bit for bit."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO

from baselines.envs import FlatVecEnvFactory
from baselines.hyperparams import load_hyperparams
from baselines.pipeline import PipelinedVecEnv, pipelined_env
from baselines.train import train

ONE_SHOT = "gtp_env/UnprotectedLeftTurnOneShot-v0"


def _factory(tmp_path, name, prepared, pool=None, env_id=ONE_SHOT):
    return FlatVecEnvFactory(
        env_id=env_id,
        opponent={"name": "nominal"},
        env_kwargs={},
        cache=None,
        scene_seeds=pool,
        reward_transform="log1p",
        monitor_files=[str(tmp_path / name / str(i)) for i in range(2)],
        prepared=prepared,
    )


@pytest.mark.parametrize("pool", [None, [3, 11, 42]])
def test_the_same_transitions_as_flat_sent_ahead_or_step_by_step(tmp_path, pool, same_vec_step):
    flat = _factory(tmp_path, "flat", False, pool)()
    pipe = PipelinedVecEnv([_factory(tmp_path, "pipe", True, pool)], depth=4)
    try:
        for v in (flat, pipe):
            v.seed(5)
        np.testing.assert_array_equal(flat.reset(), pipe.reset())
        actions = np.random.default_rng(0).uniform(-1, 1, (40, 2, 6)).astype(np.float32)
        # ahead: ten steps sent, each acting on the observations sent ahead, then read back
        for chunk in (actions[:10], actions[10:20]):
            ahead = []
            for a in chunk:
                pipe.step_async(a)
                ahead.append(pipe.next_observations())
            for a, obs in zip(chunk, ahead, strict=True):
                want = flat.step(a)
                got = pipe.step_wait()
                np.testing.assert_array_equal(obs, want[0])
                same_vec_step(want, got)
        for a in actions[20:]:  # the plain VecEnv API: a round trip per step
            same_vec_step(flat.step(a), pipe.step(a))
        # a seeded reset restarts both alike; an unseeded one takes the next episode
        for seed in (9, None):
            for v in (flat, pipe):
                v.seed(seed) if seed is not None else None
            np.testing.assert_array_equal(flat.reset(), pipe.reset())
            same_vec_step(flat.step(actions[0]), pipe.step(actions[0]))
        assert pipe.get_attr("render_mode") == [None, None]
        assert len(pipe.env_method("lattice", "ego", indices=[1])[0]) == 36
    finally:
        pipe.close()
        flat.close()
    pipe.close()  # twice is fine


def test_a_worker_failure_is_raised_in_the_learner_with_its_traceback(tmp_path):
    pipe = PipelinedVecEnv([_factory(tmp_path, "pipe", True)])
    try:
        pipe.reset()
        with pytest.raises(
            RuntimeError, match=r"the worker failed:(.|\n)*ValueError: action of 'ego'"
        ):
            pipe.step(np.full((2, 6), np.nan, dtype=np.float32))
    finally:
        pipe.close()
    with pytest.raises(RuntimeError, match="the worker failed(.|\n)*preparers need one-shot envs"):
        PipelinedVecEnv([_factory(tmp_path, "rec", True, env_id="gtp_env/UnprotectedLeftTurn-v0")])


def test_pipelined_ppo_learns_the_model_flat_ppo_learns(tmp_path):
    params = {}
    for vec in ("flat", "pipelined"):
        hp = load_hyperparams("ppo", ONE_SHOT)
        hp.update(vec_env=vec, eval_freq=256, n_eval_episodes=3, save_freq=256)
        run = train(
            "ppo",
            ONE_SHOT,
            "nominal",
            512,
            0,
            tmp_path / vec,
            config={"default": hp},
            progress=False,
        )
        summary = json.loads((run / "summary.json").read_text())
        assert summary["vec_env"] == vec and summary["num_timesteps"] == 512
        params[vec] = PPO.load(run / "model.zip").policy.state_dict()
        evaluations = np.load(run / "evaluations.npz")
        params[vec + " evaluations"] = evaluations["results"]
        assert len(list((run / "checkpoints").glob("rl_model_*_steps.zip"))) == 2
    assert params["flat"].keys() == params["pipelined"].keys()
    for k in params["flat"]:
        assert torch.equal(params["flat"][k], params["pipelined"][k]), k
    np.testing.assert_array_equal(params["flat evaluations"], params["pipelined evaluations"])


def test_pipelined_is_refused_where_episodes_go_on(tmp_path):
    with pytest.raises(ValueError, match="'pipelined' is for PPO on one-shot envs"):
        train("ppo", "receding", "nominal", 256, 0, tmp_path, vec_env="pipelined", progress=False)
    with pytest.raises(ValueError, match="'pipelined' is for PPO on one-shot envs"):
        train("sac", "oneshot", "nominal", 256, 0, tmp_path, vec_env="pipelined", progress=False)
    assert not any(tmp_path.iterdir())


def test_one_core_trains_flat(tmp_path, monkeypatch):
    monkeypatch.setattr("os.cpu_count", lambda: 1)
    run = train("ppo", ONE_SHOT, "nominal", 128, 0, tmp_path, vec_env="pipelined", progress=False)
    assert json.loads((run / "summary.json").read_text())["vec_env"] == "flat"


def test_pipelining_needs_every_wrapper_between_to_pass_the_observations_on(tmp_path):
    from stable_baselines3.common.vec_env import VecNormalize

    from baselines.wrappers import VecEnvTimer

    pipe = PipelinedVecEnv([_factory(tmp_path, "pipe", True)])
    try:
        assert pipelined_env(VecEnvTimer(pipe)) is pipe
        # VecNormalize would not normalize next_observations(): PipelinedPPO steps it plainly
        assert pipelined_env(VecNormalize(VecEnvTimer(pipe))) is None
    finally:
        pipe.close()
