"""RLlib multi-agent PPO (``gtp-udrive train --backend rllib``): training, checkpoints, agents.

One Ray session for the module (Ray's start-up is most of the cost): the command line trains
two policies for one iteration with a tiny batch (a remote env runner), the shared-policy
variant trains in the driver, and a rerun with the same seed gives the same modules. The
checkpoint then plays as an agent in ``simulate``, the tournament and the environment.
The fresh-process run (its own local Ray session), an existing cluster reached through
``--ray-address`` and the tournament's chunks on Ray actors (``--backend ray``) are ``slow``
tests.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("ray.rllib")

# no usage-stats reporting from the Ray sessions of these tests (nor their subprocesses)
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

# RLlib registers its env id anew in each env runner it builds (here: in the driver, per run)
pytestmark = pytest.mark.filterwarnings("ignore:.*Overriding environment rllib-multi-agent-env")

REPO = Path(__file__).resolve().parents[2]

TINY = {
    "default": {
        "n_timesteps": 64,
        "num_envs_per_env_runner": 2,
        "eval_freq": 64,
        "n_eval_episodes": 2,
        "train_batch_size_per_learner": 64,
        "minibatch_size": 32,
        "num_epochs": 1,
        "model": {"fcnet_hiddens": [16, 16], "vf_share_layers": False, "free_log_std": True},
    }
}
"""One iteration of 64 environment steps, a 16 x 16 network, two evaluation episodes."""

RUN_FILES = [
    "checkpoint",
    "checkpoints",
    "config.yml",
    "args.yml",
    "command.txt",
    "progress.csv",
    "evaluations.npz",
    "evaluations.png",
    "summary.json",
]


@pytest.fixture(scope="module")
def session():
    """A local Ray session for the module's trainings (two CPUs: a driver and a runner)."""
    import ray

    ray.init(
        address="local",
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        configure_logging=False,
    )
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def tiny_config(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rllib_config") / "tiny.yml"
    path.write_text(yaml.safe_dump(TINY))
    return path


@pytest.fixture(scope="module")
def run_dir(session, tiny_config, tmp_path_factory) -> Path:
    """``gtp-udrive train --backend rllib``: two policies, one iteration, one remote runner."""
    from gtp_udrive.cli import main

    out = tmp_path_factory.mktemp("rllib_runs")
    argv = ["train", "--backend", "rllib", "--env", "oneshot", "--config", str(tiny_config)]
    argv += ["--out", str(out), "--num-env-runners", "1", "--seed", "3", "--no-progress"]
    assert main(argv) == 0
    (run,) = out.iterdir()
    return run


def test_run_folder(run_dir: Path) -> None:
    """The run folder holds every promised record, in the SB3 runs' conventions."""
    assert run_dir.name == "rllib_ppo_oneshot_independent_seed3"
    for name in RUN_FILES:
        assert (run_dir / name).exists(), name
    args = yaml.safe_load((run_dir / "args.yml").read_text())
    assert args["backend"] == "rllib" and args["policies"] == "independent"
    assert args["reproduce"].startswith("gtp-udrive train --backend rllib --env ")
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    entry = config["gtp_env/UnprotectedLeftTurnOneShot-v0"]
    assert entry["train_batch_size_per_learner"] == 64 and entry["num_env_runners"] == 1
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["num_timesteps"] >= 64 and summary["iterations"] == 1
    assert summary["modules"] == ["ego", "opponent"] and summary["num_env_runners"] == 1
    assert 0 < summary["env_time_share"] < 1 and summary["env_time_s"] > 0
    assert summary["versions"]["ray"].startswith("2.")
    rows = list(csv.DictReader((run_dir / "progress.csv").open()))
    assert len(rows) == 1 and set(rows[0]) >= {"return_mean_ego", "return_mean_opponent"}
    evals = np.load(run_dir / "evaluations.npz")
    assert evals["results_ego"].shape == evals["results_opponent"].shape == (1, 2)
    assert np.all(evals["results_ego"] <= 0) and np.all(np.isfinite(evals["results_opponent"]))
    modules = run_dir / "checkpoint" / "learner_group" / "learner" / "rl_module"
    assert sorted(p.name for p in modules.iterdir() if p.is_dir()) == ["ego", "opponent"]


def test_checkpoint_plays_both_roles(run_dir: Path) -> None:
    """The restored checkpoint plays each role with its own module, inside the action box,
    deterministically; sampling is reproducible from the agent's seed."""
    import gtp_env
    from agents import RLlibAgent

    agent = RLlibAgent(run_dir)
    assert sorted(agent.modules) == ["ego", "opponent"] and agent.action_type == "continuous"
    env = gtp_env.parallel_env(mode="one_shot")
    obs, infos = env.reset(seed=11)
    actions = {a: agent.act(obs[a], infos[a]) for a in env.agents}
    for a, act in actions.items():
        assert env.action_space(a).contains(act), (a, act)
        np.testing.assert_array_equal(act, agent.act(obs[a], infos[a]))
    assert not np.array_equal(actions["ego"], actions["opponent"])  # two modules
    _, rewards, terminated, _, _ = env.step(actions)
    assert all(terminated.values()) and all(np.isfinite(r) for r in rewards.values())
    sampler = RLlibAgent(run_dir / "checkpoint", deterministic=False)
    sampler.reset(seed=5)
    first = sampler.act(obs["ego"], infos["ego"])
    sampler.reset(seed=5)
    np.testing.assert_array_equal(first, sampler.act(obs["ego"], infos["ego"]))
    assert not np.array_equal(first, actions["ego"])


def test_evaluation_is_the_checkpoint_playing(run_dir: Path) -> None:
    """``evaluations.npz`` is the saved checkpoint playing itself on the fixed scenes."""
    from baselines.rllib_train import EVAL_SEED0, evaluate_checkpoint

    evals = np.load(run_dir / "evaluations.npz")
    (step,) = evals["timesteps"]
    res = evaluate_checkpoint(
        run_dir / "checkpoints" / f"step_{step}",
        "gtp_env/UnprotectedLeftTurnOneShot-v0",
        {},
        [EVAL_SEED0, EVAL_SEED0 + 1],
    )
    np.testing.assert_array_equal(res["ego"], evals["results_ego"][0])
    np.testing.assert_array_equal(res["opponent"], evals["results_opponent"][0])


def test_checkpoint_in_simulate_and_tournament(run_dir: Path, tmp_path: Path) -> None:
    """``rllib:<run>`` and ``label=<run>`` play in ``simulate`` and in a tournament cell."""
    from baselines.tournament import run_tournament
    from gtp_udrive.simulate import simulate

    summary = simulate(
        "case1", f"rllib:{run_dir}", f"rl={run_dir}", tmp_path / "sim", certify_budget=0
    )
    assert summary["agents"] == {"ego": f"rllib:{run_dir}", "opponent": f"rl={run_dir}"}
    assert (tmp_path / "sim" / "trajectories.png").is_file() and summary["min_gtc"] >= 0
    res = run_tournament(
        [f"rllib:{run_dir}"],
        ["nominal", f"mine={run_dir}"],
        episodes=2,
        seeds=1,
        out_dir=tmp_path / "tour",
        workers=1,
        br_budget=0,
        progress=False,
    )
    labels = {(r["ego"], r["opponent"]) for r in res["rows"]}
    assert labels == {(run_dir.name, "nominal"), (run_dir.name, "mine")}
    meta = json.loads((tmp_path / "tour" / "tournament.json").read_text())
    assert meta["egos"][0]["kind"] == "rllib"


@pytest.mark.slow
def test_tournament_on_ray_actors(session, run_dir: Path, tmp_path: Path) -> None:
    """``--backend ray``: the chunks played by Ray actors give the episodes of the in-process
    run, record for record (wall times aside)."""
    from baselines.tournament import run_tournament

    def episodes(backend: str, workers: int) -> list[dict]:
        out = tmp_path / backend
        run_tournament(
            [f"rllib:{run_dir}", "gap_acceptance"],
            ["nominal"],
            episodes=4,
            seeds=1,
            out_dir=out,
            workers=workers,
            br_budget=16,
            chunk=2,
            progress=False,
            backend=backend,
        )
        rows = list(csv.DictReader((out / "episodes.csv").open()))
        assert json.loads((out / "tournament.json").read_text())["backend"] == backend
        return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]

    on_ray = episodes("ray", 2)
    assert len(on_ray) == 8 and on_ray == episodes("processes", 1)
    with pytest.raises(ValueError, match="--ray-address .* needs --backend ray"):
        run_tournament(["nominal"], ["nominal"], out_dir=tmp_path / "x", ray_address="auto")


