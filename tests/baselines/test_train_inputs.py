"""``baselines.train.train`` refuses bad input before it makes a run folder, names the bad
value, and leaves no half-made run behind; an interrupted run keeps what it learnt."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from baselines.train import train

REPO = Path(__file__).resolve().parents[2]
TINY = {
    "policy_kwargs": {"net_arch": [8]},
    "n_envs": 1,
    "n_steps": 32,
    "batch_size": 32,
    "n_epochs": 1,
    "eval_freq": 10**6,
    "save_freq": 10**6,
    "n_eval_episodes": 1,
}


def _config(**entry):
    return {"default": {**TINY, **entry}}


def _train(out, algo="ppo", env="oneshot", **kwargs):
    kwargs.setdefault("config", _config())
    kwargs.setdefault("timesteps", 32)
    return train(algo, env, out_dir=out, progress=False, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"timesteps": 0}, r"--timesteps \(n_timesteps\) must be an integer >= 1, got 0"),
        ({"timesteps": -5}, r"--timesteps .* got -5"),
        ({"seed": -1}, r"--seed must be an integer in \[0, 4294967295\], got -1"),
        ({"n_envs": 0}, r"--n-envs \(n_envs\) must be an integer >= 1, got 0"),
        ({"algo": "td3"}, r"unknown algo 'td3'; expected one of \['ppo', 'sac', 'dqn'\]"),
        ({"algo": "dqn"}, r"dqn does not support the continuous actions of .*OneShot-v0"),
        ({"algo": "sac", "env": "discrete"}, r"sac does not support the discrete actions"),
        ({"config": _config(learnin_rate=1e-3)}, r"unknown config key\(s\) \['learnin_rate'\]"),
        ({"config": _config(eval_freq=0)}, r"eval_freq must be an integer >= 1, got 0"),
        ({"config": _config(save_freq=-1)}, r"save_freq must be an integer >= 1, got -1"),
        ({"config": _config(scene_pool=0)}, r"scene_pool must be an integer >= 1, got 0"),
        ({"config": _config(n_envs="two")}, r"n_envs\) must be an integer >= 1, got 'two'"),
        ({"config": _config(env_kwargs=[1, 2])}, r"env_kwargs must be a mapping"),
        ({"config": _config(reward_transform="log1P")}, r"reward_transform .*'log1P'"),
        ({"config": _config(policy=3)}, r"policy must be a policy name"),
        ({"config": _config(learning_rate="lin_x")}, r"learning_rate 'lin_x': expected a number"),
        ({"config": _config(clip_range="lin_-0.2")}, r"clip_range 'lin_-0.2': expected"),
        ({"config": _config(learning_rate="5e-4")}, r"learning_rate '5e-4': expected"),
        ({"opponent": "no_such_agent"}, r"no_such_agent"),
    ],
)
def test_bad_input_is_refused_before_a_run_folder(tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=message):
        _train(tmp_path, **kwargs)
    assert list(tmp_path.iterdir()) == []


def test_missing_files_are_named(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"--config .*nope.yml: no such file"):
        _train(tmp_path, config=tmp_path / "nope.yml")
    with pytest.raises(FileNotFoundError, match=r"--resume .*nope.zip: no such checkpoint"):
        _train(tmp_path, resume=tmp_path / "nope.zip")
    assert list(tmp_path.iterdir()) == []


def test_malformed_config_and_wrong_checkpoint(tmp_path):
    bad = tmp_path / "bad.yml"
    bad.write_text("default: {n_envs: [1,\n")
    with pytest.raises(ValueError, match=r"bad.yml: not a readable YAML file"):
        _train(tmp_path / "out", config=bad)
    sac = REPO / "models" / "sac_oneshot_vs_nominal.zip"
    with pytest.raises(ValueError, match=r"was saved by SAC, not PPO"):
        _train(tmp_path / "out", resume=sac)
    assert not (tmp_path / "out").exists()


def test_out_that_is_a_file(tmp_path):
    out = tmp_path / "file.txt"
    out.write_text("x")
    with pytest.raises(
        ValueError, match=r"output folder \(--out\) '.*file.txt' exists and is not a folder"
    ):
        _train(out)


def test_a_failure_while_setting_up_removes_the_run_folder(tmp_path):
    # checked only once the policy exists, after the run folder was made
    with pytest.raises(ValueError, match="log_std_init_per_dim must have"):
        _train(tmp_path, config=_config(log_std_init_per_dim=[0.0, 0.0]))
    assert list(tmp_path.iterdir()) == []


def test_action_mean_init_sets_the_first_policy_mean(tmp_path):
    from stable_baselines3 import PPO

    mean = [0.0, 0.0, 0.0, 0.0, 0.0, -1.5]  # the wait starts on its no-wait face
    run = _train(tmp_path, config=_config(action_mean_init_per_dim=mean, learning_rate=0.0))
    model = PPO.load(run / "model.zip", device="cpu")
    obs = model.observation_space.sample()
    action, _ = model.predict(obs, deterministic=True)
    assert action[5] == -1.0  # clipped onto the box: tau = 0
    assert model.policy.action_net.bias.detach().numpy() == pytest.approx(mean)
    with pytest.raises(ValueError, match="action_mean_init_per_dim must have"):
        _train(tmp_path / "bad", config=_config(action_mean_init_per_dim=[0.0]))
    with pytest.raises(ValueError, match="action_mean_init_per_dim needs an on-policy"):
        sac = {"policy_kwargs": {"net_arch": [8]}, "n_envs": 1, "eval_freq": 10**6}
        _train(
            tmp_path / "sac",
            algo="sac",
            config={"default": {**sac, "action_mean_init_per_dim": mean}},
        )


def test_a_linear_learning_rate_decays_to_zero_and_is_saved(tmp_path):
    from stable_baselines3 import PPO

    run = _train(tmp_path, config=_config(learning_rate="lin_1.0e-3"), timesteps=64)
    model = PPO.load(run / "model.zip", device="cpu")  # loads without this package's code
    assert model.lr_schedule(1.0) == pytest.approx(1e-3)
    assert model.lr_schedule(0.25) == pytest.approx(2.5e-4)
    # the rate of the last update, made after the last rollout: every step taken
    assert model.policy.optimizer.param_groups[0]["lr"] == 0.0
    assert "lin_1.0e-3" in (run / "config.yml").read_text()  # recorded as written


def test_an_interrupted_run_keeps_its_model_and_summary(tmp_path, monkeypatch):
    import stable_baselines3

    def interrupt(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(stable_baselines3.PPO, "learn", interrupt)
    with pytest.raises(KeyboardInterrupt):
        _train(tmp_path)
    (run,) = tmp_path.iterdir()
    assert (run / "model.zip").is_file()
    assert json.loads((run / "summary.json").read_text())["interrupted"] is True


def test_a_discrete_model_can_be_the_opponent(tmp_path):
    dqn = REPO / "models" / "dqn_oneshot_vs_nominal.zip"
    run = _train(tmp_path, opponent=str(dqn))
    assert json.loads((run / "summary.json").read_text())["num_timesteps"] >= 32
