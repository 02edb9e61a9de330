"""The environment cards (class docstrings) agree with the real spaces, so they cannot rot."""

from __future__ import annotations

import ast
import inspect
import re

import gymnasium
import numpy as np
import pytest

import gtp_env
from gtp_env.envs.infos import PAYOFF_TERMS
from gtp_env.envs.observation import OBSERVATION_FIELDS
from gtp_env.envs.parallel import UnprotectedLeftTurnParallelEnv
from gtp_env.envs.single import UnprotectedLeftTurnEnv
from gtp_env.envs.state import STATE_DIM

SECTIONS = (
    "Description",
    "Action Space",
    "Observation Space",
    "Rewards",
    "Starting State",
    "Episode End",
    "Arguments",
    "Version History",
)
CLASSES = (UnprotectedLeftTurnParallelEnv, UnprotectedLeftTurnEnv)


def _card(cls) -> str:
    return inspect.getdoc(cls)


def _section(doc: str, name: str) -> str:
    match = re.search(rf"^## {re.escape(name)}\n(.*?)(?=^## |\Z)", doc, re.S | re.M)
    assert match, f"section {name!r} missing"
    return match.group(1)


def _table_rows(text: str) -> list[list[str]]:
    """Rows of the first Markdown table in ``text`` (header and separator dropped)."""
    rows = [
        [c.strip() for c in line.strip().strip("|").split("|")]
        for line in text.splitlines()
        if line.strip().startswith("|")
    ]
    return [r for r in rows[1:] if not set("".join(r)) <= set("-: ")]


def _summary(doc: str) -> dict[str, str]:
    head = doc.split("## ", 1)[0]
    table = [line for line in head.splitlines() if line.strip().startswith("|")]
    rows = {}
    for line in table:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not set("".join(cells)) <= set("-: "):
            rows[cells[0]] = cells[1]
    return rows


def _shape(text: str) -> tuple[int, ...]:
    return tuple(ast.literal_eval(re.search(r"\([\d, ]*\)", text).group(0)))


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_card_has_every_section_in_order(cls):
    doc = _card(cls)
    positions = [doc.find(f"## {name}\n") for name in SECTIONS]
    assert all(p >= 0 for p in positions), dict(zip(SECTIONS, positions, strict=True))
    assert positions == sorted(positions)


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_summary_table_matches_the_spaces(cls):
    summary = _summary(_card(cls))
    cont = gtp_env.parallel_env()
    disc = gtp_env.parallel_env(action_type="discrete")
    for agent in cont.possible_agents:
        assert _shape(summary["Action Shape"]) == cont.action_space(agent).shape
        assert _shape(summary["Observation Shape"]) == cont.observation_space(agent).shape
        n = int(re.search(r"Discrete\((\d+)\)", summary["Discrete Actions"]).group(1))
        assert n == disc.action_space(agent).n
        lo, hi = ast.literal_eval(summary["Action Values"])
        assert np.all(cont.action_space(agent).low == lo) and np.all(
            cont.action_space(agent).high == hi
        )
        lo, hi = ast.literal_eval(summary["Observation Values"])
        space = cont.observation_space(agent)
        assert space.low.min() == lo and space.high.max() == hi
    if cls is UnprotectedLeftTurnParallelEnv:
        assert ast.literal_eval(summary["Number of Agents"]) == len(cont.possible_agents)
        agents = ast.literal_eval(summary["Agents"].strip("`").split("=", 1)[1].strip())
        assert agents == cont.possible_agents


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_observation_table_matches_the_space(cls):
    rows = _table_rows(_section(_card(cls), "Observation Space"))
    header = [
        c.strip()
        for c in _section(_card(cls), "Observation Space")
        .split("| Num")[1]
        .split("\n")[0]
        .split("|")
    ]
    lo_col = header.index("Min")
    hi_col = header.index("Max")
    space = gtp_env.parallel_env().observation_space("ego")
    assert [int(r[0]) for r in rows] == list(range(space.shape[0]))
    low = np.array([float(r[lo_col]) for r in rows], dtype=np.float32)
    high = np.array([float(r[hi_col]) for r in rows], dtype=np.float32)
    np.testing.assert_array_equal(low, space.low)
    np.testing.assert_array_equal(high, space.high)
    assert len(OBSERVATION_FIELDS) == space.shape[0]


