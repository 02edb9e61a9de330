"""Bad command-line input: one line on stderr naming the bad value, exit status 2, no work done."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import gtp_udrive.simulate as sim
from gtp_env.config import ConfigError
from gtp_udrive.cli import main
from gtp_udrive.errors import TRACEBACK_ENV

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def _no_traceback_env(monkeypatch):
    monkeypatch.delenv(TRACEBACK_ENV, raising=False)


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if simulate gets as far as building its agents."""
    monkeypatch.setattr(sim, "make_player", lambda *a: pytest.fail("work started"))


def _error(capsys, argv: list[str]) -> str:
    """Run ``main(argv)``, check it fails in one line with status 2, return stderr."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    name = f"gtp-udrive {argv[0]}: "
    assert err.startswith(name + "error: "), err
    assert "Traceback" not in err and TRACEBACK_ENV in err
    return err


# --------------------------------------------------------------------------- #
# One line per error (gtp_udrive.errors.run_cli)
# --------------------------------------------------------------------------- #


def test_config_error_is_one_line(capsys):
    err = _error(capsys, ["payoffs", "--scenario", "nope"])
    assert "unknown scenario 'nope'" in err and len(err.splitlines()) == 2


def test_traceback_env_reraises(capsys, monkeypatch):
    monkeypatch.setenv(TRACEBACK_ENV, "1")
    with pytest.raises(ConfigError, match="unknown scenario"):
        main(["payoffs", "--scenario", "nope"])


def test_help_mentions_the_traceback_switch(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0 and TRACEBACK_ENV in capsys.readouterr().out


def test_simulate_help_documents_model_paths(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    out = capsys.readouterr().out
    assert ".zip" in out and TRACEBACK_ENV in out


def test_no_traceback_through_python_m(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "gtp_udrive", "simulate", "--seed", "-1", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr
    assert "gtp-udrive simulate: error: seed (--seed)" in res.stderr


# --------------------------------------------------------------------------- #
# --out checked before any work
# --------------------------------------------------------------------------- #


def test_simulate_out_is_a_file(tmp_path, capsys, no_work):
    target = tmp_path / "taken"
    target.write_text("keep me")
    err = _error(capsys, ["simulate", "--out", str(target)])
    assert "'" + str(target) + "' exists and is not a folder; expected a folder" in err
    assert target.read_text() == "keep me"


def test_simulate_out_below_a_file(tmp_path, capsys, no_work):
    (tmp_path / "taken").write_text("")
    err = _error(capsys, ["simulate", "--out", str(tmp_path / "taken" / "sub")])
    assert "its parent" in err and "expected a folder" in err


def test_demo_out_is_a_file_prints_nothing(tmp_path, capsys, no_work):
    (tmp_path / "taken").write_text("")
    assert main(["demo", "--out", str(tmp_path / "taken")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "expected a folder" in err


def test_demo_scene_folder_is_a_file(tmp_path, capsys, no_work):
    (tmp_path / "case2").write_text("")
    assert main(["demo", "--out", str(tmp_path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "case2' exists and is not a folder" in err


# --------------------------------------------------------------------------- #
# Numeric options
# --------------------------------------------------------------------------- #


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["simulate", "--seed", "-1"], "seed (--seed) must be an integer >= 0"),
        (["simulate", "--certify-budget", "-3"], "certify_budget (--certify-budget) must be"),
        (["demo", "--certify-budget", "-3"], "certify_budget (--certify-budget) must be"),
    ],
)
def test_negative_counts(argv, needle, tmp_path, capsys, no_work):
    out = tmp_path / "out"
    err = _error(capsys, [*argv, "--out", str(out)])
    assert needle in err and "got -" in err
    assert not out.exists() and capsys.readouterr().out == ""


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"seed": -1}, r"--seed"),
        ({"certify_budget": -3}, r"--certify-budget"),
        ({"seed": 1.5}, r"--seed"),
        ({"mode": "twice"}, r"--mode"),
    ],
)
def test_simulate_api_validates_up_front(kwargs, needle, tmp_path, no_work):
    with pytest.raises(ValueError, match=needle):
        sim.simulate("case1", out=tmp_path / "out", **kwargs)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--duration", "-1"], "duration (--duration) must be a positive number"),
        (["--duration", "nan"], "duration (--duration) must be a positive number"),
        (["--seed", "-1"], "seed (--seed) must be an integer >= 0"),
        (["--episodes", "0"], "episodes (--episodes) must be an integer >= 1"),
    ],
)
def test_highway_eval_numbers(argv, needle, capsys):
    # one short run should the check be missing (the default is 4 x 100 episodes)
    err = _error(capsys, ["highway-eval", "--episodes", "1", "--policies", "constant", *argv])
    assert needle in err


def test_highway_eval_out_is_a_file(tmp_path, capsys):
    (tmp_path / "taken").write_text("")
    err = _error(capsys, ["highway-eval", "--episodes", "1", "--out", str(tmp_path / "taken")])
    assert "exists and is not a folder; expected a folder" in err


# --------------------------------------------------------------------------- #
# Model agents in simulate
# --------------------------------------------------------------------------- #


def test_sb3_without_a_path(capsys, tmp_path):
    err = _error(capsys, ["simulate", "--ego", "sb3", "--out", str(tmp_path)])
    assert "'sb3' (ego) needs a model path; give the .zip path" in err


def test_missing_model_file(capsys, tmp_path):
    pytest.importorskip("stable_baselines3")
    err = _error(
        capsys, ["simulate", "--opponent", str(tmp_path / "no.zip"), "--out", str(tmp_path)]
    )
    assert "no.zip" in err and "not found" in err


def test_simulate_plays_a_model_file(tmp_path, capsys):
    """A discrete (DQN) model as ego: its lattice action space is set up for it."""
    pytest.importorskip("stable_baselines3")
    model = REPO / "models" / "dqn_oneshot_vs_nominal.zip"
    if not model.is_file():
        pytest.skip(f"{model} not shipped")
    out = tmp_path / "out"
    argv = [
        "simulate",
        "--ego",
        str(model),
        "--opponent",
        "nominal",
        "--out",
        str(out),
        "--certify-budget",
        "0",
    ]
    assert main(argv) == 0, capsys.readouterr().err
    assert (out / "summary.json").is_file()
