"""run_cli: bad input in one line with exit status 2, Ctrl-C with 130, the status passed on."""

from __future__ import annotations

import pytest

from gtp_udrive.errors import TRACEBACK_ENV, run_cli


@pytest.fixture(autouse=True)
def _no_traceback_env(monkeypatch):
    monkeypatch.delenv(TRACEBACK_ENV, raising=False)


@pytest.mark.parametrize(
    ("exc", "message"),
    [
        (
            FileNotFoundError(2, "No such file or directory", "m.zip"),
            "No such file or directory: m.zip",
        ),
        (FileExistsError(17, "File exists", "m.zip"), "File exists: m.zip"),
        (NotADirectoryError(20, "Not a directory", "m.zip"), "Not a directory: m.zip"),
        (IsADirectoryError(21, "Is a directory", "m.zip"), "Is a directory: m.zip"),
        (ValueError("bad value 7; expected 3"), "bad value 7; expected 3"),
    ],
)
def test_run_cli_user_errors(exc, message, capsys):
    def fn(argv):
        raise exc

    assert run_cli("tool", fn, []) == 2
    assert capsys.readouterr().err.splitlines()[0] == f"tool: error: {message}"


def test_run_cli_keyboard_interrupt(capsys):
    def fn(argv):
        raise KeyboardInterrupt

    assert run_cli("tool", fn, []) == 130
    assert capsys.readouterr().err == "tool: interrupted\n"


def test_run_cli_passes_argv_and_status():
    assert run_cli("tool", lambda argv: None, ["a"]) == 0
    assert run_cli("tool", lambda argv: len(argv), ["a", "b", "c"]) == 3


def test_run_cli_reraises_with_the_traceback_switch(monkeypatch, capsys):
    def fn(argv):
        raise ValueError("bad value")

    monkeypatch.setenv(TRACEBACK_ENV, "1")
    with pytest.raises(ValueError, match="bad value"):
        run_cli("tool", fn, [])
    assert capsys.readouterr().err == ""
