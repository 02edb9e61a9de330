"""The RLlib trainer's inputs (``RLlibArgs.resolve``, ``--backend``) and its environment
adapter, checked without a Ray session: bad input is refused with a message naming it."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("ray.rllib")

from baselines.rllib_args import RLlibArgs  # noqa: E402
from baselines.rllib_env import LeftTurnMultiAgentEnv, map_by_role, map_shared  # noqa: E402
from gtp_udrive.cli import train_backend  # noqa: E402


def test_defaults_from_the_config(tmp_path) -> None:
    args = RLlibArgs.resolve("receding", out_dir=tmp_path)
    assert args.env_id == "gtp_env/UnprotectedLeftTurn-v0" and args.mode == "receding"
    assert args.policies == "independent" and args.module_ids == ("ego", "opponent")
    # the receding independent entry (out of the wait) over the env entry over default
    assert args.timesteps == 500_000 and args.num_env_runners is None
    assert args.reward_transform == "log_capped" and args.action_mean_init_per_dim[5] == -1.5
    shared = RLlibArgs.resolve("receding", "shared", out_dir=tmp_path)  # the same entry
    assert shared.timesteps == 500_000 and shared.reward_transform == "log_capped"
    assert args.training["train_batch_size_per_learner"] == 1024  # the env entry over default
    assert args.training["lr"] == 5.0e-4  # from default
    assert args.env_config()["role_indicator"] is False
    assert args.run_name == "rllib_ppo_receding_independent_seed0"
    shared = RLlibArgs.resolve("oneshot", "shared", 128, 4, tmp_path, num_env_runners=0)
    assert shared.module_ids == ("shared",) and shared.env_config()["role_indicator"]
    assert "--policies shared --timesteps 128 --seed 4" in shared.reproduce()
    assert "--num-env-runners 0" in shared.reproduce()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"policies": "mixed"}, r"--policies \(policies\) must be one of"),
        ({"timesteps": 0}, r"--timesteps \(n_timesteps\) must be an integer >= 1, got 0"),
        ({"seed": -1}, r"--seed must be an integer in \[0, 2147483647\], got -1"),
        ({"num_env_runners": -2}, r"--num-env-runners \(num_env_runners\) must be an integer >= 0"),
        ({"num_envs_per_env_runner": 0}, r"--envs-per-runner"),
        ({"ray_address": ""}, "--ray-address must be host:port"),
        ({"env_id": "highway"}, "unknown environment 'highway'"),
        ({"config": {"default": {"lr_typo": 1.0}}}, r"unknown config key\(s\) \['lr_typo'\]"),
        (
            {"config": {"default": {"model": {"layers": 2}}}},
            r"model: unknown key\(s\) \['layers'\]",
        ),
        (
            {"config": {"default": {"log_std_init_per_dim": [0, 0]}}},
            "log_std_init_per_dim needs continuous actions and model.free_log_std",
        ),
        (
            {"config": {"default": {"model": {"free_log_std": True}, "log_std_init_per_dim": [0]}}},
            "log_std_init_per_dim must be 6 numbers",
        ),
        ({"config": {"default": {"reward_transform": "sqrt"}}}, "reward_transform must be"),
        ({"config": {"default": {"env_kwargs": {"time": {"dt": -1}}}}}, r"scenario\.time\.dt"),
    ],
)
def test_bad_input_is_refused(kwargs, message, tmp_path) -> None:
    kwargs = {"env_id": "oneshot", "out_dir": tmp_path, **kwargs}
    with pytest.raises(ValueError, match=message):
        RLlibArgs.resolve(**kwargs)


def test_missing_files_are_refused(tmp_path) -> None:
    with pytest.raises(FileNotFoundError, match="--config .*: no such file"):
        RLlibArgs.resolve("oneshot", config=tmp_path / "none.yml", out_dir=tmp_path)
    with pytest.raises(FileNotFoundError, match="not an RLlib Algorithm checkpoint folder"):
        RLlibArgs.resolve("oneshot", resume=tmp_path, out_dir=tmp_path)
    (tmp_path / "file").write_text("")
    with pytest.raises(ValueError, match="exists and is not a folder"):
        RLlibArgs.resolve("oneshot", out_dir=tmp_path / "file")


def test_train_backend_flag() -> None:
    """``gtp-udrive train --backend``: the SB3 trainer without the flag, RLlib's with it."""
    assert train_backend(["--algo", "ppo"]) == ("baselines.train", ["--algo", "ppo"])
    assert train_backend(["--backend", "sb3", "--algo", "sac"]) == (
        "baselines.train",
        ["--algo", "sac"],
    )
    assert train_backend(["--env", "receding", "--backend=rllib"]) == (
        "baselines.rllib_train",
        ["--backend", "rllib", "--env", "receding"],
    )
    with pytest.raises(ValueError, match=r"--backend must be one of \['sb3', 'rllib'\], got 'tf'"):
        train_backend(["--backend", "tf"])
    with pytest.raises(ValueError, match="--backend needs a value"):
        train_backend(["--backend"])


