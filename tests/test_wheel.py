"""The package as a user installs it: a wheel in a fresh venv, run from an empty folder.

Regression test of issue 22: the editable install passed every test while the installed
wheel carried neither the scenarios nor the shipped models (``gymnasium.make`` raised
``unknown scenario 'default'``). Here the sdist is built from a copy of the checkout and
the wheel from the sdist (as ``python -m build`` does), without build isolation and
without deprecation warnings; the wheel goes into a new venv outside the checkout that
sees this environment's dependencies through a ``.pth`` file (so nothing is downloaded),
and the commands run from an empty folder.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import zipfile
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")

REPO = Path(__file__).resolve().parents[1]
CODE = ("gtp_env", "agents", "baselines", "gtp_udrive")
"""The code packages (their folders in the checkout)."""
NOT_SOURCES = shutil.ignore_patterns(
    ".venv",
    ".git",
    "build",
    "dist",
    "*.egg-info",
    "__pycache__",
    ".*_cache",
    ".hypothesis",
    "out",
    "runs",
    "results",
)
"""What a copy of the checkout leaves out (local state, not sources)."""
TIMEOUT = 600
"""Per command [s]."""


def _pyproject() -> dict:
    return tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))


def _run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None) -> str:
    """Run ``cmd``; its stdout and stderr, or a failure that shows them."""
    res = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT
    )
    out = res.stdout + res.stderr
    assert res.returncode == 0, f"{' '.join(map(str, cmd))} failed ({res.returncode}):\n{out}"
    return out


def test_packages_list_every_code_folder_and_data_package():
    """``[tool.setuptools] packages`` is a list (the data packages cannot be found): it names
    every code folder, so a new sub-package cannot silently drop out of the wheel."""
    tool = _pyproject()["tool"]["setuptools"]
    code = {
        ".".join(p.parent.relative_to(REPO).parts)
        for root in CODE
        for p in (REPO / root).rglob("__init__.py")
    }
    data = set(tool["package-dir"])
    assert set(tool["packages"]) == code | data
    for package, folder in tool["package-dir"].items():
        assert (REPO / folder / "__init__.py").is_file(), (package, folder)
        assert tool["package-data"][package], package


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel, built from the sdist of a copy of the checkout; warnings checked."""
    root = tmp_path_factory.mktemp("build")
    src = root / "checkout"
    shutil.copytree(REPO, src, ignore=NOT_SOURCES)
    code = "import sys; from setuptools import build_meta; build_meta.build_sdist(sys.argv[1])"
    log = _run([sys.executable, "-W", "always", "-c", code, root / "dist"], cwd=src)
    (sdist,) = (root / "dist").glob("*.tar.gz")
    with tarfile.open(sdist) as tar:
        tar.extractall(root / "sdist", filter="data")
    (unpacked,) = (root / "sdist").iterdir()
    log += _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-v",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-w",
            root / "dist",
            unpacked,
        ],
        cwd=root,
    )
    assert "deprecat" not in log.lower(), log
    (built,) = (root / "dist").glob("*.whl")
    return built


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory) -> Path:
    """A new venv with the wheel installed (no pip of its own; dependencies: this venv's)."""
    venv = tmp_path_factory.mktemp("venv")
    _run([sys.executable, "-m", "venv", "--without-pip", "--clear", venv], cwd=venv)
    python = venv / "bin" / "python"
    site = _run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], venv)
    deps = {sysconfig.get_path("purelib"), sysconfig.get_path("platlib")}
    (Path(site.strip()) / "project-deps.pth").write_text("\n".join(sorted(deps)) + "\n")
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            python,
            "install",
            "--no-deps",
            "--no-index",
            wheel,
        ],
        cwd=venv,
    )
    return venv


@pytest.fixture
def user(venv, tmp_path) -> dict:
    """Where a user runs the installed package: an empty folder outside the checkout."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "GTP_UDRIVE_MODELS")}
    env.update(VIRTUAL_ENV=str(venv), MPLBACKEND="Agg")
    cwd = tmp_path / "work"
    cwd.mkdir()
    return {"bin": venv / "bin", "cwd": cwd, "env": env}


def test_wheel_carries_the_data(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {
        *(f"gtp_env/scenarios/{p.name}" for p in (REPO / "configs/scenarios").glob("*.yaml")),
        *(f"baselines/configs/{p.name}" for p in (REPO / "configs/baselines").glob("*.yml")),
        *(f"agents/models/{p.name}" for p in (REPO / "models").glob("*.zip")),
        "agents/models/README.md",
        *(f"agents/models/{p.parent.name}/{p.name}" for p in (REPO / "models").glob("*/*.png")),
        *(  # every training seed's model, for evaluate --training-seeds
            f"agents/models/{p.relative_to(REPO / 'models').as_posix()}"
            for p in (REPO / "models").glob("*/seeds/**/*")
            if p.is_file()
        ),
    }
    assert expected - names == set()
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)


def test_gymnasium_make_and_hyperparams_from_any_folder(user, venv):
    code = (
        "import gymnasium, gtp_env, agents, baselines, gtp_udrive\n"
        "for m in (gtp_env, agents, baselines, gtp_udrive):\n"
        f"    assert m.__file__.startswith({str(venv)!r}), m.__file__\n"
        "gymnasium.make('gtp_env/UnprotectedLeftTurn-v0').reset(seed=0)\n"
        "from baselines.hyperparams import load_hyperparams\n"  # the shipped RL configs
        "assert load_hyperparams('ppo', 'gtp_env/UnprotectedLeftTurnOneShot-v0')\n"
    )
    _run([user["bin"] / "python", "-c", code], user["cwd"], user["env"])


def test_simulate_a_shipped_scenario(user):
    out = user["cwd"] / "sim"
    log = _run(
        [user["bin"] / "gtp-udrive", "simulate", "--scenario", "case2", "--out", out],
        user["cwd"],
        user["env"],
    )
    assert "case2 (gtp vs gtp, one_shot)" in log, log
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "case2" and not summary["collision"]
    assert {p.name for p in out.iterdir()} >= {"trajectories.png", "gtc.png", "speeds.png"}


def test_evaluate_a_shipped_model(user, venv):
    out = user["cwd"] / "eval"
    _run(
        [
            user["bin"] / "gtp-udrive",
            "evaluate",
            "--ego",
            "ppo",
            "--opponent",
            "nominal",
            "--episodes",
            "2",
            "--seeds",
            "1",
            "--out",
            out,
            "--no-progress",
        ],
        user["cwd"],
        user["env"],
    )
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["ego"], r["opponent"]) for r in rows] == [("ppo", "nominal")]
    (ego,) = json.loads((out / "tournament.json").read_text())["egos"]
    assert ego["path"].startswith(str(venv)), ego  # the model installed with the wheel
