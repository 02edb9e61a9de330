"""The packages imported are this repository's, and imports run one way.

PyPI holds unrelated distributions named ``agents`` and ``baselines``; an
environment where one of them shadows ours would import the wrong code
silently, so each package's ``__file__`` must lie inside this checkout.
"""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

MODEL_MODULES = [
    "gtp_env/config.py",
    "gtp_env/model/strategy.py",
    "gtp_env/geometry/frames.py",
    "gtp_env/model/paths.py",
    "gtp_env/model/rollout.py",
    "gtp_env/model/payoff.py",
    "gtp_env/model/scene.py",
    *sorted(str(p.relative_to(REPO)) for p in (REPO / "gtp_env" / "geometry").glob("*.py")),
]
"""The model: plain numpy, never importing the RL APIs or the agents."""


@pytest.mark.parametrize("name", ["gtp_env", "agents", "baselines", "gtp_env.envs"])
def test_package_is_ours(name):
    module = importlib.import_module(name)
    path = Path(module.__file__).resolve()
    assert path.is_relative_to(REPO), f"{name} imported from {path}, outside {REPO}"


def test_import_gtp_env_is_light_and_one_way():
    """``import gtp_env`` registers the ids without importing agents, PettingZoo or pygame."""
    code = (
        "import sys, gtp_env, gymnasium\n"
        "assert 'gtp_env/UnprotectedLeftTurn-v0' in gymnasium.registry\n"
        "bad = [m for m in ('agents', 'baselines', 'pettingzoo', 'pygame') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert res.returncode == 0, res.stderr


def _imported_roots(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    roots = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            roots.add(node.module.split(".")[0])
    return roots


@pytest.mark.parametrize("relpath", MODEL_MODULES)
def test_model_modules_know_nothing_of_the_rl_apis(relpath):
    roots = _imported_roots(REPO / relpath)
    assert not roots & {"gymnasium", "pettingzoo", "agents", "baselines"}, roots


def test_envs_never_import_agents_at_module_level():
    for path in (REPO / "gtp_env").rglob("*.py"):
        tree = ast.parse(path.read_text())
        for node in tree.body:
            if isinstance(node, ast.Import | ast.ImportFrom):
                names = (
                    [a.name for a in node.names]
                    if isinstance(node, ast.Import)
                    else [node.module or ""]
                )
                assert not any(n.split(".")[0] in ("agents", "baselines") for n in names), path