def test_cli_reports_bad_backend(capsys) -> None:
    from gtp_udrive.cli import main

    assert main(["train", "--backend", "jax"]) == 2
    assert "gtp-udrive train: error: --backend must be one of" in capsys.readouterr().err


@pytest.mark.parametrize("role_indicator", [False, True])
def test_adapter_passes_rllibs_checker(role_indicator: bool) -> None:
    """RLlib's own multi-agent env check; the log reward, the raw one in infos, the role."""
    from ray.rllib.utils.pre_checks.env import check_multiagent_environments

    import gtp_env

    env = LeftTurnMultiAgentEnv(
        {"mode": "one_shot", "reward_transform": "log1p", "role_indicator": role_indicator}
    )
    check_multiagent_environments(env)
    steps = env.env_steps  # (the checker steps it too)
    obs, infos = env.reset(seed=3)
    assert [infos[a]["role"] for a in ("ego", "opponent")] == [0, 1]  # numeric infos
    for agent, o in obs.items():
        assert env.observation_spaces[agent].contains(o)
        assert o.shape == ((18,) if role_indicator else (16,))
    if role_indicator:
        np.testing.assert_array_equal(obs["ego"][-2:], [1, 0])
        np.testing.assert_array_equal(obs["opponent"][-2:], [0, 1])
    actions = {a: env.action_spaces[a].sample() for a in obs}
    _, rewards, terminated, truncated, infos = env.step(actions)
    assert terminated["__all__"] and not truncated["__all__"]
    raw = gtp_env.parallel_env(mode="one_shot")
    raw.reset(seed=3)
    _, raw_rewards, *_ = raw.step(actions)
    for a in obs:
        assert infos[a]["raw_reward"] == raw_rewards[a] and infos[a]["outcome"] > 0
        assert rewards[a] == pytest.approx(-np.log1p(-raw_rewards[a]))
    assert env.env_steps == steps + 1 and env.env_time > 0


def test_adapter_refuses_unknown_keys() -> None:
    with pytest.raises(ValueError, match=r"env_config: unknown keys \['horizon'\]"):
        LeftTurnMultiAgentEnv({"horizon": 3})


def test_default_env_runners() -> None:
    """The free cores run env runners when two or more are free; else the driver samples."""
    from baselines.rllib_train import default_env_runners

    assert [default_env_runners(c) for c in (1, 2, 3, 8)] == [0, 0, 2, 7]
    assert RLlibArgs.resolve("oneshot").num_env_runners is None  # (the rule decides)


def test_policy_mappings() -> None:
    assert [map_by_role(a) for a in ("ego", "opponent")] == ["ego", "opponent"]
    assert {map_shared(a, None) for a in ("ego", "opponent")} == {"shared"}


def test_tournament_refuses_a_bad_checkpoint(tmp_path) -> None:
    """A missing or non-checkpoint folder fails before anything is played, naming the agent."""
    from baselines.tournament import run_tournament

    (tmp_path / "not_a_run").mkdir()
    kwargs = {"episodes": 1, "seeds": 1, "workers": 1, "progress": False}
    with pytest.raises(FileNotFoundError, match="ego agent 'gone': .*expected an RLlib checkpoint"):
        run_tournament(
            [f"rllib:{tmp_path / 'gone'}"], ["nominal"], out_dir=tmp_path / "a", **kwargs
        )
    with pytest.raises(
        ValueError, match="opponent agent 'not_a_run' cannot be built: .*not an RLlib"
    ):
        run_tournament(["nominal"], [str(tmp_path / "not_a_run")], out_dir=tmp_path / "b", **kwargs)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
