"""benchmarks/env_solves.py: the crossing's state, the coupling check (it finds a coupling
where the cars can still meet), and a tiny run's report."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

import gtp_env
from gtp_env.model.scene import initial_scene

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benchmarks" / "env_solves.py"
sys.path.insert(0, str(SCRIPT.parent))
import env_solves  # noqa: E402 (a script beside the benchmarks)


def test_no_car_is_through_at_the_start_and_the_cars_are_coupled_there():
    par = gtp_env.parallel_env("default", mode="receding")
    par.reset(seed=3)
    assert env_solves.crossing_state(par, par.cfg) == "neither through"
    scene = initial_scene(par.cfg, np.random.default_rng(3))
    dep = env_solves.coupled(scene, 16, np.random.default_rng(0))
    assert dep == {"ego": True, "opponent": True}  # both approach the box: they can meet


def test_a_tiny_run_reports_the_solves_and_writes_json(tmp_path):
    out = tmp_path / "env_solves.json"
    res = subprocess.run(
        [sys.executable, str(SCRIPT), "--seconds", "3", "--coupling", "4", "--out", str(out)],
        capture_output=True, text=True, timeout=600, cwd=REPO,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    for line in ("machine: ", "CPU yardstick:", "steps per CPU s", "warm solves by the crossing"):
        assert line in res.stdout, res.stdout
    doc = json.loads(out.read_text())
    assert doc["steps"] == len(doc["solves"]) > 0  # one solve a step
    assert doc["summary"]["warm"]["n"] + doc["summary"]["cold"]["n"] == doc["steps"]


def test_bad_arguments_are_refused():
    res = subprocess.run([sys.executable, str(SCRIPT), "--seconds", "0"], capture_output=True,
                         text=True, timeout=120, cwd=REPO)  # fmt: skip
    assert res.returncode == 2 and "--seconds > 0" in res.stderr
