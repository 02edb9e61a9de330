"""Bad input to the tournament: one clear error up front, no hang, nothing half-written."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from baselines import tournament_play, tournament_report
from baselines.tournament import main, run_tournament

REPO = Path(__file__).resolve().parents[2]
FAST = dict(episodes=1, seeds=1, workers=1, br_budget=0, chunk=1, progress=False)
"""Keyword arguments of a one-episode run in this process."""


class Played(Exception):
    """Raised by a stand-in :func:`baselines.tournament_play.run_chunk`: an episode was started."""


@pytest.fixture
def no_play(monkeypatch):
    """Fail the test's run as soon as it would play an episode (workers=1)."""

    def fail(task):
        raise Played(task)

    monkeypatch.setattr(tournament_play, "run_chunk", fail)


@pytest.fixture
def old_results(tmp_path):
    """An output folder holding the results of an earlier run."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("ego,opponent\nold,run\n")
    return out


def _evaluate(args: list[str], timeout: float = 60) -> subprocess.CompletedProcess:
    options = "--opponent nominal --episodes 1 --seeds 1 --br-budget 0 --no-progress"
    cmd = [sys.executable, "-m", "gtp_udrive", "evaluate", *options.split(), *args]
    # the traceback's last line names the exception type (gtp_udrive.errors.run_cli)
    env = {**os.environ, "GTP_UDRIVE_TRACEBACK": "1"}
    return subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, timeout=timeout, env=env)


# --------------------------------------------------------------------------- 1. no hang


def _bad_model(kind: str, folder: Path) -> str:
    """An ``--ego`` value naming a model that cannot be built."""
    if kind == "not_a_zip":
        (folder / "text.zip").write_text("not a zip")
        return str(folder / "text.zip")
    return str(folder / "nope.zip") if kind == "missing" else f"mine={folder / 'nope.txt'}"


@pytest.mark.parametrize(
    "kind, error",
    [
        ("missing", "FileNotFoundError: ego agent 'nope'"),
        ("not_a_zip", "ValueError: ego agent 'text' cannot be built"),
        ("label_missing", "FileNotFoundError: ego agent 'mine'"),
    ],
)
def test_unbuildable_model_fails_at_once_with_two_workers(tmp_path, kind, error):
    """Was: every pool worker's initializer failed and was restarted forever."""
    out = tmp_path / "out"
    res = _evaluate(["--ego", _bad_model(kind, tmp_path), "--workers", "2", "--out", str(out)])
    assert res.returncode != 0
    last = res.stderr.strip().splitlines()[-1]
    assert last.startswith(error) and "stable-baselines3 model file" in last, res.stderr
    assert not out.exists(), "nothing is created for a run that cannot start"


def test_bad_gtp_budget_fails_at_once_with_two_workers(tmp_path):
    res = _evaluate(
        ["--ego", "gtp", "--gtp-budget-ms", "0", "--workers", "2", "--out", str(tmp_path / "out")]
    )
    assert res.returncode != 0
    last = res.stderr.strip().splitlines()[-1]
    assert last.startswith("ValueError: --gtp-budget-ms (gtp_budget_ms)") and "got 0.0" in last


def test_failing_worker_initializer_raises_from_the_first_task():
    setup = {
        "egos": [{"label": "nope", "kind": "model", "path": "/nonexistent/nope.zip"}],
        "opponents": [{"label": "nominal", "kind": "registered", "name": "nominal"}],
        "mode": "one_shot",
        "scenario": "default",
        "br_budget": 0,
        "gtp_kwargs": {},
    }
    try:
        tournament_play.init_worker(setup)  # keeps the error instead of raising it
        with pytest.raises(FileNotFoundError, match="nope.zip"):
            tournament_play.run_chunk((0, [(0, 1)]))
    finally:
        tournament_play._W.clear()


def test_pool_with_a_failing_initializer_does_not_hang(tmp_path):
    """A spawn pool whose initializer fails (past the main-process check) raises the error."""
    script = tmp_path / "pool.py"
    script.write_text(
        textwrap.dedent("""
        import multiprocessing
        from baselines.tournament_play import init_worker, run_chunk

        if __name__ == "__main__":
            setup = {"egos": [{"label": "nope", "kind": "model", "path": "/nonexistent/a.zip"}],
                     "opponents": [{"label": "nominal", "kind": "registered", "name": "nominal"}],
                     "mode": "one_shot", "scenario": "default", "br_budget": 0, "gtp_kwargs": {}}
            tasks = [(0, [(i, i)]) for i in range(4)]
            with multiprocessing.get_context("spawn").Pool(2, init_worker, (setup,)) as pool:
                try:
                    list(pool.imap_unordered(run_chunk, tasks))
                except FileNotFoundError as err:
                    print("raised:", err)
    """)
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    res = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, cwd=REPO, env=env, timeout=60
    )
    assert res.returncode == 0, res.stderr
    assert "raised: ego agent 'nope'" in res.stdout


