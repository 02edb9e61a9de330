"""Smoke tests of the training script, run as a subprocess (cleanrl / rl-zoo style).

Each algorithm trains for a few hundred steps with a tiny config and the run
folder must hold every promised file; a run resumed from a checkpoint
continues the step count.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]

TINY = {
    "default": {
        "policy_kwargs": {"net_arch": [16, 16]},
        "n_envs": 2,
        "vec_env": "flat",
        "reward_transform": "log1p",
        "eval_freq": 100,
        "n_eval_episodes": 2,
        "save_freq": 100,
    }
}
ALGO_TINY = {
    "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 1},
    "sac": {"learning_starts": 50, "batch_size": 32, "buffer_size": 1000},
    "dqn": {
        "learning_starts": 50,
        "batch_size": 32,
        "buffer_size": 1000,
        "target_update_interval": 50,
    },
}

RUN_FILES = [
    "model.zip",
    "best_model.zip",
    "config.yml",
    "args.yml",
    "command.txt",
    "evaluations.npz",
    "evaluations.png",
    "summary.json",
]


def _config(tmp_path: Path, algo: str, **extra) -> Path:
    cfg = {"default": {**TINY["default"], **ALGO_TINY[algo], **extra}}
    path = tmp_path / f"{algo}_tiny.yml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def _run(tmp_path: Path, options: str, config: Path, *extra: str) -> subprocess.CompletedProcess:
    """``gtp-udrive train OPTIONS --config CONFIG EXTRA`` into ``tmp_path/runs``."""
    cmd = [sys.executable, "-m", "gtp_udrive", "train", *options.split(), "--config", str(config)]
    cmd += ["--out", str(tmp_path / "runs"), "--no-progress", *extra]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, timeout=300)


def _train(tmp_path: Path, options: str, config: Path, *extra: str) -> Path:
    """:func:`_run`, which must succeed; the run folder it printed."""
    res = _run(tmp_path, options, config, *extra)
    assert res.returncode == 0, res.stdout + res.stderr
    return Path(res.stdout.strip().splitlines()[-1].split()[0])


def _check_run(run: Path, algo: str, steps: int) -> dict:
    for name in RUN_FILES:
        assert (run / name).is_file(), (
            f"{name} missing from {sorted(p.name for p in run.iterdir())}"
        )
    assert list((run / "tb").rglob("events.out.tfevents.*")), "no TensorBoard log"
    assert list((run / "checkpoints").glob("rl_model_*_steps.zip")), "no checkpoint"
    assert list((run / "monitor").glob("*.monitor.csv"))
    evals = np.load(run / "evaluations.npz")
    assert evals["results"].shape[1] == 2
    # the cleared flag of each evaluation episode (baselines.wrappers.ClearedSuccess)
    assert evals["successes"].shape == evals["results"].shape
    summary = json.loads((run / "summary.json").read_text())
    assert summary["num_timesteps"] >= steps
    assert 0.0 < summary["env_time_share"] <= 1.0
    args = yaml.safe_load((run / "args.yml").read_text())
    assert args["algo"] == algo and "gtp-udrive train" in args["reproduce"]
    command = (run / "command.txt").read_text()  # the command line that ran
    assert "gtp_udrive" in command and " train --algo " in command
    return summary


@pytest.mark.parametrize(
    "algo,env",
    [("ppo", "oneshot"), ("sac", "receding"), ("dqn", "oneshot_discrete")],
)
def test_train_writes_a_complete_run_folder(tmp_path, algo, env):
    cfg = _config(tmp_path, algo)
    run = _train(tmp_path, f"--algo {algo} --env {env} --timesteps 200", cfg)
    _check_run(run, algo, 200)
    config = yaml.safe_load((run / "config.yml").read_text())
    (entry,) = config.values()
    assert entry["n_timesteps"] == 200 and entry["n_envs"] == 2


def test_selfplay_trains_one_shared_policy(tmp_path):
    cfg = _config(tmp_path, "ppo")
    run = _train(tmp_path, "--algo ppo --env oneshot --opponent self --timesteps 256", cfg)
    _check_run(run, "ppo", 256)
    assert run.name.startswith("ppo_oneshot_vs_self")
    from agents.sb3_agent import SB3Agent

    agent = SB3Agent(run / "model.zip")
    assert agent.role_indicator and agent.observation_space.shape == (18,)


def test_gtp_opponent_one_shot_is_solved_once_per_scene(tmp_path):
    """scene_pool: the GTP decisions of the pool (and eval) scenes are pre-solved and reused."""
    cfg = _config(tmp_path, "ppo", scene_pool=3, n_envs=1)
    run = _train(tmp_path, "--algo ppo --env oneshot --opponent gtp --timesteps 64", cfg)
    table = json.loads((run / "opponent_cache.json").read_text())
    assert len(table) == 3 + 2  # pool scenes + eval scenes
    assert all(len(a) == 6 for a in table.values())


def test_resume_continues_the_step_count(tmp_path):
    cfg = _config(tmp_path, "sac")
    first = _train(tmp_path, "--algo sac --env oneshot --timesteps 200", cfg)
    ckpt = first / "checkpoints" / "rl_model_200_steps.zip"
    assert (
        ckpt.is_file()
        and (first / "checkpoints" / "rl_model_replay_buffer_200_steps.pkl").is_file()
    )
    second = _train(
        tmp_path, "--algo sac --env oneshot --timesteps 400", cfg, "--resume", str(ckpt)
    )
    assert second != first
    summary = _check_run(second, "sac", 400)
    assert summary["start_timesteps"] == 200 and summary["num_timesteps"] == 400
    assert summary["resumed_from"] == str(ckpt)
    # the resumed run's TensorBoard log starts at the checkpoint's step count
    from stable_baselines3 import SAC

    assert SAC.load(second / "model.zip").num_timesteps == 400


def test_resume_refuses_nothing_left_to_train(tmp_path):
    cfg = _config(tmp_path, "ppo")
    first = _train(tmp_path, "--algo ppo --env oneshot --timesteps 128", cfg)
    ckpt = sorted((first / "checkpoints").glob("*.zip"))[-1]
    res = _run(tmp_path, "--algo ppo --env oneshot --timesteps 64", cfg, "--resume", str(ckpt))
    assert res.returncode == 2 and "error:" in res.stderr and "nothing left to train" in res.stderr


def test_hyperparams_are_keyed_by_env_id_with_a_default():
    from baselines.hyperparams import load_hyperparams

    for algo in ("ppo", "sac", "dqn"):
        data = yaml.safe_load((REPO / "configs" / "baselines" / f"{algo}.yml").read_text())
        assert "default" in data
        assert all(k == "default" or k.startswith("gtp_env/") for k in data)
    hp = load_hyperparams("ppo", "gtp_env/UnprotectedLeftTurnOneShot-v0", "gtp")
    assert hp["scene_pool"] > 0 and hp["policy"] == "MlpPolicy"
    hp = load_hyperparams("ppo", "gtp_env/UnprotectedLeftTurn-v0", "gtp")
    assert hp["opponent_kwargs"]["budget_ms"] > 0
    with pytest.raises(ValueError, match="no entry"):
        load_hyperparams("ppo", "gtp_env/UnprotectedLeftTurn-v0", config={"other": {}})