def test_shared_policy_and_same_seed(session, tmp_path: Path) -> None:
    """The shared-policy variant trains one module that plays both roles (role appended), and a
    rerun with the same seed gives the same module, bit for bit."""
    import torch

    import gtp_env
    from agents import RLlibAgent
    from baselines.rllib_train import train_rllib

    runs = [
        train_rllib(
            "oneshot",
            "shared",
            config=TINY,
            out_dir=tmp_path,
            num_env_runners=0,
            seed=1,
            progress=False,
        )
        for _ in range(2)
    ]
    assert [r.name for r in runs] == [
        "rllib_ppo_oneshot_shared_seed1",
        "rllib_ppo_oneshot_shared_seed1_1",
    ]
    a, b = (RLlibAgent(r) for r in runs)
    assert list(a.modules) == ["shared"] and a.role_indicator == {"shared": True}
    for p, q in zip(
        a.modules["shared"].state_dict().values(),
        b.modules["shared"].state_dict().values(),
        strict=True,
    ):
        assert torch.equal(p, q)
    env = gtp_env.parallel_env(mode="one_shot")
    obs, infos = env.reset(seed=2)
    ego, opp = a.act(obs["ego"], infos["ego"]), a.act(obs["opponent"], infos["opponent"])
    assert env.action_space("ego").contains(ego) and not np.array_equal(ego, opp)


