"""The cleared share of the evaluations (issue 18, time to quality): the success flag at an
episode's end, its record by SB3's EvalCallback and the first evaluation that reached it."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.curves import load_curve, time_to_quality
from baselines.envs import make_single_env
from baselines.wrappers import cleared

RECEDING = "gtp_env/UnprotectedLeftTurn-v0"


def test_the_flag_is_set_at_the_end_of_each_episode_only():
    env = make_single_env(RECEDING, "nominal", {"time.episode_duration": 30.0})
    env.reset(seed=4)
    go = np.array([0.0, 0.0, 0.0, 0.0, 1.0, -1.0], dtype=np.float32)  # fast, no wait
    while True:
        _, _, terminated, truncated, info = env.step(go)
        if terminated or truncated:
            break
        assert "is_success" not in info
    assert info["is_success"] == (info["outcome"] == "cleared")


def test_cleared_reads_names_and_codes():
    assert cleared("cleared") and cleared(2) and cleared(np.int64(2))
    assert not any(cleared(o) for o in ("collision", "timeout", "running", 1, 3, None))


def _run(tmp_path, successes):
    np.savez(
        tmp_path / "evaluations.npz",
        timesteps=np.array([100, 200, 300]),
        results=np.array([[-1.0, -1.0], [-0.5, -0.5], [-0.2, -0.2]]),
        ep_lengths=np.ones((3, 2)),
        **({} if successes is None else {"successes": np.asarray(successes, dtype=float)}),
    )
    np.savez(tmp_path / "eval_clock.npz", wall_s=np.array([10.0, 20.0, 30.0]))
    return load_curve(tmp_path)


def test_time_to_quality_is_the_first_evaluation_that_reached_the_share(tmp_path):
    curve = _run(tmp_path, [[0, 0], [1, 0], [1, 1]])
    np.testing.assert_array_equal(curve["cleared"], [0.0, 0.5, 1.0])
    assert time_to_quality(curve, 0.5) == {"steps": 200.0, "wall_s": 20.0}
    assert time_to_quality(curve, 0.9) == {"steps": 300.0, "wall_s": 30.0}
    with pytest.raises(ValueError, match="share in"):
        time_to_quality(curve, 90)


def test_runs_without_successes_never_reach_it(tmp_path):
    curve = _run(tmp_path, None)
    assert np.isnan(curve["cleared"]).all() and time_to_quality(curve, 0.0) is None
