"""docs/marl.md's snippets run as they are written (the TorchRL and SuperSuit + SB3 ones)."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "marl.md"


def _snippet(section: str) -> str:
    """The first ```python block of the ``## <section>`` section of docs/marl.md."""
    text = DOC.read_text()
    match = re.search(rf"^## {re.escape(section)}\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    assert match, f"docs/marl.md has no section {section!r}"
    block = re.search(r"```python\n(.*?)```", match.group(1), re.S)
    assert block, f"docs/marl.md section {section!r} has no python snippet"
    return block.group(1)


def _run(code: str) -> dict:
    scope: dict = {"__name__": "docs_marl"}
    with warnings.catch_warnings():  # TorchRL: "PettingZoo in TorchRL is tested using 1.24.3"
        warnings.filterwarnings("ignore", message="PettingZoo in TorchRL is tested")
        exec(compile(code, str(DOC), "exec"), scope)  # noqa: S102 (the repository's own docs)
    return scope


def test_torchrl_snippet():
    ns = _run(_snippet("TorchRL"))
    assert tuple(ns["reward"].shape) == (200, 1, 1) and tuple(ns["state"].shape) == (200, 27)
    assert ns["outcomes"] and set(ns["outcomes"]) <= {"collision", "cleared", "timeout"}
    assert (ns["reward"] <= 0).all() and (ns["reward"] > -10).all()  # log1p scale


def test_supersuit_sb3_snippet():
    ns = _run(_snippet("SuperSuit + stable-baselines3 (parameter sharing)"))
    assert ns["model"].num_timesteps == 2048 and ns["venv"].num_envs == 8
    assert ns["actions"].shape == (8, 6) and np.all(np.abs(ns["actions"]) <= 1.0)


@pytest.mark.parametrize("name", ["TorchRL", "SuperSuit + stable-baselines3 (parameter sharing)"])
def test_snippets_use_the_documented_env_arguments(name):
    code = _snippet(name)
    assert 'reward_transform="log1p"' in code
    assert ('infos="numeric"' in code) == (name == "TorchRL")