def test_action_table_matches_the_space_and_the_default_boxes():
    section = _section(_card(UnprotectedLeftTurnParallelEnv), "Action Space")
    rows = _table_rows(section)
    env = gtp_env.parallel_env()
    assert [int(r[0]) for r in rows] == list(range(env.action_space("ego").shape[0]))
    cfg = env.cfg
    R = cfg.road.R
    shift = np.array([0, R, 0, R, 0, 0])
    for col, route in ((2, "left"), (3, "straight")):
        box = cfg.strategy_boxes[route]
        documented = np.array([ast.literal_eval(r[col]) for r in rows], dtype=float)
        np.testing.assert_allclose(documented[:, 0] + shift, box.low + shift)
        np.testing.assert_allclose(documented[:, 1] + shift, box.high + shift)


def test_gymnasium_card_matches_the_registered_envs():
    summary = _summary(_card(UnprotectedLeftTurnEnv))
    env = gymnasium.make("gtp_env/UnprotectedLeftTurn-v0")
    assert _shape(summary["Action Shape"]) == env.action_space.shape
    assert _shape(summary["Observation Shape"]) == env.observation_space.shape
    n = int(re.search(r"Discrete\((\d+)\)", summary["Discrete Actions"]).group(1))
    assert gymnasium.make("gtp_env/UnprotectedLeftTurnDiscrete-v0").action_space.n == n


def test_arguments_table_lists_the_constructor_arguments():
    for cls in CLASSES:
        rows = _table_rows(_section(_card(cls), "Arguments"))
        documented = {r[0].strip("`").lstrip("*") for r in rows}
        params = inspect.signature(cls.__init__).parameters
        named = {p for p, v in params.items() if p != "self" and v.kind is not v.VAR_KEYWORD}
        assert named <= documented, named - documented


def test_state_table_and_summary_match_the_state_space():
    card = _card(UnprotectedLeftTurnParallelEnv)
    section = _section(card, "State")
    rows = _table_rows(section)
    header = [c.strip() for c in section.split("| Num")[1].split("\n")[0].split("|")]
    env = gtp_env.parallel_env()
    space = env.state_space
    assert [int(r[0]) for r in rows] == list(range(space.shape[0])) == list(range(STATE_DIM))
    low = np.array([float(r[header.index("Min")]) for r in rows], dtype=np.float32)
    high = np.array([float(r[header.index("Max")]) for r in rows], dtype=np.float32)
    np.testing.assert_array_equal(low, space.low)
    np.testing.assert_array_equal(high, space.high)
    summary = _summary(card)
    assert _shape(summary["State Shape"]) == space.shape and space.dtype == np.float32
    lo, hi = ast.literal_eval(summary["State Values"])
    assert space.low.min() == lo and space.high.max() == hi
    env.reset(seed=0)
    assert env.state().shape == space.shape and space.contains(env.state())


def test_numeric_infos_table_matches_the_infos():
    """The card's table of ``infos="numeric"`` names every key, with its dtype and shape."""
    section = _section(_card(UnprotectedLeftTurnParallelEnv), "Infos")
    table = section.split("| Key")[1]
    rows = _table_rows("| Key" + table)
    documented = {r[0].strip("`"): r[1] for r in rows}
    for mode in ("one_shot", "receding"):
        env = gtp_env.parallel_env(mode=mode, infos="numeric")
        _, infos = env.reset(seed=0)
        for info in infos.values():
            assert set(info) == set(documented)
            for key, value in info.items():
                kind = documented[key]
                if "(" in kind:
                    assert np.asarray(value).shape == _shape(kind) and value.dtype == np.float64
                else:
                    assert type(value).__name__ == kind, (key, type(value), kind)
    assert len(PAYOFF_TERMS) == _shape(documented["payoff"])[0]