def test_action_mean_init_starts_every_module_there(session, tmp_path: Path) -> None:
    """``action_mean_init_per_dim`` puts each module's mean action at the given values in
    every state (the wait on its no-wait face here); with ``lr`` 0 the trained modules keep it."""
    import gtp_env
    from agents import RLlibAgent
    from baselines.rllib_train import train_rllib

    mean = [0.0, 0.0, 0.0, 0.0, 0.0, -1.5]
    entry = {**TINY["default"], "action_mean_init_per_dim": mean, "lr": 0.0}
    run = train_rllib(
        "oneshot",
        "independent",
        config={"default": entry},
        out_dir=tmp_path,
        num_env_runners=0,
        seed=4,
        progress=False,
    )
    agent = RLlibAgent(run)
    env = gtp_env.parallel_env(mode="one_shot")
    for seed in (0, 1):
        obs, infos = env.reset(seed=seed)
        action = agent.act(obs["ego"], infos["ego"])
        assert action[5] == -1.0  # clipped onto the box: tau = 0
        assert np.abs(action[:5]).max() < 0.1
    bad = {**TINY["default"], "action_mean_init_per_dim": [0.0]}
    with pytest.raises(ValueError, match="action_mean_init_per_dim must be 6 numbers"):
        train_rllib("oneshot", "independent", config={"default": bad}, out_dir=tmp_path / "bad")


def test_resume_continues_the_step_count(session, run_dir: Path, tmp_path: Path) -> None:
    """``--resume <checkpoint>`` restores the modules and continues up to the new total."""
    import torch

    from agents import RLlibAgent
    from baselines.rllib_train import train_rllib

    resumed = train_rllib(
        "oneshot",
        timesteps=128,
        config=TINY,
        out_dir=tmp_path,
        resume=run_dir / "checkpoint",
        num_env_runners=0,
        seed=3,
        progress=False,
    )
    summary = json.loads((resumed / "summary.json").read_text())
    assert summary["num_timesteps"] == 128 and summary["steps_this_run"] == 64
    assert summary["resumed_from"] == str((run_dir / "checkpoint").resolve())
    before, after = RLlibAgent(run_dir), RLlibAgent(resumed)
    changed = [
        not torch.equal(p, q)
        for p, q in zip(
            before.modules["ego"].state_dict().values(),
            after.modules["ego"].state_dict().values(),
            strict=True,
        )
    ]
    assert any(changed)  # one more iteration of learning


