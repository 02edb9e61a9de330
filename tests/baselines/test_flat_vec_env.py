"""FlatVecEnv gives the transitions of the DummyVecEnv train stack, bit for bit."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest
from stable_baselines3.common.monitor import Monitor, load_results
from stable_baselines3.common.vec_env import DummyVecEnv

from baselines.envs import make_base_env, make_single_env
from baselines.flat_vec_env import FlatVecEnv
from baselines.wrappers import LogPayoff

ONE_SHOT = "gtp_env/UnprotectedLeftTurnOneShot-v0"


def _pair(tmp_path, env_id, pool=None, n=2, transform="log1p"):
    """(the DummyVecEnv of the train stack, a FlatVecEnv) of ``n`` envs against nominal."""

    def wrapped(i: int):
        return make_single_env(
            env_id,
            {"name": "nominal"},
            {},
            seeds=pool,
            reward_transform=transform,
            monitor_file=str(tmp_path / "dummy" / str(i)),
        )

    dummy = DummyVecEnv([partial(wrapped, i) for i in range(n)])
    flat = FlatVecEnv(
        [make_base_env(env_id, {"name": "nominal"}, {}, None) for _ in range(n)],
        scene_seeds=pool,
        reward_transform=transform,
        monitor_files=[str(tmp_path / "flat" / str(i)) for i in range(n)],
    )
    return dummy, flat


def _actions(env_id, steps, n, seed=0):
    rng = np.random.default_rng(seed)
    if "Discrete" in env_id:
        return rng.integers(0, 36, (steps, n))
    return rng.uniform(-1.0, 1.0, (steps, n, 6)).astype(np.float32)


@pytest.mark.parametrize(
    "env_id,pool,steps,transform",
    [
        (ONE_SHOT, None, 60, "log1p"),
        (ONE_SHOT, [3, 11, 42], 30, "log1p"),
        ("gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0", None, 30, "log1p"),
        ("gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0", None, 30, "log_capped"),
        ("gtp_env/UnprotectedLeftTurn-v0", None, 80, "log1p"),
    ],
)
def test_same_transitions_as_the_dummy_stack(
    tmp_path, env_id, pool, steps, transform, same_vec_step
):
    dummy, flat = _pair(tmp_path, env_id, pool, transform=transform)
    for v in (dummy, flat):
        v.seed(5)
    np.testing.assert_array_equal(dummy.reset(), flat.reset())
    episodes = 0
    for a in _actions(env_id, steps, 2):
        want, got = dummy.step(a), flat.step(a)
        same_vec_step(want, got)
        episodes += sum("episode" in info for info in got[3])
    assert episodes > 0
    dummy.close()
    flat.close()
    # the Monitor CSVs hold the same episodes (SB3's own reader)
    rows_d = load_results(str(tmp_path / "dummy"))
    rows_f = load_results(str(tmp_path / "flat"))
    assert len(rows_d) == len(rows_f) == episodes
    np.testing.assert_array_equal(np.sort(rows_d["r"].to_numpy()), np.sort(rows_f["r"].to_numpy()))


def test_reports_its_built_in_wrappers_and_reaches_the_envs(tmp_path):
    _, flat = _pair(tmp_path, ONE_SHOT)
    assert flat.env_is_wrapped(Monitor) == [True, True]
    assert flat.env_is_wrapped(LogPayoff) == [True, True]
    assert flat.get_attr("cfg")[0] is flat.envs[0].cfg
    assert len(flat.env_method("lattice", "ego", indices=[1])[0]) == 36
    flat.close()


def test_bad_arguments_are_named():
    env = make_base_env(ONE_SHOT, {"name": "nominal"}, {}, None)
    with pytest.raises(ValueError, match="reward_transform"):
        FlatVecEnv([env], reward_transform="exp")
    with pytest.raises(ValueError, match="distinct env object"):
        FlatVecEnv([env, env])
    with pytest.raises(ValueError, match="monitor_files has 2 paths for 1 envs"):
        FlatVecEnv([env], monitor_files=["a", "b"])
