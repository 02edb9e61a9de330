"""The README's quickstart table states what ``make demo`` prints: hold its figures to a run."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from gtp_env import load_scenario
from gtp_udrive.simulate import simulate

README = Path(__file__).resolve().parents[1] / "README.md"


def _row(scene: str) -> str:
    rows = [ln for ln in README.read_text().splitlines() if ln.startswith(f"| `{scene}` |")]
    assert len(rows) == 1, f"README quickstart: expected one row for {scene}, found {len(rows)}"
    return rows[0]


def _numbers(pattern: str, text: str) -> list[float]:
    m = re.search(pattern, text)
    assert m, f"README row has no match for {pattern!r}: {text}"
    return [float(g) for g in m.groups()]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    root = tmp_path_factory.mktemp("demo")
    # gtp-udrive demo: simulate with its defaults (--certify-budget 1024)
    return {s: simulate(s, out=root / s) for s in ("nominal", "case1", "case2")}


def test_nominal_row(demo):
    (t,) = _numbers(r"collision at t = ([\d.]+) s", _row("nominal"))
    assert demo["nominal"]["collision"] and round(demo["nominal"]["t_collision"], 2) == t


def test_case1_row(demo):
    row, s = _row("case1"), demo["case1"]
    assert "no collision, no stop" in row and not s["collision"] and not s["stops"]["ego"]
    (v_c,) = _numbers(r"cruises at ([\d.]+) m/s", row)
    x3, y3 = _numbers(r"p3 to \(([-\d.]+), R \+ ([\d.]+)\)", row)
    ego, R = s["strategies"]["ego"], load_scenario("case1").road.R
    assert round(ego[4], 1) == v_c and round(ego[2], 2) == x3 and round(ego[3] - R, 2) == y3
    (j,) = _numbers(r"certified J = ([\d.e+-]+)", row)
    assert f"{s['J']:.1e}" == f"{j:.1e}"


def test_case2_row(demo):
    row, s = _row("case2"), demo["case2"]
    start, end = _numbers(r"from ([\d.]+) s to ([\d.]+) s", row)
    ((t0, t1),) = s["stops"]["ego"]
    assert (round(t0, 2), round(t1, 2)) == (start, end)
    (enter,) = _numbers(r"enters the box at ([\d.]+) s", row)
    assert round(s["conflict_zone"]["ego"][0], 2) == enter
    (j,) = _numbers(r"certified J = ([\d.e+-]+)", row)
    assert f"{s['J']:.1e}" == f"{j:.1e}"