def test_docs_snippet(session, tmp_path: Path, monkeypatch) -> None:
    """docs/marl.md's RLlib snippet runs as written: two policies, one iteration, the
    checkpoint played as an agent."""
    import re

    text = (REPO / "docs" / "marl.md").read_text()
    section = re.search(r"^## RLlib\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    assert section, "docs/marl.md has no RLlib section"
    code = re.search(r"```python\n(.*?)```", section.group(1), re.S).group(1)
    assert 'infos="numeric"' in code and 'reward_transform="log1p"' in code
    monkeypatch.chdir(tmp_path)
    scope: dict = {"__name__": "docs_marl"}
    exec(compile(code, "docs/marl.md", "exec"), scope)  # noqa: S102 (the repository's own docs)
    assert set(scope["returns"]) == {"ego", "opponent"}
    assert all(-10 < r <= 0 for r in scope["returns"].values())  # log1p scale
    assert Path(scope["checkpoint"]) == tmp_path / "runs" / "rllib_snippet"
    assert sorted(scope["agent"].modules) == ["ego", "opponent"]
    for a, act in scope["actions"].items():
        assert scope["env"].action_space(a).contains(act)


# --------------------------------------------------------------------------- #
# Slow: a fresh process with its own Ray session, and an existing cluster
# --------------------------------------------------------------------------- #


def _cli(args: list[str], **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gtp_udrive", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
        **kwargs,
    )


@pytest.mark.slow
def test_fresh_process_own_session(tiny_config: Path, tmp_path: Path) -> None:
    """In a fresh process the trainer starts a local Ray session on this machine's cores
    (env runners on the free cores: none with two CPUs) and shuts it down; receding mode,
    shared policy."""
    out = tmp_path / "runs"
    res = _cli(
        ["train", "--backend", "rllib", "--env", "receding", "--policies", "shared"]
        + ["--config", str(tiny_config), "--out", str(out), "--no-progress"]
    )
    assert res.returncode == 0, res.stderr[-3000:]
    (run,) = out.iterdir()
    summary = json.loads((run / "summary.json").read_text())
    assert summary["ray_address"] == "local"
    cpus = os.cpu_count() or 1
    assert summary["num_env_runners"] == (cpus - 1 if cpus >= 3 else 0)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_existing_cluster_through_ray_address(tiny_config: Path, tmp_path: Path) -> None:
    """``--ray-address`` joins an existing Ray cluster (a head node on this machine, started
    and stopped here by its process group) and runs the env runners there."""
    ray_bin = Path(sys.executable).with_name("ray")
    port = _free_port()
    # its own temp folder (short: Ray's socket paths are limited), so that the address file
    # `ray start` writes leaves /tmp/ray alone (ray.init() would join the cluster it names)
    temp = Path(tempfile.mkdtemp(prefix="ray_", dir="/tmp"))
    head = subprocess.Popen(
        [str(ray_bin), "start", "--head", "--block", "--node-ip-address=127.0.0.1"]
        + [f"--port={port}", "--num-cpus=2", "--include-dashboard=false", "--disable-usage-stats"]
        + [f"--temp-dir={temp}"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        time.sleep(8)
        assert head.poll() is None, "the Ray head node did not start"
        out = tmp_path / "runs"
        res = _cli(
            ["train", "--backend", "rllib", "--env", "oneshot", "--config", str(tiny_config)]
            + ["--out", str(out), "--ray-address", f"127.0.0.1:{port}", "--no-progress"]
            + ["--num-env-runners", "1"]
        )
        assert res.returncode == 0, res.stderr[-3000:]
        (run,) = out.iterdir()
        summary = json.loads((run / "summary.json").read_text())
        assert summary["ray_address"] == f"127.0.0.1:{port}" and summary["ray_cpus"] == 2
        assert summary["num_env_runners"] == 1
    finally:
        os.killpg(head.pid, signal.SIGTERM)
        head.wait(timeout=60)
        shutil.rmtree(temp, ignore_errors=True)
