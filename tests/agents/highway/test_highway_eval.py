"""The highway-env evaluation driver (baselines/highway_eval.py): episodes, outcomes,
summaries and the written table."""

from __future__ import annotations

import csv
import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("highway_env")

from agents.highway import ConstantSpeedPolicy, make_highway_env  # noqa: E402
from baselines.highway_eval import main, play_episode, run_highway_eval, summarize  # noqa: E402

SHORT = {"duration": 3}
"""A short highway-env episode: three decisions [s]."""


class ScriptedEnv:
    """A stand-in for highway-env: 1 s steps; a crash and an arrival at chosen steps.

    Reward 0.5 a step, -5 on the crash step, +1 on the arrival step; truncated at
    ``duration``. The crash and the arrival both terminate, as in highway-env.
    """

    def __init__(self, duration=4, crash_at=None, arrive_at=None):
        self.duration, self.crash_at, self.arrive_at = duration, crash_at, arrive_at
        self.seeds, self.time, self.k = [], 0.0, 0
        self.action_space = None

    @property
    def unwrapped(self):
        return self

    def reset(self, seed=None, options=None):
        self.seeds.append(seed)
        self.time, self.k = 0.0, 0
        return None, {}

    def step(self, action):
        self.k += 1
        self.time = float(self.k)
        crashed = self.k == self.crash_at
        arrived = self.arrive_at is not None and self.k >= self.arrive_at
        reward = 0.5 - 5.5 * crashed + 0.5 * arrived
        info = {"crashed": crashed, "rewards": {"arrived_reward": float(arrived)}}
        return None, reward, crashed or arrived, self.time >= self.duration, info


class ScriptedPolicy:
    """Records its seeds; its decisions are shielded every other step."""

    def __init__(self):
        self.seeds, self.decisions = [], []

    def reset(self, seed=None):
        self.seeds.append(seed)
        self.decisions = []

    def act(self, env):
        self.decisions.append(SimpleNamespace(shielded=len(self.decisions) % 2 == 0))
        return 0


def _row(**env_kwargs):
    env, policy = ScriptedEnv(**env_kwargs), ScriptedPolicy()
    row = play_episode(env, policy, seed=7)
    assert env.seeds == [7] and policy.seeds == [7]
    assert len(row.pop("_decisions")) == row["steps"]
    return row


OUTCOME = ("success", "crashed", "arrived", "timeout")


def test_play_episode_counts_a_crash_as_a_crash():
    row = _row(crash_at=2)
    assert {k: row[k] for k in OUTCOME} == {
        "success": False,
        "crashed": True,
        "arrived": False,
        "timeout": False,
    }
    assert (row["steps"], row["time"], row["return"]) == (2, 2.0, -4.5)
    assert math.isnan(row["time_to_arrive"]) and row["shield_rate"] == 0.5


def test_play_episode_outcomes_of_an_arrival_and_a_timeout():
    arrived = _row(arrive_at=3)
    assert {k: arrived[k] for k in OUTCOME} == {
        "success": True,
        "crashed": False,
        "arrived": True,
        "timeout": False,
    }
    assert (arrived["steps"], arrived["time_to_arrive"], arrived["return"]) == (3, 3.0, 2.0)
    timeout = _row(duration=4)
    assert {k: timeout[k] for k in OUTCOME} == {
        "success": False,
        "crashed": False,
        "arrived": False,
        "timeout": True,
    }
    assert (timeout["steps"], timeout["time"], timeout["return"]) == (4, 4.0, 2.0)
    assert math.isnan(timeout["time_to_arrive"])
    # a crash on the step it arrives is no success, and has no time to arrive
    both = _row(crash_at=2, arrive_at=2)
    assert {k: both[k] for k in OUTCOME} == {
        "success": False,
        "crashed": True,
        "arrived": True,
        "timeout": False,
    }
    assert math.isnan(both["time_to_arrive"])


def test_summary_rates_of_known_outcomes():
    crashes = summarize("crashy", [_row(crash_at=2), _row(crash_at=1)], [0.001, 0.003])
    assert (crashes["crash_rate"], crashes["success_rate"], crashes["timeout_rate"]) == (1, 0, 0)
    assert crashes["crash_se"] == 0.0 and crashes["arrived"] == 0
    assert crashes["decision_ms_median"] == pytest.approx(2.0)
    rows = [_row(crash_at=2), _row(arrive_at=3), _row(duration=4), _row(duration=4)]
    s = summarize("mixed", rows, [0.001, 0.002, 0.004])
    rates = (s["success_rate"], s["crash_rate"], s["timeout_rate"])
    assert s["episodes"] == 4 and rates == (0.25, 0.25, 0.5)
    assert s["success_se"] == pytest.approx(math.sqrt(0.25 * 0.75 / 4))
    assert s["return_mean"] == pytest.approx(0.375)
    assert s["return_std"] == pytest.approx(np.std([-4.5, 2.0, 2.0, 2.0], ddof=1))
    assert (s["arrived"], s["arrive_time_mean"], s["arrive_time_std"]) == (1, 3.0, 0.0)
    assert s["decision_ms_median"] == pytest.approx(2.0)