# --------------------------------------------------------------------------- 2. --out


def test_out_is_a_file_fails_before_playing(tmp_path, no_play):
    """Was: the whole tournament ran, then FileExistsError and the results were lost."""
    file = tmp_path / "results"
    file.write_text("keep me")
    with pytest.raises(
        ValueError, match=r"output folder \(--out\) '.*results' exists and is not a folder"
    ):
        run_tournament(["nominal"], ["nominal"], out_dir=file, **FAST)
    assert file.read_text() == "keep me"


def test_out_under_a_file_fails_before_playing(tmp_path, no_play):
    (tmp_path / "file").write_text("")
    with pytest.raises(ValueError, match="cannot be created: its parent"):
        run_tournament(["nominal"], ["nominal"], out_dir=tmp_path / "file" / "sub", **FAST)


def test_out_folder_is_created_before_playing(tmp_path, no_play):
    out = tmp_path / "a" / "b"
    with pytest.raises(Played):
        run_tournament(["nominal"], ["nominal"], out_dir=out, **FAST)
    assert out.is_dir() and not list(out.iterdir())


# --------------------------------------------------------------------------- 3. numbers


@pytest.mark.parametrize(
    "name, value, option, minimum",
    [
        ("chunk", -1, "--chunk", 1),
        ("chunk", 0, "--chunk", 1),
        ("chunk", 2.5, "--chunk", 1),
        ("base_seed", -1, "--base-seed", 0),
        ("br_budget", -1, "--br-budget", 0),
        ("workers", 0, "--workers", 1),
        ("episodes", 0, "--episodes", 1),
        ("seeds", 0, "--seeds", 1),
    ],
)
def test_bad_numbers_are_rejected_up_front(old_results, no_play, name, value, option, minimum):
    kw = {**FAST, name: value}
    msg = rf"{option} \({name}\) must be an integer >= {minimum}, got {value}"
    with pytest.raises(ValueError, match=msg):
        run_tournament(["nominal"], ["nominal"], out_dir=old_results, **kw)
    assert [p.name for p in old_results.iterdir()] == ["results.csv"]
    assert (old_results / "results.csv").read_text() == "ego,opponent\nold,run\n"


@pytest.mark.parametrize("value", [0, -5.0, float("nan"), float("inf")])
def test_bad_gtp_budget_is_rejected_up_front(tmp_path, no_play, value):
    with pytest.raises(ValueError, match=r"--gtp-budget-ms \(gtp_budget_ms\) must be"):
        run_tournament(["gtp"], ["nominal"], out_dir=tmp_path, gtp_budget_ms=value, **FAST)


def test_command_line_names_the_option(tmp_path):
    with pytest.raises(ValueError, match=r"--chunk \(chunk\) must be an integer >= 1, got -1"):
        main(
            [
                "--ego",
                "nominal",
                "--opponent",
                "nominal",
                "--episodes",
                "1",
                "--seeds",
                "1",
                "--chunk",
                "-1",
                "--out",
                str(tmp_path),
                "--no-progress",
            ]
        )


def test_empty_agent_list_is_rejected(tmp_path, no_play):
    with pytest.raises(ValueError, match=r"--ego \(egos\) must be a non-empty list"):
        run_tournament([], ["nominal"], out_dir=tmp_path, **FAST)


# --------------------------------------------------------------------------- 4. writer


def test_missing_episodes_write_nothing(old_results, monkeypatch):
    """A chunk lost on the way: no partial results over the old ones."""
    real, calls = tournament_play.run_chunk, []

    def lossy(task):
        calls.append(task)
        return real(task) if len(calls) == 1 else []

    monkeypatch.setattr(tournament_play, "run_chunk", lossy)
    with pytest.raises(RuntimeError, match="played 1 of 2 episodes"):
        run_tournament(["nominal"], ["nominal"], out_dir=old_results, **{**FAST, "episodes": 2})
    assert [p.name for p in old_results.iterdir()] == ["results.csv"]
    assert (old_results / "results.csv").read_text() == "ego,opponent\nold,run\n"


def test_failing_plot_writes_nothing(old_results, monkeypatch):
    """Every output is rendered before any is written."""

    def broken(*args, **kwargs):
        raise RuntimeError("plotting failed")

    monkeypatch.setattr(tournament_report, "plots", broken)
    with pytest.raises(RuntimeError, match="plotting failed"):
        run_tournament(["nominal"], ["nominal"], out_dir=old_results, **FAST)
    assert [p.name for p in old_results.iterdir()] == ["results.csv"]
    assert (old_results / "results.csv").read_text() == "ego,opponent\nold,run\n"
