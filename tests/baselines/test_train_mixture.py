"""Training against the mixture opponent (issue 18 item 5): the members in the infos, the
gtp member's cached decisions, the trainer's pre-solving, a tiny training run."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
from test_train_smoke import _check_run, _config, _run, _train

import gtp_env
from agents.cached import scene_key
from agents.mixture import MixtureAgent
from baselines.envs import make_base_env, make_single_env, make_vec_env
from baselines.mixture import cached_member

ONESHOT = "gtp_env/UnprotectedLeftTurnOneShot-v0"
MIX = {"name": "mixture", "kwargs": {}}


def test_single_env_infos_name_the_member_of_the_seed():
    env = make_single_env(ONESHOT, MIX, {})
    mix = env.unwrapped.opponent
    names = Counter()
    for seed in range(40):
        _, info = env.reset(seed=seed)
        assert info["opponent_name"] == mix.draw(seed)
        _, _, terminated, _, info = env.step(env.action_space.sample())
        assert terminated and info["opponent_name"] == mix.draw(seed)
        names[info["opponent_name"]] += 1
    assert set(names) == set(mix.names)


def test_flat_vec_env_infos_name_the_member_and_replay_per_seed(tmp_path):
    def episodes() -> list[str]:
        venv = make_vec_env(
            "flat", ONESHOT, MIX, {}, 2, monitor_dir=tmp_path, scene_seeds=list(range(100, 130))
        )
        venv.seed(7)
        venv.reset()
        out = []
        for _ in range(30):
            _, _, dones, infos = venv.step(np.zeros((2, 6), dtype=np.float32))
            assert dones.all()
            out += [info["opponent_name"] for info in infos]
        return out

    first = episodes()
    assert first == episodes() and len(set(first)) > 3


def test_the_gtp_member_plays_from_the_cache():
    """A table entry for a scene is what the gtp member answers there, with no solve."""
    mix_seeds = [s for s in range(200) if MixtureAgent().draw(s) == "gtp"][:3]
    par = gtp_env.parallel_env(mode="one_shot")
    marker = [0.123, -0.25, 0.5, 0.0, 0.75, -0.5]
    table = {scene_key(par.reset(seed=s)[1]["opponent"]): marker for s in mix_seeds}
    env = make_base_env(ONESHOT, MIX, {}, table)
    gtp = env.opponent.agents["gtp"]
    for seed in mix_seeds:
        env.reset(seed=seed)
        env.step(np.zeros(6, dtype=np.float32))
        assert env.opponent.member == "gtp"
    assert gtp.hits == len(mix_seeds) and gtp.misses == 0


def test_cached_member_is_gtp_without_a_budget():
    assert cached_member("gtp", {}) == ("gtp", {})
    assert cached_member("mixture", {}) == ("gtp", {})
    assert cached_member("mixture", {"members": ["nominal", "random"]}) is None
    kw = {"members": {"gtp": 1, "nominal": 1}, "member_kwargs": {"gtp": {"budget_ms": 20}}}
    assert cached_member("mixture", kw) is None
    assert cached_member("gtp", {"budget_ms": 20}) is None
    assert cached_member("nominal", {}) is None


def test_pipelined_refuses_the_mixture(tmp_path):
    cfg = _config(tmp_path, "ppo", vec_env="pipelined")
    res = _run(tmp_path, "--algo ppo --env oneshot --opponent mixture --timesteps 64", cfg)
    assert res.returncode == 2 and "use 'flat' with --opponent mixture" in res.stderr


def test_an_unknown_member_fails_before_training(tmp_path):
    cfg = _config(tmp_path, "ppo", opponent_kwargs={"members": ["nominal", "speedy"]})
    res = _run(tmp_path, "--algo ppo --env oneshot --opponent mixture --timesteps 64", cfg)
    assert res.returncode == 2 and "unknown mixture member 'speedy'" in res.stderr


def test_training_against_the_mixture(tmp_path):
    """A few hundred steps against all members; the gtp member's decisions on the pool and
    the evaluation scenes are pre-solved once (opponent_cache.json)."""
    cfg = _config(tmp_path, "ppo", scene_pool=3, n_envs=1)
    run = _train(tmp_path, "--algo ppo --env oneshot --opponent mixture --timesteps 256", cfg)
    _check_run(run, "ppo", 256)
    assert run.name == "ppo_oneshot_vs_mixture_seed0"
    table = json.loads((run / "opponent_cache.json").read_text())
    assert len(table) == 3 + 2  # pool scenes + eval scenes


def test_the_shipped_config_has_a_mixture_entry():
    from baselines.hyperparams import load_hyperparams

    hp = load_hyperparams("ppo", ONESHOT, "mixture")
    assert hp["vec_env"] == "flat" and hp["scene_pool"] == 1000
    members = hp["opponent_kwargs"]["members"]
    assert set(members) == set(MixtureAgent().names)