class _Staged(gym.Wrapper):
    """highway-env's intersection reset to a hand-made scene (``stage``, see conftest.py)."""

    def __init__(self, env, stage, before, cars=()):
        super().__init__(env)
        self.stage, self.before, self.cars = stage, before, cars

    def reset(self, *, seed=None, options=None):
        self.stage(self.env, self.before, 9.0, cars=self.cars)
        return None, {}


@pytest.mark.parametrize(
    "before, cars, duration, outcome",
    [
        (10.0, [(2, 0, 8.0, 9.0)], 6, "crashed"),  # the oncoming car hits the turning ego
        (5.0, [], 8, "success"),
        (10.0, [], 4, "timeout"),
    ],
)
def test_play_episode_reads_highway_envs_outcome(stage, before, cars, duration, outcome):
    env = make_highway_env("intersection-v0", config={"duration": duration})
    try:
        row = play_episode(_Staged(env, stage, before, cars), ConstantSpeedPolicy(), seed=0)
    finally:
        env.close()
    assert [k for k in ("success", "crashed", "timeout") if row[k]] == [outcome]
    if outcome == "crashed":
        assert row["steps"] < duration and row["return"] < 0
    if outcome == "success":
        assert row["time_to_arrive"] == row["time"] and row["steps"] < duration


def test_run_highway_eval_writes_the_table(tmp_path):
    res = run_highway_eval(
        episodes=2,
        seed=5,
        policies="constant,random",
        out=tmp_path,
        progress=False,
        env_config=SHORT,
    )
    assert [s["policy"] for s in res.summary] == ["constant", "random"]
    assert [(r["policy"], r["episode"], r["seed"]) for r in res.rows] == [
        ("constant", 0, 5),
        ("constant", 1, 6),
        ("random", 0, 5),
        ("random", 1, 6),
    ]
    # 3 s is too short to reach the exit, and nobody crashes on these seeds: timeouts
    assert all(r["timeout"] and r["steps"] == 3 for r in res.rows)
    for s in res.summary:  # each policy's summary is that of its own episodes
        mine = [r["return"] for r in res.rows if r["policy"] == s["policy"]]
        assert s["return_mean"] == pytest.approx(np.mean(mine))
        assert (s["timeout_rate"], s["arrived"]) == (1.0, 0)
    # IDLE holds the top target speed (9 m/s): highway-env's full speed reward, 1 a step
    assert res.summary[0]["return_mean"] == 3.0
    table = (tmp_path / "highway_eval.md").read_text()
    assert (
        "| constant | 2 | 0.00 +- 0.00 | 0.00 +- 0.00 | 1.00 | 3.00 +- 0.00 | n/a (n=0) |" in table
    )
    assert "| random | 2 |" in table
    with (tmp_path / "highway_eval.csv").open() as fh:
        written = list(csv.DictReader(fh))
    assert [r["policy"] for r in written] == ["constant", "random"]
    for w, s in zip(written, res.summary, strict=True):
        assert float(w["return_mean"]) == pytest.approx(s["return_mean"])
        assert float(w["timeout_rate"]) == s["timeout_rate"]
    with (tmp_path / "highway_eval_episodes.csv").open() as fh:
        episodes = list(csv.DictReader(fh))
    assert [(r["seed"], r["timeout"], float(r["return"])) for r in episodes] == [
        (str(r["seed"]), "1", r["return"]) for r in res.rows
    ]
    assert (tmp_path / "run.json").exists()
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_main_prints_the_table(tmp_path, capsys):
    code = main(
        [
            "--episodes",
            "1",
            "--policies",
            "constant",
            "--duration",
            "2",
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    assert code == 0
    assert "| constant | 1 |" in capsys.readouterr().out


def test_unknown_policy_is_refused():
    with pytest.raises(ValueError, match="unknown policies"):
        run_highway_eval(episodes=1, policies=["nope"], progress=False)


class DiagnosedPolicy(ScriptedPolicy):
    """A scripted policy with a diagnosis of its waits, as HighwayAdapter has."""

    def diagnosis(self, period=1.0):
        return {"wait_s": 2.0 * period, "wait_for": "north-straight#1", "wait_by": "shield"}


def test_episode_rows_carry_the_policy_s_wait_diagnosis(tmp_path):
    """Issue 21: the episodes CSV tells what the ego waited for (empty for other policies)."""
    from baselines.highway_eval import EPISODE_FIELDS, HighwayEvalResults, write_results

    diagnosed = play_episode(ScriptedEnv(duration=3), DiagnosedPolicy(), seed=1)
    plain = _row(duration=3)
    assert (diagnosed["wait_s"], diagnosed["wait_for"]) == (2.0, "north-straight#1")
    assert diagnosed["wait_by"] == "shield" and diagnosed["stop_s"] == ""
    assert plain["wait_for"] == "" and plain["wait_s"] == ""
    diagnosed.pop("_decisions")
    res = HighwayEvalResults("intersection-v0", 1, 1, summary=[], rows=[diagnosed, plain])
    paths = write_results(res, tmp_path)
    lines = paths["episodes"].read_text().splitlines()
    assert lines[0].split(",") == list(EPISODE_FIELDS)
    row = dict(zip(EPISODE_FIELDS, lines[1].split(","), strict=True))
    assert (row["wait_for"], row["wait_by"], row["wait_s"]) == ("north-straight#1", "shield", "2.0")
